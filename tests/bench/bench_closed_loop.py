"""Closed-loop baseline run of the 36-case reference set (wind boxes already cached).

Figures: wall time and turbine-seconds per wall-second in this process and with a pool of two
worker processes, and the peak memory. Must: <= 60 s on 2 cores; target: <= 10 s.
The boxes are generated once into a scratch cache first (not timed).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from _util import peak_rss_mb, timed_run_cases

from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.runner import run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.wind.boxes import case_boxes


def main() -> dict:
    setup = default_setup()
    cases = reference_set().cases()
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp)
        t0 = time.perf_counter()
        for _ in case_boxes(cases, setup.box, setup.turbine.rotor.hub_height, cache):  # one field per case
            pass
        print(f"boxes generated in {time.perf_counter() - t0:.1f} s (not timed below)", flush=True)
        run_cases(cases[:1], setup, Store(cache / "warm"), cache_dir=cache)  # numba and table caches warm
        out = {}
        for label, workers in (("local", None), ("process2", 2)):
            store = Store(cache / label)
            s, wall = timed_run_cases(cases, setup, store, cache, workers)
            ratio = 36 * 700.0 / wall
            print(f"{label:9s}: {wall:6.1f} s wall for 36 x 700 s, {ratio:6.0f} turbine-s per wall-s "
                  f"(must <= 60 s, target <= 10 s)", flush=True)
            out[f"{label}_wall_s"] = wall
            out[f"{label}_turbine_s_per_wall_s"] = ratio
            assert s.computed == 36
        out["peak_rss_mb"] = peak_rss_mb()
        print(f"peak RSS of this process {out['peak_rss_mb']:.0f} MiB (target <= 4096)")
        return out
