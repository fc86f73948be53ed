"""Instant replay: the TLAC supervisor run open loop on the stored estimates of baseline runs.

It answers where TLAC would trigger, with which set-point, for what fraction of the time per DLC
and at what energy cost, before any closed-loop re-run. Open loop means the derating cannot feed
back into the estimates.

The energy cost is an *estimate*, not a bound: the power above P_sp x P_rated that the baseline
run produced while the replay derates (P_sp < 1), integrated over the post-transient time. It is
exactly 0 when nothing derates (p_lim = 1, or no statistic above its threshold): the baseline's
own excursions above rated power are not a cost of TLAC. The closed loop differs from it where
derating feeds back into the estimates (later or earlier triggers) and through the controller's
transients; its measured error against closed-loop runs is stated in the README (``python
tests/bench/run.py preview_energy`` measures it on the reference set for a grid of parameter sets).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tlac_core.analysis.detector import DetectorStatistics, detector_statistics
from tlac_core.analysis.runs import RunData
from tlac_core.control import filters
from tlac_core.control.tlac import ThresholdTable, TlacParams, combine_setpoints, hold_long, long_mode_update

__all__ = ["ReplayResult", "replay"]


@dataclass(frozen=True, eq=False)
class ReplayResult:
    """Replay signals (n_cases, n_t) and figures; fractions and costs after each case's transient."""

    time: np.ndarray
    power_setpoint: np.ndarray  #: rate-limited set-point [-]
    demand: np.ndarray  #: set-point of the law before the rate limit [-]
    long_mode: np.ndarray  #: bool
    statistics: DetectorStatistics
    threshold_mean: np.ndarray  #: [1/s] at the filtered wind speed
    threshold_std: np.ndarray  #: [1/s]
    first_trigger: np.ndarray  #: (n_cases,) time of the first set-point below 1 [s], NaN if none
    derated_fraction: np.ndarray  #: (n_cases,) fraction of the time with set-point < 1
    energy_cost: np.ndarray  #: (n_cases,) estimated energy lost [J] (see the module docstring)
    energy: np.ndarray  #: (n_cases,) baseline energy [J]
    by_dlc: dict  #: {"ntm"|"etm": {"derated_fraction", "energy_cost_pct"}}
    elapsed_s: float  #: wall time of the replay [s]


def replay(runs: RunData, params: TlacParams, thresholds: ThresholdTable, cutoff: float,
           rated_power: float, statistics: DetectorStatistics | None = None) -> ReplayResult:
    """Run the detector on ``runs`` (baseline, with estimator channels); ``rated_power`` [W]."""
    started = time.perf_counter()
    st = statistics or detector_statistics(runs, cutoff, params.t_bs, params.t_bl)
    thr_m, thr_s = thresholds.at("mean", st.u_f), thresholds.at("std", st.u_f)
    demand = combine_setpoints(params, st.mean, st.std, thr_m, thr_s, st.u_f, st.short_ready[None, :])
    long_on = np.zeros(demand.shape, bool)
    if params.long_buffer and st.long_ready.any():
        thr_lm, thr_ls = thresholds.at("long_mean", st.u_f), thresholds.at("long_std", st.u_f)
        on = np.zeros(demand.shape[0], bool)
        for k in np.flatnonzero(st.long_ready):  # hysteresis is sequential
            on = long_mode_update(on, st.long_mean[:, k], st.long_std[:, k], thr_lm[:, k], thr_ls[:, k], True,
                                  params.long_hysteresis)
            long_on[:, k] = on
        demand = hold_long(params, demand, long_on, st.u_f)
    psp = filters.rate_limited(demand, params.rate_limit * runs.dt)
    after = runs.time[None, :] >= runs.cases["transient"].to_numpy(float)[:, None]
    derated = (psp < 1.0 - 1e-9) & after
    first = np.where(derated.any(axis=1), runs.time[np.argmax(derated, axis=1)], np.nan)
    power = np.asarray(runs["power_electrical"], float) if runs.has("power_electrical") else np.zeros(psp.shape)
    lost = np.where(derated, np.maximum(power - psp * rated_power, 0.0), 0.0)
    energy_cost = np.trapezoid(lost, dx=runs.dt, axis=1)
    energy = np.trapezoid(np.where(after, power, 0.0), dx=runs.dt, axis=1)
    frac = derated.sum(axis=1) / np.maximum(after.sum(axis=1), 1)
    by_dlc = {}
    for key, model in (("ntm", "NTM"), ("etm", "ETM")):
        sel = (runs.cases["model"] == model).to_numpy()
        by_dlc[key] = {
            "derated_fraction": float(derated[sel].sum() / max(after[sel].sum(), 1)) if sel.any() else None,
            "energy_cost_pct": float(100 * energy_cost[sel].sum() / energy[sel].sum()) if sel.any() else None,
        }
    return ReplayResult(runs.time, psp, demand, long_on, st, thr_m, thr_s, first, frac, energy_cost, energy,
                        by_dlc, time.perf_counter() - started)
