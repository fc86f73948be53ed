"""Time-step convergence study: dt 0.1 / 0.05 s with the classical RK4 and with Kutta's third order,
and dt 0.05 s with Heun's second order, against the finest step (dt 0.025 s, RK4).

Cases: the reference set's seeds 1, 3 and 5 (one per direction block): NTM and ETM at 10, 12 and
14 m/s, 18 cases x 700 s, statistics over the 600 s after the 100 s transient. The controller,
the estimator and the supervisor run once per integration step (at 1/dt: 10, 20, 40 Hz), their
filters designed for that step. The integrator (``SimulationConfig.integrator``): rk4, four
derivative evaluations and two wind samples a step, rk3, three and two, or heun, two and one.
Per variant: a baseline run, TLAC thresholds
fitted in-sample on it (default parameters), and the TLAC closed loop. The estimator runs
without its calibration (fitted for one setting only; the same raw estimator in every variant).

Printed: per (channel, statistic) the error of the set average against dt = 0.025 s (the worst
single case in brackets), for the baseline and the TLAC runs, and the TLAC outcome (energy loss,
time derated, change of the mean 10-minute tower-bottom maximum) in percentage points, with the
reference's standard error over the seeds (tlac_core.analysis.convergence.outcome_standard_errors).

Criterion of a variant: every set-average figure within 1 % of the reference, and every outcome
within a third of its standard error of the reference's. The outcome rests on thresholds
fitted in-sample on 18 cases, and any change of the model moves it by several % of its value
(blade elements, one wind sample a step: tests/bench/bench_elements.py and the README), so a
fixed 1 % of the value tests that sensitivity rather than the step. Against the outcome's own
uncertainty: a bias of a third of the standard error adds sqrt(1 + 1/9) - 1 = 5.4 % to its
root-mean-square error. The chosen variant is the cheapest that meets the criterion: the
largest step, then the lowest order.
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from tlac_core.analysis.convergence import (
    OUTCOMES,
    outcome_standard_errors,
    outcome_terms,
    outcomes,
    relative_errors,
    statistics,
)
from tlac_core.config import SimulationConfig
from tlac_core.control.tlac import TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.wind.boxes import case_boxes
from tlac_core.workflow.tlac import run_tlac

#: (dt [s], integrator); the first is the reference
VARIANTS = ((0.025, "rk4"), (0.1, "rk4"), (0.1, "rk3"), (0.05, "rk4"), (0.05, "rk3"), (0.05, "heun"))
SEEDS = (1, 3, 5)
TRANSIENT = 100.0
TOLERANCE = 0.01  # of a figure
OUTCOME_SE_FRACTION = 1.0 / 3.0  # of an outcome's standard error over the seeds


def study_cases():
    return [c for c in reference_set().cases() if c.seed in SEEDS]


def strata(cases) -> list[tuple]:
    """The bootstrap's stratum of each case: its turbulence model and wind speed."""
    return [(c.model, c.wind_speed) for c in cases]


def outcome_of(base, tlac, keep) -> dict:
    """The outcome (OUTCOMES, %) of paired runs and its per-case terms."""
    terms = outcome_terms(base.channels, tlac.channels, keep)
    return {"outcome": {k: float(v) for k, v in outcomes(terms).items()}, "terms": terms}


def label(variant) -> str:
    dt, integrator = variant
    return f"dt {dt:g} s {integrator}"


def run_variant(variant, root: str) -> dict:
    """Baseline and TLAC runs of the study cases at ``variant`` (dt, integrator); their statistics
    and the outcome."""
    dt, integrator = variant
    raw = default_setup().estimator.replace(calibrate=False)
    setup = default_setup(sim=SimulationConfig(dt=dt, integrator=integrator), estimator=raw)
    cases = study_cases()
    t0 = time.perf_counter()
    store = Store(Path(root) / f"dt{dt:g}-{integrator}")
    run = run_tlac(store, TlacParams(), cases, setup, thresholds="in-sample", cache_dir=resolve_cache_dir(None))
    wall = time.perf_counter() - t0
    keep = run.baseline.time >= TRANSIENT
    return {"variant": tuple(variant), "wall_s": wall,
            "baseline": statistics(run.baseline.time, run.baseline.channels, TRANSIENT),
            "tlac": statistics(run.tlac.time, run.tlac.channels, TRANSIENT),
            **outcome_of(run.baseline, run.tlac, keep)}


