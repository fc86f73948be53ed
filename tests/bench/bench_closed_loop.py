"""Closed-loop runs of the 36-case reference set, baseline and TLAC, old and new paths side by side.

Paths: the Python stages in this process (the previous engine path, ``--executor local`` before
issue 13), the compiled stages in this process (``--executor local``), and the compiled stages on
the default executor (a pool of one spawned process per core, what ``tlac simulate`` now does;
pool start-up included). The TLAC runs use thresholds fitted in-sample on the baseline runs
(default parameters). Boxes are generated once into a scratch cache first (not timed).

Figures: wall time, turbine-seconds per wall-second, the ratio of each path to the previous one,
and the peak memory of this process and of the largest worker. Must: <= 10 s on 2 cores (issue
13), target 5 s.
"""

from __future__ import annotations

import dataclasses
import resource
import tempfile
import time
from pathlib import Path

from _util import peak_rss_mb

from tlac_core.analysis.runs import RunData
from tlac_core.cli._common import default_workers, make_executor
from tlac_core.control.tlac import TlacParams
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.runner import run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.wind.boxes import case_boxes
from tlac_core.workflow.runs import load_runs
from tlac_core.workflow.tlac import prepare_tlac

PATHS = (("python stages, local", False, "local"), ("compiled, local", True, "local"),
         ("compiled, default pool", True, "process"))


def _run(setup, cases, cache: Path, label: str, executor: str) -> float:
    store = Store(cache / label)
    t0 = time.perf_counter()
    with make_executor(executor, None) as ex:
        s = run_cases(cases, setup, store, executor=ex, cache_dir=cache)
    wall = time.perf_counter() - t0
    assert s.computed == len(cases)
    return wall


def main() -> dict:
    setup = default_setup()
    cases = reference_set().cases()
    sim_s = sum(c.duration for c in cases)
    out: dict = {"workers": default_workers()}
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp)
        t0 = time.perf_counter()
        for _ in case_boxes(cases, setup.box, setup.turbine.rotor.hub_height, cache):  # one field per case
            pass
        print(f"boxes generated in {time.perf_counter() - t0:.1f} s (not timed below); default pool: "
              f"{out['workers']} workers", flush=True)
        run_cases(cases[:1], setup, Store(cache / "warm"), cache_dir=cache)  # numba and table caches warm
        base_store = Store(cache / "thresholds")
        run_cases(cases, setup, base_store, cache_dir=cache)  # the baseline the TLAC thresholds come from
        baseline: RunData = load_runs(base_store, setup, cases)
        tlac = prepare_tlac(TlacParams(), setup, baseline).setup
        for name, s0 in (("baseline", setup), ("tlac", tlac)):
            previous = None
            for label, compiled, executor in PATHS:
                wall = _run(dataclasses.replace(s0, compiled_stages=compiled), cases, cache,
                            f"{name}-{label}".replace(" ", "_").replace(",", ""), executor)
                ratio = "" if previous is None else f", {previous / wall:4.2f}x the python-stage path"
                previous = previous or wall
                print(f"{name:8s} {label:24s}: {wall:6.1f} s wall, {sim_s / wall:6.0f} turbine-s per wall-s{ratio} "
                      "(must <= 10 s, target 5 s)", flush=True)
                out[f"{name}_{label}_wall_s"] = wall
        out["peak_rss_mb"] = peak_rss_mb()
        out["peak_rss_worker_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
        print(f"peak RSS: this process {out['peak_rss_mb']:.0f} MiB, largest worker "
              f"{out['peak_rss_worker_mb']:.0f} MiB (process tree at most this + workers x worker; must <= 3 GB)")
        return out
