"""The TLAC detector's statistics computed offline on stored estimator signals.

The same filters and buffers as the online supervisor (tlac_core.control.tlac): the estimates
are low-passed by the supervisor's own second-order filter (its offline twin
``Biquad.settled_run``, started in steady state), the resultant shear's running mean and std
come from the offline twin of the online running buffer, both from the start of the run as
online.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tlac_core.analysis.runs import RunData
from tlac_core.control import filters
from tlac_core.control.tlac import FILTER_DAMPING
from tlac_core.schema import ConfigError

__all__ = ["DetectorStatistics", "detector_statistics", "filtered_estimates", "lowpass_like_supervisor"]

ESTIMATES = ("est_u_eff", "est_delta_v", "est_delta_h")


def lowpass_like_supervisor(x: np.ndarray, cutoff: float, dt: float) -> np.ndarray:
    """The supervisor's low-pass along the last axis, from steady state at the first sample."""
    return filters.lowpass2(cutoff, FILTER_DAMPING, dt).settled_run(x)


@dataclass(frozen=True, eq=False)
class DetectorStatistics:
    """Detector signals (n_cases, n_t): filtered wind speed [m/s], resultant shear and its short-
    and long-buffer statistics [1/s]; ``short_ready`` / ``long_ready`` (n_t,) mark full buffers."""

    u_f: np.ndarray
    delta: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    long_mean: np.ndarray
    long_std: np.ndarray
    short_ready: np.ndarray
    long_ready: np.ndarray


def filtered_estimates(runs: RunData, cutoff: float) -> np.ndarray:
    """The estimates of ``runs`` low-passed as the supervisor does at ``cutoff`` [Hz]: (3, n_cases,
    n_t) for est_u_eff [m/s], est_delta_v and est_delta_h [1/s]. They depend on the cut-off alone,
    so parameter sets that share it can share them (``detector_statistics(..., filtered=)``)."""
    missing = [k for k in ESTIMATES if not runs.has(k)]
    if missing:
        raise ConfigError("runs", missing, "runs with the estimator's channels (est_u_eff, est_delta_v, est_delta_h)")
    dt = runs.dt
    if not 0 < cutoff < 0.5 / dt:
        raise ConfigError("cutoff", cutoff, f"0 < cutoff < {0.5 / dt:g} Hz (Nyquist of the stored signals)")
    return lowpass_like_supervisor(np.stack([np.asarray(runs[k], float) for k in ESTIMATES]), cutoff, dt)


def detector_statistics(runs: RunData, cutoff: float, t_bs: float, t_bl: float,
                        filtered: np.ndarray | None = None) -> DetectorStatistics:
    """Statistics of the supervisor on the stored estimates of ``runs`` (cut-off [Hz], buffer
    lengths [s]); ``filtered``: :func:`filtered_estimates` of the same runs and cut-off, when
    already computed."""
    if filtered is None:
        filtered = filtered_estimates(runs, cutoff)
    shape = (len(ESTIMATES), runs.n_cases, runs.time.size)
    if np.shape(filtered) != shape:
        raise ConfigError("filtered", np.shape(filtered), f"the filtered estimates of these runs, shape {shape}")
    u_f, dv, dh = filtered
    delta = np.hypot(dv, dh)
    dt = runs.dt
    n_s, n_l = max(1, round(t_bs / dt)), max(1, round(t_bl / dt))
    mean, std = filters.window_statistics(delta, n_s)
    l_mean, l_std = filters.window_statistics(delta, n_l)
    idx = np.arange(runs.time.size)
    return DetectorStatistics(u_f, delta, mean, std, l_mean, l_std, idx >= n_s - 1, idx >= n_l - 1)
