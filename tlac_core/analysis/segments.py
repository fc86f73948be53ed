"""Per-segment statistics of a set of runs (DESIGN.md 4.6): the table behind the separation
scatter, the estimation-error histograms and the segment exceedance curves.

Each case's first ``transient`` seconds are discarded; the rest is cut into consecutive
segments of ``segment_length`` seconds (six 100 s segments of a 700 s case with a 100 s
transient; 216 for the 36-case reference set). An incomplete tail shorter than one segment is
left out. Sample convention: segment k of a case covers the ``m = segment_length / dt`` samples
with times in ``[t_start, t_start + segment_length)``; every statistic except the energy uses
exactly those samples, so each sample belongs to one segment. The energy is the trapezoid over
the closed interval ``[t_start, t_start + segment_length]`` (it also uses the next segment's
first sample when there is one), so segment energies add up to the case energy of
:func:`tlac_core.analysis.energy.energy_table`.

Standard deviations are population ones (ddof = 0), as in :func:`tlac_core.wind.summarize`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import CASE_COLUMNS, RunData
from tlac_core.schema import ConfigError

__all__ = ["segment_bounds", "segment_table", "load_channels", "LOAD_CHANNELS", "SEGMENT_UNITS",
           "post_transient_start"]

#: Load channels always treated as loads when present (besides any other channel in N m).
LOAD_CHANNELS = ("tower_base_fa", "blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3",
                 "shaft_resultant")
BLADE_MOOP = ("blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3")

#: Units of the fixed columns of :func:`segment_table` (load columns ``<channel>_max`` /
#: ``<channel>_min`` are in N m; they are added to ``table.attrs["units"]`` too).
SEGMENT_UNITS = {
    "case": "-", "segment": "-", "t_start": "s", "t_end": "s", "n_samples": "-",
    "u_eff_mean": "m/s", "est_u_eff_mean": "m/s", "I_eff": "-", "est_I_eff": "-",
    "delta_mean": "1/s", "delta_std": "1/s", "est_delta_mean": "1/s", "est_delta_std": "1/s",
    "energy": "J", "power_mean": "W", "tlac_active_fraction": "-",
}


def _finite(name: str, a: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        raise ConfigError(name, f"{int(np.size(a) - np.isfinite(a).sum())} non-finite samples",
                          "finite numbers only")
    return a


def _sample_count(runs: RunData, segment_length: float) -> int:
    """Samples per segment; the length must be a whole number of sample intervals."""
    if runs.time.size < 2:
        raise ConfigError("runs.time", runs.time.size, "at least 2 samples")
    dt = runs.dt
    ok = isinstance(segment_length, (int, float)) and math.isfinite(segment_length) and segment_length > 0
    if not ok:
        raise ConfigError("segment_length", segment_length, "a positive number of seconds")
    m = int(round(segment_length / dt))
    if m < 2 or abs(m * dt - segment_length) > 1e-6 * segment_length:
        raise ConfigError("segment_length", segment_length,
                          f"a multiple (>= 2) of the sample interval ({dt:g} s)")
    return m


def post_transient_start(runs: RunData) -> np.ndarray:
    """Index of the first sample at or after each case's ``transient`` [s], shape (n_cases,)."""
    if runs.n_cases == 0:
        raise ConfigError("runs", 0, "at least one case")
    tr = np.asarray(runs.cases["transient"], float)
    if not np.all(np.isfinite(tr)) or np.any(tr < 0) or np.any(tr >= runs.time[-1]):
        raise ConfigError("runs.cases.transient", tr.tolist(), f">= 0 s and < {runs.time[-1]:g} s")
    # a thousandth of a sample of slack: transient = 100 s must select t = 100.0 despite rounding
    return np.searchsorted(runs.time, tr - 1e-3 * runs.dt, side="left")


