"""A sweep of 16 TLAC parameter sets on the reference set, batched against N separate runs.

Paths, both on the default executor (a spawned pool of one process per core, start-up included):
the batched sweep (``run_case_sets``: one run over (set x case), batches mixing the sets) and the
previous path (one ``run_cases`` per set, one after the other). The 16 sets: t_bs 30/60 s x p_lim
0.8/0.9 x quantile 0.8/0.9 x long buffer on/off, thresholds fitted in-sample on the baseline
runs (untimed, as are the boxes and tables: from ``TLAC_CACHE_DIR``). The two stores are compared
entry by entry (bit-identical, the must-hold test's property on the full set).

Figures: wall time of each path, turbine-seconds per wall-second, the ratio separate / batched,
peak memory. Target: batched <= 60 s (issue 13). Scaled figure under load: ``BENCH_SWEEP_CASES``
(reference cases kept, spread over the set) and ``BENCH_SWEEP_DURATION`` [s] (each case's
duration, transient a fifth of it) shrink the run; the output says when it is scaled.
``BENCH_SWEEP_ORDER=separate-first`` times the previous path first (the load drifts).
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
from _util import peak_rss_mb

from tlac_core.cli._common import default_workers, make_executor
from tlac_core.control.tlac import TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.runner import run_case_sets, run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.runs import load_runs
from tlac_core.workflow.tlac import FALLBACK_CUTOFF, auto_cutoff, prepare_tlac

GRID = [TlacParams(t_bs=t_bs, p_lim=p_lim, quantile=q, long_buffer=lb)
        for t_bs, p_lim, q, lb in itertools.product((30.0, 60.0), (0.8, 0.9), (0.8, 0.9), (True, False))]
TARGET_S = 60.0


def _cases():
    cases = reference_set().cases()
    k = int(os.environ.get("BENCH_SWEEP_CASES", len(cases)))
    duration = float(os.environ.get("BENCH_SWEEP_DURATION", 0) or 0)
    scaled = k < len(cases) or duration > 0
    if k < len(cases):
        cases = [cases[round(i * len(cases) / k)] for i in range(k)]
    if duration > 0:
        cases = [dataclasses.replace(c, duration=duration, transient=duration / 5) for c in cases]
    return cases, scaled


def main() -> dict:
    setup = default_setup()
    cases, scaled = _cases()
    cache = resolve_cache_dir(None)
    sim_s = len(GRID) * sum(c.duration for c in cases)
    out: dict = {"workers": default_workers(), "sets": len(GRID), "cases": len(cases), "scaled": scaled,
                 "duration_s": cases[0].duration}
    scale = (f"SCALED: {len(cases)} cases of {cases[0].duration:g} s, not the 36-case reference set of 700 s"
             if scaled else "full: the 36-case reference set")
    print(f"{len(GRID)} parameter sets x {len(cases)} cases ({scale}); default pool: {out['workers']} workers",
          flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        base_store = Store(tmp / "baseline")
        with make_executor("process", None) as ex:  # boxes, tables and the baseline the thresholds come from
            run_cases(cases, setup, base_store, executor=ex, cache_dir=cache)
        baseline = load_runs(base_store, setup, cases)
        try:
            cutoff = auto_cutoff(baseline)
        except ConfigError:  # scaled cases too short for the coherence: the documented fallback
            cutoff = FALLBACK_CUTOFF
        setups = [prepare_tlac(p, setup, baseline, cutoff=cutoff).setup for p in GRID]
        print(f"baseline runs and thresholds in {time.perf_counter() - t0:.1f} s (not timed below; cut-off "
              f"{cutoff:.3f} Hz)", flush=True)

        stores = {"batched": Store(tmp / "batched"), "separate": Store(tmp / "separate")}
        order = ("separate", "batched") if os.environ.get("BENCH_SWEEP_ORDER") == "separate-first" else (
            "batched", "separate")
        keys, summary = [], None
        for path in order:  # the load on a shared machine drifts: BENCH_SWEEP_ORDER swaps the paths
            t0 = time.perf_counter()
            with make_executor("process", None) as ex:
                if path == "batched":
                    summary = run_case_sets([(s, cases) for s in setups], stores[path], executor=ex, cache_dir=cache)
                else:
                    for s in setups:
                        keys += run_cases(cases, s, stores[path], executor=ex, cache_dir=cache).keys
            out[f"{path}_wall_s"] = wall = time.perf_counter() - t0
            print(f"{path:8s} ({'one run over set x case' if path == 'batched' else 'one run per set, previous'}): "
                  f"{wall:6.1f} s wall, {sim_s / wall:6.0f} turbine-s per wall-s, load average "
                  f"{os.getloadavg()[0]:.1f}", flush=True)
        assert summary.computed == len(GRID) * len(cases)
        batched, separate = out["batched_wall_s"], out["separate_wall_s"]
        out["ratio_separate_over_batched"] = separate / batched
        print(f"batched is {separate / batched:4.2f}x the separate runs' speed (target: batched <= {TARGET_S:g} s "
              "on the full set)", flush=True)

        assert keys == summary.keys
        for key in keys:  # the same entries, bit for bit
            a, b = stores["batched"].get(key).arrays, stores["separate"].get(key).arrays
            assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a), key
        print(f"stored channels of all {len(keys)} (set, case) runs bit-identical between the paths", flush=True)
    out["peak_rss_mb"] = peak_rss_mb()
    out["peak_rss_worker_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    print(f"peak RSS: this process {out['peak_rss_mb']:.0f} MiB, largest worker {out['peak_rss_worker_mb']:.0f} MiB")
    return out
