"""Blade-element count: 12, 15, 18 (the default) and 24 elements a blade against 36, on the time-step
study's cases (``bench_convergence``: 18 reference cases x 700 s, baseline and TLAC with in-sample
thresholds, raw estimator, statistics after 100 s) at the default step and integrator, and the
steady curve's headline figures (Cp max, thrust peak) of 12 to 48 elements.

Printed: per count the largest set-average error of the loads against 36 elements, the largest
TLAC outcome difference, whether the convergence study's criterion holds, and the steady figures.
Fewer elements would cut the derivatives' and the wind samples' work in proportion; the figures
say why the default stays at 18.
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from bench_convergence import TRANSIENT, meets, outcome_of, strata, study_cases

from tlac_core.analysis.convergence import outcome_standard_errors, statistics
from tlac_core.control.baseline import schedule_for
from tlac_core.control.tlac import TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.turbine.model import TurbineModel
from tlac_core.turbine.steady import operating_points
from tlac_core.wind.boxes import case_boxes
from tlac_core.workflow.tlac import run_tlac

COUNTS = (36, 24, 18, 15, 12)  #: the closed-loop runs' counts; the first is the reference
STEADY_COUNTS = (12, 15, 16, 18, 20, 24, 36, 48)  #: the steady curve's (cheap)


def run_count(n: int, root: str) -> dict:
    raw = default_setup().estimator.replace(calibrate=False)
    setup = default_setup(estimator=raw, n_elements=n)
    t0 = time.perf_counter()
    run = run_tlac(Store(Path(root) / f"n{n}"), TlacParams(), study_cases(), setup, thresholds="in-sample",
                   cache_dir=resolve_cache_dir(None))
    keep = run.baseline.time >= TRANSIENT
    return {"n": n, "wall_s": time.perf_counter() - t0,
            "baseline": statistics(run.baseline.time, run.baseline.channels, TRANSIENT),
            "tlac": statistics(run.tlac.time, run.tlac.channels, TRANSIENT),
            **outcome_of(run.baseline, run.tlac, keep)}


def steady_figures(n: int) -> dict:
    setup = default_setup()
    speeds = np.arange(4.0, 25.001, 0.05)
    op = operating_points(TurbineModel(setup.turbine, n), schedule_for(setup.controller,
                                                                      setup.turbine.generator.efficiency), speeds)
    return {"cp_max": float(op.cp.max()), "thrust_peak_mn": float(op.thrust.max() / 1e6)}


def main() -> dict:
    setup = default_setup()
    for _ in case_boxes(study_cases(), setup.box, setup.turbine.rotor.hub_height, resolve_cache_dir(None)):
        pass  # cached once before the pool starts (not timed)
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(
            2, mp_context=multiprocessing.get_context("spawn")) as ex:
        results = {r["n"]: r for r in ex.map(run_count, COUNTS, [tmp] * len(COUNTS))}
    ref = results[COUNTS[0]]
    se = outcome_standard_errors(ref["terms"], strata(study_cases()))
    out = {"outcome_se": se}
    for n in COUNTS:
        steady = steady_figures(n)
        row = {**steady, **results[n]["outcome"], "wall_s": results[n]["wall_s"]}
        if n != COUNTS[0]:
            ok, err, pp, in_se = meets(results[n], ref, se)
            row.update(meets=ok, max_set_error_pct=100 * err, max_outcome_pp=pp, max_outcome_in_se=in_se)
        out[f"n{n}"] = row
        errs = "" if n == COUNTS[0] else (f"; largest set-average error {row['max_set_error_pct']:.3f} %, outcome "
                                          f"{row['max_outcome_pp']:.3f} pp ({row['max_outcome_in_se']:.2f} standard "
                                          f"errors): {'meets' if row['meets'] else 'fails'} the criterion")
        print(f"{n:2d} elements: Cp max {steady['cp_max']:.4f}, thrust peak {steady['thrust_peak_mn']:.3f} MN, energy "
              f"loss {row['energy_loss_pct']:.3f} %, derated {row['derated_pct']:.2f} %{errs}", flush=True)
    out["steady"] = {n: steady_figures(n) for n in STEADY_COUNTS}
    print("steady curve: " + "; ".join(f"{n} elements Cp max {f['cp_max']:.4f}, thrust peak "
                                       f"{f['thrust_peak_mn']:.3f} MN" for n, f in out["steady"].items()))
    return out
