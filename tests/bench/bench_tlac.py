"""Closed-loop TLAC run of the 36-case reference set and the instant replay.

The baseline runs (needed for the thresholds) are computed first into a scratch store and not
timed; then the TLAC run with two worker processes (target as the baseline: must <= 60 s, aim
10 s) and the replay (must <= 0.3 s) are timed. The TLAC run is timed warm-started from the
baselines' checkpoints (tlac_core/simulation/warm_start.py) and from the start, alternated, and
the ratio printed.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import statistics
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
            # the TLAC run warm-started from the baselines' checkpoints (the default) and from the
            # start (checkpoints moved aside), alternated, a new p_lim each
            walls: dict[str, list[float]] = {"warm": [], "cold": []}
            resumed = 0.0
            for i, how in enumerate(("warm", "cold", "cold", "warm")):
                tl = dataclasses.replace(prepared.setup, tlac=dataclasses.replace(params, p_lim=0.75 + 0.01 * i))
                if how == "cold":
                    (cache / "warm").rename(cache / "warm-aside")
                t0 = time.perf_counter()
                _, summary = ensure_runs(store, tl, cases, executor=ex, cache_dir=cache)
                walls[how].append(time.perf_counter() - t0)
                if how == "cold":
                    (cache / "warm-aside").rename(cache / "warm")
                else:
                    resumed = summary.resumed_s
                assert summary.computed == 36
        wall, cold = statistics.mean(walls["warm"]), statistics.mean(walls["cold"])
        print(f"closed-loop TLAC, 2 workers: {wall:.1f} s wall, {36 * 700 / wall:.0f} turbine-s per wall-s "
              f"(must <= 60 s, target <= 10 s); peak RSS {peak_rss_mb():.0f} MiB", flush=True)
        print(f"  warm-started from the baselines' checkpoints: {resumed:.0f} of {36 * 700} turbine-s resumed; "
              f"{wall:.2f} s against {cold:.2f} s from the start: {wall / cold:.3f} x (means of two alternated "
              "runs each)", flush=True)
        return {"replay_s": min(times), "tlac_wall_s": wall, "tlac_turbine_s_per_wall_s": 36 * 700 / wall,
                "tlac_cold_wall_s": cold, "warm_over_cold": wall / cold, "resumed_turbine_s": resumed}
