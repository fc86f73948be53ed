"""The replay preview's energy estimate against closed-loop runs, on the reference set, for a grid
of parameter sets; and the wall time the held-out threshold set and the actuator ceiling add.

Store: ``$TLAC_CACHE_DIR`` when set (runs already there are reused, and timed only when
computed), else a scratch directory. Prints per parameter set and DLC the preview's estimate, the
closed loop's energy loss and their difference [percentage points of the DLC's energy], and the
largest differences over the grid: the error the README states.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from tlac_core.control.tlac import TlacParams, preset
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.reports import tlac_report
from tlac_core.workflow.tlac import run_tlac

GRID = {
    "default": TlacParams(),
    "paper": preset("paper"),
    "default p_lim 0.9": TlacParams(p_lim=0.9),
    "paper q 0.7": TlacParams(**{**vars(preset("paper")), "quantile": 0.7}),
    "paper p_lim 0.6": TlacParams(**{**vars(preset("paper")), "p_lim": 0.6}),
    "paper std only": TlacParams(**{**vars(preset("paper")), "statistics": "std"}),
    "default p_lim 1": TlacParams(p_lim=1.0),
}


def main() -> dict:
    setup = default_setup()
    cases = reference_set().cases()
    env = os.environ.get("TLAC_CACHE_DIR")
    tmp = None if env else tempfile.TemporaryDirectory()
    cache = Path(env or tmp.name)
    store = Store(cache)
    errors, walls = {"ntm": [], "etm": []}, {}
    try:
        for i, (name, params) in enumerate(GRID.items()):
            t0 = time.perf_counter()
            run = run_tlac(store, params, cases, setup, cache_dir=cache, ceiling=(i == 0))
            for k, v in run.wall_s.items():
                walls[k] = walls.get(k, 0.0) + v
            rep = tlac_report(run.baseline, run.tlac, n_boot=0)
            est = run.replay.by_dlc
            line = [f"{name:20s}"]
            for dlc in ("ntm", "etm"):
                e, c = est[dlc]["energy_cost_pct"], rep["energy_loss_pct"][dlc]
                errors[dlc].append(e - c)
                line.append(f"{dlc} preview {e:6.3f} % closed loop {c:6.3f} % diff {e - c:+.3f} pp")
            print("  ".join(line) + f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    finally:
        if tmp is not None:
            tmp.cleanup()
    for dlc, e in errors.items():
        print(f"{dlc}: preview - closed loop over {len(e)} sets: min {min(e):+.3f}, max {max(e):+.3f} pp", flush=True)
    print("wall time of phases computed here [s, under load]: "
          + ", ".join(f"{k} {v:.0f}" for k, v in walls.items()), flush=True)
    return {"max_abs_error_pp": {d: max(abs(x) for x in e) for d, e in errors.items()}, "wall_s": walls}