def segment_bounds(runs: RunData, segment_length: float = 100.0) -> pd.DataFrame:
    """One row per complete segment: ``case`` (row of ``runs.cases``), ``segment`` (0-based within
    the case), ``i_start``/``i_stop`` (sample slice, stop exclusive), ``t_start``/``t_end`` [s]."""
    m = _sample_count(runs, segment_length)
    starts = post_transient_start(runs)
    rows = []
    for case, i0 in enumerate(starts):
        for k in range((runs.time.size - int(i0)) // m):
            a = int(i0) + k * m
            rows.append((case, k, a, a + m, float(runs.time[a]), float(runs.time[a]) + segment_length))
    if not rows:
        raise ConfigError("segment_length", segment_length,
                          "at most the post-transient duration of at least one case")
    return pd.DataFrame(rows, columns=["case", "segment", "i_start", "i_stop", "t_start", "t_end"])


def load_channels(runs: RunData) -> list[str]:
    """Channels treated as loads: :data:`LOAD_CHANNELS` present, then every other channel whose
    unit is ``N m``, in channel order."""
    named = [c for c in LOAD_CHANNELS if runs.has(c)]
    others = [c for c in runs.channels if c not in named and runs.units.get(c, ("",))[0] == "N m"]
    return named + others


def _segmented(runs: RunData, name: str, i0: int, n_seg: int, m: int, case: int) -> np.ndarray:
    x = np.asarray(runs[name][case, i0:i0 + n_seg * m], float).reshape(n_seg, m)
    return _finite(f"channel {name}", x)


def segment_table(runs: RunData, segment_length: float = 100.0) -> pd.DataFrame:
    """Statistics of every complete post-transient segment of every case.

    Columns (units also in ``table.attrs["units"]``):

    - the case columns :data:`~tlac_core.analysis.runs.CASE_COLUMNS`, ``case`` (row index in
      ``runs.cases``), ``segment`` (0-based), ``t_start``, ``t_end`` [s], ``n_samples``;
    - ``u_eff_mean``, ``est_u_eff_mean`` [m/s]: mean actual / estimated rotor-average speed;
    - ``I_eff``, ``est_I_eff`` [-]: std / mean of ``u_eff`` / ``est_u_eff``;
    - ``delta_mean``, ``delta_std``, ``est_delta_mean``, ``est_delta_std`` [1/s]: mean and std of
      the resultant shear ``hypot(delta_h, delta_v)`` (actual / estimated);
    - ``<load>_max``, ``<load>_min`` [N m] for every channel of :func:`load_channels`, and
      ``blade_root_moop_max`` / ``blade_root_moop_min`` over all blades present;
    - ``energy`` [J] (trapezoid of ``power_electrical`` over the segment) and ``power_mean`` [W];
    - ``tlac_active_fraction`` [-]: fraction of samples with ``tlac_active`` >= 0.5.

    A wind, energy or TLAC column whose channels are missing is present and NaN, so the table
    has the same schema for every set; load columns exist only for the channels present.
    """
    bounds = segment_bounds(runs, segment_length)
    m = _sample_count(runs, segment_length)
    dt = runs.dt
    loads = load_channels(runs)
    blades = [c for c in BLADE_MOOP if runs.has(c)]
    n_t = runs.time.size
    parts = []
    for case, rows in bounds.groupby("case", sort=True):
        i0, n_seg = int(rows["i_start"].iloc[0]), len(rows)

        def seg(name: str, i0=i0, n_seg=n_seg, case=case) -> np.ndarray:
            return _segmented(runs, name, i0, n_seg, m, case)

        nan = np.full(n_seg, np.nan)
        out: dict[str, np.ndarray] = {}
        for prefix in ("", "est_"):
            u_name = f"{prefix}u_eff"
            if runs.has(u_name):
                u = seg(u_name)
                mean = u.mean(axis=1)
                out[f"{u_name}_mean"], out[f"{prefix}I_eff"] = mean, u.std(axis=1) / mean
            else:
                out[f"{u_name}_mean"], out[f"{prefix}I_eff"] = nan, nan
            if runs.has(f"{prefix}delta_h") and runs.has(f"{prefix}delta_v"):
                d = np.hypot(seg(f"{prefix}delta_h"), seg(f"{prefix}delta_v"))
                out[f"{prefix}delta_mean"], out[f"{prefix}delta_std"] = d.mean(axis=1), d.std(axis=1)
            else:
                out[f"{prefix}delta_mean"], out[f"{prefix}delta_std"] = nan, nan
        for name in loads:
            x = seg(name)
            out[f"{name}_max"], out[f"{name}_min"] = x.max(axis=1), x.min(axis=1)
        if blades:
            out["blade_root_moop_max"] = np.max([out[f"{b}_max"] for b in blades], axis=0)
            out["blade_root_moop_min"] = np.min([out[f"{b}_min"] for b in blades], axis=0)
        if runs.has("power_electrical"):
            # closed interval: one sample more than the segment when the series has it
            p = _finite("channel power_electrical",
                        np.asarray(runs["power_electrical"][case, i0:min(i0 + n_seg * m + 1, n_t)], float))
            out["energy"] = np.array([np.trapezoid(p[k * m:(k + 1) * m + 1], dx=dt) for k in range(n_seg)])
            out["power_mean"] = p[:n_seg * m].reshape(n_seg, m).mean(axis=1)
        else:
            out["energy"], out["power_mean"] = nan, nan
        out["tlac_active_fraction"] = ((seg("tlac_active") >= 0.5).mean(axis=1)
                                       if runs.has("tlac_active") else nan)
        head = {col: runs.cases[col].iloc[case] for col in CASE_COLUMNS}
        head |= {"case": case, "segment": rows["segment"].to_numpy(), "t_start": rows["t_start"].to_numpy(),
                 "t_end": rows["t_end"].to_numpy(), "n_samples": m}
        frame = pd.DataFrame(head | out)
        parts.append(frame)
    table = pd.concat(parts, ignore_index=True)
    units = {c: "" for c in CASE_COLUMNS} | {"wind_speed": "m/s", "direction_deg": "deg", "transient": "s"}
    units |= SEGMENT_UNITS | {c: "N m" for c in table.columns if c.endswith(("_max", "_min"))}
    table.attrs["units"] = {c: units.get(c, "") for c in table.columns}
    return table