def meets(result: dict, ref: dict, se: dict) -> tuple[bool, float, float, float]:
    """(criterion met, largest set-average error, largest outcome difference [pp], largest outcome
    difference in standard errors ``se`` of the reference's outcome)."""
    errs = [max(relative_errors(result[k], ref[k]).set.values()) for k in ("baseline", "tlac")]
    diff = {k: abs(result["outcome"][k] - ref["outcome"][k]) for k in OUTCOMES}
    in_se = max(diff[k] / se[k] for k in OUTCOMES)
    return max(errs) <= TOLERANCE and in_se <= OUTCOME_SE_FRACTION, max(errs), max(diff.values()), in_se


def main() -> dict:
    setup = default_setup()
    t0 = time.perf_counter()
    for _ in case_boxes(study_cases(), setup.box, setup.turbine.rotor.hub_height, resolve_cache_dir(None)):
        pass  # one field per case, cached once before the pool starts (not timed)
    print(f"boxes ready in {time.perf_counter() - t0:.0f} s", flush=True)
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(
            2, mp_context=multiprocessing.get_context("spawn")) as ex:
        results = {r["variant"]: r for r in ex.map(run_variant, VARIANTS, [tmp] * len(VARIANTS))}
    ref_variant, *coarse = VARIANTS
    ref = results[ref_variant]
    comps = {v: {k: relative_errors(results[v][k], ref[k]) for k in ("baseline", "tlac")} for v in coarse}
    print(f"{len(study_cases())} cases x 700 s, statistics after {TRANSIENT:g} s; error of the set average against "
          f"{label(ref_variant)} [worst case], %")
    print(f"{'channel':24s}{'stat':5s}" + "".join(f"{label(v) + ' ' + k[:4]:>24s}" for v in coarse
                                                  for k in ("baseline", "tlac")))
    for key in ref["baseline"]:
        cells = "".join(f"{100 * comps[v][k].set[key]:11.3f} [{100 * comps[v][k].worst_case[key]:8.3f}]"
                        for v in coarse for k in ("baseline", "tlac"))
        print(f"{key[0]:24s}{key[1]:5s}{cells}")
    se = outcome_standard_errors(ref["terms"], strata(study_cases()))
    print(f"TLAC outcome [%] (standard error over the seeds at {label(ref_variant)}: "
          + ", ".join(f"{k} {se[k]:.3f}" for k in OUTCOMES) + "):")
    for v in VARIANTS:
        print(f"  {label(v)}: " + ", ".join(f"{k} {x:+.3f}" for k, x in results[v]["outcome"].items()))
    out = {"wall_s": {label(v): results[v]["wall_s"] for v in VARIANTS}, "outcome_se": se}
    for v in coarse:
        ok, err, pp, in_se = meets(results[v], ref, se)
        out[label(v)] = {"meets": ok, "max_set_error_pct": 100 * err, "max_outcome_pp": pp, "max_outcome_in_se": in_se}
        print(f"{label(v)}: largest set-average error {100 * err:.3f} %, largest outcome difference {pp:.3f} pp "
              f"({in_se:.2f} standard errors) -> {'meets' if ok else 'fails'} the criterion (1 %, 1/3); "
              f"wall {results[v]['wall_s']:.0f} s")
    passing = [v for v in coarse if out[label(v)]["meets"]]
    chosen = max(passing, key=lambda v: (v[0], -SimulationConfig(integrator=v[1]).order), default=ref_variant)
    print(f"cheapest variant meeting the criterion: {label(chosen)}")
    out["chosen"] = {"dt": chosen[0], "integrator": chosen[1]}
    out["max_abs_outcome"] = {label(v): float(np.max(np.abs(list(results[v]["outcome"].values())))) for v in VARIANTS}
    return out
