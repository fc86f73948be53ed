"""Closed-loop TLAC run of the 36-case reference set and the instant replay.

The baseline runs (needed for the thresholds) are computed first into a scratch store and not
timed; then the TLAC run with two worker processes (target as the baseline: must <= 60 s, aim
10 s) and the replay (must <= 0.3 s) are timed.
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from _util import peak_rss_mb

from tlac_core.analysis.replay import replay
from tlac_core.control.tlac import TlacParams
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.runs import ensure_runs
from tlac_core.workflow.tlac import prepare_tlac


def main() -> dict:
    setup = default_setup()
    cases = reference_set().cases()
    params = TlacParams()
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp)
        store = Store(cache)
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(2, mp_context=ctx) as ex:
            baseline, _ = ensure_runs(store, setup, cases, executor=ex, cache_dir=cache)
            prepared = prepare_tlac(params, setup, baseline)
            times = []
            for _ in range(5):
                t0 = time.perf_counter()
                replay(baseline, params, prepared.setup.thresholds, prepared.cutoff, 10e6)
                times.append(time.perf_counter() - t0)
            print(f"replay of 36 cases x 700 s: {min(times):.3f} s best, {sorted(times)[2]:.3f} s median "
                  f"(must <= 0.3 s; detector statistics included)", flush=True)
            t0 = time.perf_counter()
            _, summary = ensure_runs(store, prepared.setup, cases, executor=ex, cache_dir=cache)
            wall = time.perf_counter() - t0
        print(f"closed-loop TLAC, 2 workers: {wall:.1f} s wall, {36 * 700 / wall:.0f} turbine-s per wall-s "
              f"(must <= 60 s, target <= 10 s); peak RSS {peak_rss_mb():.0f} MiB", flush=True)
        assert summary.computed == 36
        return {"replay_s": min(times), "tlac_wall_s": wall, "tlac_turbine_s_per_wall_s": 36 * 700 / wall}
