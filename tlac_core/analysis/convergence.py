"""Time-step convergence: 10-minute statistics of the load channels against a reference step.

A figure is one (channel, statistic) averaged over the cases of a set: the mean, the standard
deviation and the maximum of each case's signal after the transient. Its error at a step is
relative to the same figure at the reference (finest) step; the error of a mean is taken
relative to max(|mean|, std) so that a channel whose mean is near zero (yaw moment, in-plane
blade moment) is judged on the scale it varies on, not divided by almost nothing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

__all__ = ["LOAD_CHANNELS", "STATISTICS", "OUTCOMES", "statistics", "relative_errors", "Comparison", "outcome_terms",
           "outcomes", "outcome_standard_errors"]

#: channels compared (loads, deflections and the controlled quantities)
LOAD_CHANNELS = ("blade_root_moop_1", "blade_root_mip_1", "flap_deflection_1", "tower_base_fa",
                 "tower_top_displacement", "shaft_tilt", "shaft_yaw", "shaft_resultant", "thrust", "aero_torque",
                 "power_electrical", "rotor_speed", "pitch", "generator_torque")
STATISTICS = ("mean", "std", "max")


def statistics(time: np.ndarray, channels: Mapping[str, np.ndarray], transient: float,
               names: Sequence[str] = LOAD_CHANNELS) -> dict[tuple[str, str], np.ndarray]:
    """Per case (n,) mean, std and max of each of ``names`` (arrays (n, n_t) over ``time`` [s])
    after ``transient`` [s]."""
    keep = np.asarray(time) >= transient
    if not keep.any():
        raise ValueError(f"no sample after the transient of {transient:g} s")
    out = {}
    for name in names:
        x = np.asarray(channels[name], dtype=float)[:, keep]
        out[(name, "mean")] = x.mean(axis=1)
        out[(name, "std")] = x.std(axis=1)
        out[(name, "max")] = x.max(axis=1)
    return out


class Comparison(NamedTuple):
    """Errors of one step against the reference, per figure: of the set average (``set``) and the
    largest of a single case (``worst_case``), both as fractions."""

    set: dict[tuple[str, str], float]
    worst_case: dict[tuple[str, str], float]


def relative_errors(stats: Mapping[tuple[str, str], np.ndarray],
                    reference: Mapping[tuple[str, str], np.ndarray]) -> Comparison:
    """Relative errors of ``stats`` against ``reference`` (both from :func:`statistics` on the
    same cases); see the module doc for the scale of a mean's error."""
    set_err, worst = {}, {}
    for key, ref in reference.items():
        name, stat = key
        val = np.asarray(stats[key], dtype=float)
        ref = np.asarray(ref, dtype=float)
        if stat == "mean":
            scale_case = np.maximum(np.abs(ref), reference[(name, "std")])
            scale_set = max(abs(ref.mean()), reference[(name, "std")].mean())
        else:
            scale_case = np.abs(ref)
            scale_set = abs(ref.mean())
        scale_case = np.where(scale_case > 0, scale_case, np.inf)
        set_err[key] = float(abs(val.mean() - ref.mean()) / scale_set) if scale_set > 0 else 0.0
        worst[key] = float(np.max(np.abs(val - ref) / scale_case))
    return Comparison(set_err, worst)


#: the TLAC outcome of a study variant (percent): energy loss, time derated, and the change of the
#: mean over cases of the 10-minute tower-bottom fore-aft maximum
OUTCOMES = ("energy_loss_pct", "derated_pct", "tower_max_change_pct")


def outcome_terms(base: Mapping[str, np.ndarray], tlac: Mapping[str, np.ndarray], keep: np.ndarray) -> np.ndarray:
    """(5, n) per-case terms of the outcome, from the paired baseline and TLAC channels (n, n_t)
    after the transient (``keep``, (n_t,) bool): mean electrical power of each, the fraction of
    time derated, and the tower-bottom fore-aft maximum of each."""
    p_b = np.asarray(base["power_electrical"], float)[:, keep].mean(axis=1)
    p_t = np.asarray(tlac["power_electrical"], float)[:, keep].mean(axis=1)
    derated = np.asarray(tlac["tlac_active"], float)[:, keep].mean(axis=1)
    m_b = np.asarray(base["tower_base_fa"], float)[:, keep].max(axis=1)
    m_t = np.asarray(tlac["tower_base_fa"], float)[:, keep].max(axis=1)
    return np.stack([p_b, p_t, derated, m_b, m_t])


def outcomes(terms: np.ndarray) -> dict[str, np.ndarray]:
    """The OUTCOMES [%] of terms (5, n) or of resamples (5, n_boot, n): over the last axis, the
    energy loss 100 (1 - sum P_tlac / sum P_base), the mean time derated, and the change of the
    mean tower maximum."""
    p_b, p_t, derated, m_b, m_t = terms.mean(axis=-1)
    return {"energy_loss_pct": 100.0 * (1.0 - p_t / p_b), "derated_pct": 100.0 * derated,
            "tower_max_change_pct": 100.0 * (m_t / m_b - 1.0)}


def outcome_standard_errors(terms: np.ndarray, strata: Sequence, n_boot: int = 4000,
                            seed: int | np.random.Generator = 0) -> dict[str, float]:
    """Bootstrap standard error [%] of each outcome over the seeds: each resample draws, within each
    stratum (a case's model and wind speed, ``strata`` (n,)), as many cases as it holds, with
    replacement. The thresholds stay those of the runs, so their own scatter from seed to seed
    is left out, and the plug-in bootstrap's variance is (m - 1)/m of the unbiased one for m
    cases a stratum: both make the error small rather than large."""
    terms = np.asarray(terms, float)
    labels = np.asarray([str(s) for s in strata])
    if terms.ndim != 2 or terms.shape[1] != labels.size:
        raise ValueError(f"terms {terms.shape} do not match {labels.size} strata")
    rng = np.random.default_rng(seed)
    idx = np.empty((n_boot, labels.size), np.intp)
    for label in np.unique(labels):
        members = np.flatnonzero(labels == label)
        idx[:, members] = members[rng.integers(0, members.size, (n_boot, members.size))]
    return {k: float(np.std(v)) for k, v in outcomes(terms[:, idx]).items()}
