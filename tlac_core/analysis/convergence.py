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

__all__ = ["LOAD_CHANNELS", "STATISTICS", "statistics", "relative_errors", "Comparison"]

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
