"""Energy production and the energy cost of TLAC (DESIGN.md 4.6).

Energy per case [J]: trapezoid of ``power_electrical`` over the post-transient part of the run.
Losses are *baseline minus TLAC* (positive = energy lost), in J and in percent of the baseline.
Baseline and TLAC cases are paired on (model, wind_speed, seed, direction_deg).

AEP weighting: NTM (DLC 1.2) is normal operation, so only NTM cases enter the AEP-weighted loss;
the ETM loss is reported apart. Each NTM wind speed of the set stands for a wind-speed bin (by
default of the width of the speeds' spacing, centred on it); its weight is the Rayleigh
probability of the bin for the turbine class's annual mean ``V_ave = 0.2 V_ref``,
``F(v) = 1 - exp(-pi/4 (v / V_ave)^2)``. ``AEP = 8766 h * 3600 s/h * sum(P_mean(v) p_bin(v))``.

This AEP covers *only the set's wind-speed bins* (9-15 m/s for the reference set), not the whole
power curve from cut-in to cut-out: it is the energy per year produced while the wind is in those
bins. The absolute figure is therefore well below the turbine's real AEP, and the percentage is
relative to the energy in those bins only. Against a full-curve AEP the same joules would be a
smaller percentage (by the ratio of the bins' AEP to the full AEP), provided TLAC costs nothing
outside the bins; TLAC derating at speeds outside them (its band is 8-16 m/s) is not counted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import _finite, post_transient_start
from tlac_core.config import TURBINE_CLASSES
from tlac_core.schema import ConfigError

__all__ = ["MATCH_KEYS", "HOURS_PER_YEAR", "EnergyLoss", "AEPLoss", "energy_table", "match_cases",
           "energy_loss", "wind_speed_bins", "rayleigh_bin_probability", "aep_loss", "derating_events"]

MATCH_KEYS = ("model", "wind_speed", "seed", "direction_deg")
HOURS_PER_YEAR = 8766.0  #: [h], 365.25 days


@dataclass(frozen=True, eq=False)
class EnergyLoss:
    """``per_case``: matched cases (baseline order) with ``energy_baseline``, ``energy_tlac``,
    ``loss`` [J] and ``loss_percent``; ``by_dlc``: the same summed per (dlc, model);
    ``by_wind_speed``: summed per (dlc, model, wind_speed) [m/s]; each with ``n_cases``."""

    per_case: pd.DataFrame
    by_dlc: pd.DataFrame
    by_wind_speed: pd.DataFrame


@dataclass(frozen=True, eq=False)
class AEPLoss:
    """AEP over the set's NTM wind-speed bins (see the module docstring: not the full curve).

    ``table``: per NTM wind speed ``wind_speed``, ``bin_lo``, ``bin_hi`` [m/s], ``probability``
    [-], ``power_baseline``, ``power_tlac`` [W] (mean over the NTM cases at that speed),
    ``aep_baseline``, ``aep_tlac``, ``aep_loss`` [J/year] and ``loss_percent``; ``aep_baseline``,
    ``aep_tlac``, ``aep_loss`` [J/year] and ``loss_percent`` [%] are the sums; ``v_ave`` [m/s];
    ``etm``: ETM energy loss per wind speed (not weighted) and ``etm_loss_percent`` over all ETM
    cases (NaN without ETM cases)."""

    table: pd.DataFrame
    aep_baseline: float
    aep_tlac: float
    aep_loss: float
    loss_percent: float
    v_ave: float
    etm: pd.DataFrame
    etm_loss_percent: float


def _power(runs: RunData, name: str) -> np.ndarray:
    if not runs.has("power_electrical"):
        raise ConfigError(name, "no channel power_electrical", "runs with power_electrical [W]")
    return _finite(f"{name}: channel power_electrical", np.asarray(runs["power_electrical"], float))


def energy_table(runs: RunData) -> pd.DataFrame:
    """The case table with ``energy`` [J] (post-transient trapezoid), ``duration`` [s] and
    ``power_mean`` [W] = energy / duration."""
    p, starts = _power(runs, "runs"), post_transient_start(runs)
    out = runs.cases.copy()
    out["energy"] = [np.trapezoid(p[i, a:], runs.time[a:]) for i, a in enumerate(starts)]
    out["duration"] = runs.time[-1] - runs.time[starts]
    out["power_mean"] = out["energy"] / out["duration"]
    return out


def _keys(cases: pd.DataFrame, name: str) -> list[tuple]:
    keys = [(m, round(float(v), 6), int(s), round(float(d), 6))
            for m, v, s, d in cases[list(MATCH_KEYS)].itertuples(index=False)]
    if len(set(keys)) != len(keys):
        raise ConfigError(name, "duplicate cases", "unique (" + ", ".join(MATCH_KEYS) + ") per case")
    return keys


def match_cases(baseline: RunData, tlac: RunData) -> np.ndarray:
    """Index into ``tlac.cases`` of each baseline case's partner (same model, wind_speed, seed,
    direction_deg). Both sets must hold the same cases (any order) on the same time grid."""
    kb, kt = _keys(baseline.cases, "baseline"), _keys(tlac.cases, "tlac")
    if set(kb) != set(kt):
        missing = sorted(set(kb) ^ set(kt), key=str)[:3]
        raise ConfigError("tlac", f"unmatched cases {missing}",
                          "the baseline's cases, matched on " + ", ".join(MATCH_KEYS))
    if baseline.time.shape != tlac.time.shape or not np.allclose(baseline.time, tlac.time):
        raise ConfigError("tlac.time", f"{tlac.time.size} samples",
                          f"the baseline's grid ({baseline.time.size} samples)")
    where = {k: i for i, k in enumerate(kt)}
    idx = np.array([where[k] for k in kb])
    tr_b, tr_t = baseline.cases["transient"].to_numpy(float), tlac.cases["transient"].to_numpy(float)
    if not np.allclose(tr_b, tr_t[idx]):
        raise ConfigError("tlac.cases.transient", tr_t.tolist(), "the baseline's transients")
    return idx


def _summed(per_case: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    g = per_case.groupby(by, sort=True)
    out = g[["energy_baseline", "energy_tlac", "loss"]].sum()
    out.insert(0, "n_cases", g.size())
    out["loss_percent"] = 100.0 * out["loss"] / out["energy_baseline"]
    return out.reset_index()


def energy_loss(baseline: RunData, tlac: RunData) -> EnergyLoss:
    """Energy per matched case and its loss, per case, per DLC and per wind speed."""
    idx = match_cases(baseline, tlac)
    eb, et = energy_table(baseline), energy_table(tlac).iloc[idx].reset_index(drop=True)
    per_case = eb.drop(columns=["energy", "power_mean"])
    per_case["energy_baseline"], per_case["energy_tlac"] = eb["energy"], et["energy"].to_numpy()
    per_case["loss"] = per_case["energy_baseline"] - per_case["energy_tlac"]
    per_case["loss_percent"] = 100.0 * per_case["loss"] / per_case["energy_baseline"]
    return EnergyLoss(per_case=per_case, by_dlc=_summed(per_case, ["dlc", "model"]),
                      by_wind_speed=_summed(per_case, ["dlc", "model", "wind_speed"]))


def wind_speed_bins(wind_speeds: Sequence[float]) -> np.ndarray:
    """Bin edges [m/s] around sorted unique speeds: midpoints between neighbours, and half the
    neighbouring spacing beyond the ends (width = spacing, centred, for evenly spaced speeds); a
    single speed gets a bin of 2 m/s. The lowest edge is clipped at 0."""
    v = np.unique(np.round(np.asarray(wind_speeds, float), 6))
    if v.size < 1 or not np.all(np.isfinite(v)) or v[0] < 0:
        raise ConfigError("wind_speeds", v.tolist(), "at least one speed >= 0 m/s (or explicit bin_edges)")
    if v.size == 1:
        return np.array([max(0.0, v[0] - 1.0), v[0] + 1.0])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[max(0.0, v[0] - (mid[0] - v[0]))], mid, [v[-1] + (v[-1] - mid[-1])]])


def rayleigh_bin_probability(edges, v_ave: float) -> np.ndarray:
    """Probability of each bin between consecutive ``edges`` [m/s] for the Rayleigh distribution
    of annual mean ``v_ave`` [m/s]: F(hi) - F(lo), F(v) = 1 - exp(-pi/4 (v / v_ave)^2)."""
    e = np.asarray(edges, float)
    if e.ndim != 1 or e.size < 2 or not np.all(np.isfinite(e)) or e[0] < 0 or np.any(np.diff(e) <= 0):
        raise ConfigError("bin_edges", np.asarray(edges).tolist(), "increasing edges >= 0 m/s")
    if not (isinstance(v_ave, (int, float)) and math.isfinite(v_ave) and v_ave > 0):
        raise ConfigError("v_ave", v_ave, "a positive wind speed [m/s]")
    cdf = 1.0 - np.exp(-np.pi / 4.0 * (e / v_ave) ** 2)
    return np.diff(cdf)


def aep_loss(baseline: RunData, tlac: RunData, turbine_class: str = "I", v_ave: float | None = None,
             bin_edges: Sequence[float] | None = None) -> AEPLoss:
    """AEP-weighted energy loss of TLAC over the NTM wind speeds of the set (module docstring).

    ``v_ave`` [m/s] overrides ``0.2 V_ref(turbine_class)``; ``bin_edges`` [m/s] (n_speeds + 1,
    one bin per NTM speed, each speed inside its bin) override :func:`wind_speed_bins`."""
    if turbine_class not in TURBINE_CLASSES:
        raise ConfigError("turbine_class", turbine_class, "one of " + ", ".join(TURBINE_CLASSES))
    v_ave = 0.2 * TURBINE_CLASSES[turbine_class] if v_ave is None else v_ave
    per_case = energy_loss(baseline, tlac).per_case
    p_b = per_case["energy_baseline"] / per_case["duration"]
    p_t = per_case["energy_tlac"] / per_case["duration"]
    per_case = per_case.assign(power_baseline=p_b, power_tlac=p_t, v=np.round(per_case["wind_speed"], 6))
    ntm = per_case[per_case["model"] == "NTM"]
    if ntm.empty:
        raise ConfigError("baseline", "no NTM case", "a set with NTM (DLC 1.2) cases")
    g = ntm.groupby("v", sort=True)[["power_baseline", "power_tlac"]].mean()
    speeds = g.index.to_numpy(float)
    edges = wind_speed_bins(speeds) if bin_edges is None else np.asarray(bin_edges, float)
    prob = rayleigh_bin_probability(edges, v_ave)
    if prob.size != speeds.size or np.any(speeds < edges[:-1]) or np.any(speeds > edges[1:]):
        raise ConfigError("bin_edges", edges.tolist(), f"{speeds.size + 1} edges, one bin around each of "
                          + ", ".join(f"{v:g}" for v in speeds) + " m/s")
    seconds = HOURS_PER_YEAR * 3600.0
    table = pd.DataFrame({"wind_speed": speeds, "bin_lo": edges[:-1], "bin_hi": edges[1:],
                          "probability": prob, "power_baseline": g["power_baseline"].to_numpy(),
                          "power_tlac": g["power_tlac"].to_numpy()})
    table["aep_baseline"] = seconds * table["power_baseline"] * prob
    table["aep_tlac"] = seconds * table["power_tlac"] * prob
    table["aep_loss"] = table["aep_baseline"] - table["aep_tlac"]
    table["loss_percent"] = 100.0 * table["aep_loss"] / table["aep_baseline"]
    ab, at = float(table["aep_baseline"].sum()), float(table["aep_tlac"].sum())
    etm_cases = per_case[per_case["model"] == "ETM"]
    etm = _summed(etm_cases, ["wind_speed"]) if not etm_cases.empty else pd.DataFrame(
        columns=["wind_speed", "n_cases", "energy_baseline", "energy_tlac", "loss", "loss_percent"])
    etm_pct = (100.0 * etm_cases["loss"].sum() / etm_cases["energy_baseline"].sum()
               if not etm_cases.empty else float("nan"))
    return AEPLoss(table=table, aep_baseline=ab, aep_tlac=at, aep_loss=ab - at,
                   loss_percent=100.0 * (ab - at) / ab,
                   v_ave=float(v_ave), etm=etm, etm_loss_percent=float(etm_pct))


def derating_events(tlac: RunData, baseline: RunData, signal: str | None = None,
                    threshold: float = 1.0) -> pd.DataFrame:
    """Maximal intervals where TLAC derates, and the energy they cost against the baseline.

    ``signal``: "power_setpoint" (derating where it is below ``threshold`` - 1e-9) or
    "tlac_active" (where it is >= 0.5); default power_setpoint when present. Only post-transient
    samples count (an event running into the transient is clipped at its end). Each sample stands
    for one sample interval dt (sample and hold): an event of k samples starting at t_start lasts
    k dt, and its ``energy_lost`` [J] = dt * sum over its samples of (P_baseline - P_tlac). The
    lag of the power after the set-point returns is not attributed to the event (it stays in
    the case's total loss). Columns: ``case`` (row of ``tlac.cases``), label, model, dlc,
    wind_speed, seed, direction_deg, ``event``, ``t_start``, ``t_end``, ``duration`` [s],
    ``setpoint_min`` [-] (NaN with tlac_active), ``energy_tlac``, ``energy_baseline``,
    ``energy_lost`` [J]."""
    if signal is None:
        signal = "power_setpoint" if tlac.has("power_setpoint") else "tlac_active"
    if signal not in ("power_setpoint", "tlac_active"):
        raise ConfigError("signal", signal, "'power_setpoint' or 'tlac_active'")
    if not tlac.has(signal):
        raise ConfigError("signal", signal, "a channel of the TLAC runs: " + ", ".join(sorted(tlac.channels)))
    # pair every TLAC case with its baseline (match_cases maps baseline -> tlac)
    to_tlac = match_cases(baseline, tlac)
    to_base = np.empty_like(to_tlac)
    to_base[to_tlac] = np.arange(to_tlac.size)
    s = _finite(f"channel {signal}", np.asarray(tlac[signal], float))
    on = s < threshold - 1e-9 if signal == "power_setpoint" else s >= 0.5
    p_t, p_b = _power(tlac, "tlac"), _power(baseline, "baseline")
    dt, t = tlac.dt, tlac.time
    columns = ["case", "label", "model", "dlc", "wind_speed", "seed", "direction_deg", "event", "t_start",
               "t_end", "duration", "setpoint_min", "energy_tlac", "energy_baseline", "energy_lost"]
    rows = []
    for i, a in enumerate(post_transient_start(tlac)):
        mask = np.zeros(t.size + 2, bool)
        mask[1 + a:-1] = on[i, a:]
        edges = np.flatnonzero(np.diff(mask.astype(np.int8)))
        case = tlac.cases.iloc[i]
        for k, (lo, hi) in enumerate(zip(edges[::2], edges[1::2], strict=True)):  # samples lo..hi-1
            e_t, e_b = dt * p_t[i, lo:hi].sum(), dt * p_b[to_base[i], lo:hi].sum()
            rows.append([i, case["label"], case["model"], case["dlc"], case["wind_speed"], case["seed"],
                         case["direction_deg"], k, float(t[lo]), float(t[lo]) + (hi - lo) * dt,
                         (hi - lo) * dt,
                         float(s[i, lo:hi].min()) if signal == "power_setpoint" else float("nan"),
                         e_t, e_b, e_b - e_t])
    return pd.DataFrame(rows, columns=columns)
