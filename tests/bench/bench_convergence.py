"""Time-step convergence study: dt 0.1 / 0.05 / 0.025 s against the finest step.

Cases: the reference set's seeds 1, 3 and 5 (one per direction block): NTM and ETM at 10, 12 and
14 m/s, 18 cases x 700 s, statistics over the 600 s after the 100 s transient. The controller,
the estimator and the supervisor run once per integration step (at 1/dt: 10, 20, 40 Hz), their
filters designed for that step. Per step: a baseline run, TLAC thresholds fitted in-sample on
it (default parameters), and the TLAC closed loop. The estimator runs without its calibration
(fitted for one step only; the same raw estimator at every step).

Printed: per (channel, statistic) the error of the set average against dt = 0.025 s (the worst
single case in brackets), for the baseline and the TLAC runs, and the TLAC outcome (energy loss,
time derated, change of the mean 10-minute tower-bottom maximum) in percentage points. Criterion
of a step: every set-average figure within 1 %, every outcome within 1 percentage point.
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from tlac_core.analysis.convergence import relative_errors, statistics
from tlac_core.config import SimulationConfig
from tlac_core.control.tlac import TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.wind.boxes import case_boxes
from tlac_core.workflow.tlac import run_tlac

STEPS = (0.1, 0.05, 0.025)
SEEDS = (1, 3, 5)
TRANSIENT = 100.0
TOLERANCE = 0.01  # of a figure; outcomes: percentage points / 100


def study_cases():
    return [c for c in reference_set().cases() if c.seed in SEEDS]


def _outcome(base, tlac, keep) -> dict[str, float]:
    p_b = base["power_electrical"][:, keep].mean()
    p_t = tlac["power_electrical"][:, keep].mean()
    m_b = base["tower_base_fa"][:, keep].max(axis=1).mean()
    m_t = tlac["tower_base_fa"][:, keep].max(axis=1).mean()
    return {"energy_loss_pct": float(100.0 * (1.0 - p_t / p_b)),
            "derated_pct": float(100.0 * tlac["tlac_active"][:, keep].mean()),
            "tower_max_change_pct": float(100.0 * (m_t / m_b - 1.0))}


def run_step(dt: float, root: str) -> dict:
    """Baseline and TLAC runs of the study cases at ``dt``; their statistics and the outcome."""
    raw = default_setup().estimator.replace(calibrate=False)
    setup = default_setup(sim=SimulationConfig(dt=dt), estimator=raw)
    cases = study_cases()
    t0 = time.perf_counter()
    run = run_tlac(Store(Path(root) / f"dt{dt:g}"), TlacParams(), cases, setup, thresholds="in-sample",
                   cache_dir=resolve_cache_dir(None))
    wall = time.perf_counter() - t0
    keep = run.baseline.time >= TRANSIENT
    return {"dt": dt, "wall_s": wall,
            "baseline": statistics(run.baseline.time, run.baseline.channels, TRANSIENT),
            "tlac": statistics(run.tlac.time, run.tlac.channels, TRANSIENT),
            "outcome": _outcome(run.baseline, run.tlac, keep)}


def meets(result: dict, ref: dict) -> tuple[bool, float, float]:
    """(criterion met, largest set-average error, largest outcome difference [pp])."""
    errs = [max(relative_errors(result[k], ref[k]).set.values()) for k in ("baseline", "tlac")]
    pp = max(abs(result["outcome"][k] - ref["outcome"][k]) for k in ref["outcome"])
    return max(errs) <= TOLERANCE and pp <= 100 * TOLERANCE, max(errs), pp


def main() -> dict:
    setup = default_setup()
    t0 = time.perf_counter()
    for _ in case_boxes(study_cases(), setup.box, setup.turbine.rotor.hub_height, resolve_cache_dir(None)):
        pass  # one field per case, cached once before the pool starts (not timed)
    print(f"boxes ready in {time.perf_counter() - t0:.0f} s", flush=True)
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(
            2, mp_context=multiprocessing.get_context("spawn")) as ex:
        results = {r["dt"]: r for r in ex.map(run_step, sorted(STEPS), [tmp] * len(STEPS))}
    ref = results[min(STEPS)]
    coarse = [dt for dt in sorted(STEPS, reverse=True) if dt != min(STEPS)]
    comps = {dt: {k: relative_errors(results[dt][k], ref[k]) for k in ("baseline", "tlac")} for dt in coarse}
    print(f"{len(study_cases())} cases x 700 s, statistics after {TRANSIENT:g} s; error of the set average against "
          f"dt = {min(STEPS):g} s [worst case], %")
    head = "".join(f"{'dt ' + format(dt, 'g') + ' ' + k[:4]:>22s}" for dt in coarse for k in ("baseline", "tlac"))
    print(f"{'channel':24s}{'stat':5s}{head}")
    for key in ref["baseline"]:
        cells = "".join(f"{100 * comps[dt][k].set[key]:9.3f} [{100 * comps[dt][k].worst_case[key]:8.3f}]"
                        for dt in coarse for k in ("baseline", "tlac"))
        print(f"{key[0]:24s}{key[1]:5s}{cells}")
    print("TLAC outcome [%]: " + "   ".join(
        f"dt {dt:g}: " + ", ".join(f"{k} {v:+.3f}" for k, v in results[dt]["outcome"].items()) for dt in sorted(STEPS)))
    out = {"wall_s": {dt: results[dt]["wall_s"] for dt in STEPS}}
    for dt in coarse:
        ok, err, pp = meets(results[dt], ref)
        out[f"dt{dt:g}"] = {"meets": ok, "max_set_error_pct": 100 * err, "max_outcome_pp": pp}
        print(f"dt {dt:g} s: largest set-average error {100 * err:.3f} %, largest outcome difference {pp:.3f} pp "
              f"-> {'meets' if ok else 'fails'} the criterion (1 %, 1 pp); wall {results[dt]['wall_s']:.0f} s")
    chosen = max([dt for dt in coarse if out[f"dt{dt:g}"]["meets"]], default=min(STEPS))
    print(f"largest step meeting the criterion: {chosen:g} s")
    out["chosen_dt"] = chosen
    out["max_abs_outcome"] = {dt: float(np.max(np.abs(list(results[dt]["outcome"].values())))) for dt in STEPS}
    return out
