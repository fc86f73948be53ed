"""Fatigue: damage-equivalent loads (DELs) by rainflow counting, lifetime-weighted over wind speed.

Counting: the ``rainflow`` package (PyPI, ASTM E1049-85 section 5.4.4 three-point method). Chosen
over fatpack because it implements the standard as written, is pure Python with no dependencies
and is the more widely used of the two. Residue: ASTM counts every range left in the residue
after the last reversal as a *half* cycle (count 0.5); fatpack's usual recipe instead closes the
residue into full cycles (``concatenate_reversals(residue, residue)``), which on a 600 s signal
gives about 3 % more damage. Reversals are found with numpy first (equal neighbours merged, the
first and last samples kept, as the package does) and only they are handed to the package.

DEL of a signal of duration T [s] at the equivalent frequency f_eq (1 Hz):
``DEL = (sum_i n_i S_i^m / (f_eq T))^(1/m)`` with ranges S_i [N m] and counts n_i. The damage
rate ``d = sum_i n_i S_i^m / T`` is what averages over cases.

Channels (Woehler exponent m): ``tower_fa`` = ``tower_base_fa`` (m = 4, welded steel);
``blade_flap`` = ``blade_root_moop_1..3`` (m = 10, glass-fibre composite; the damage rate is
the mean over the blades, i.e. the DEL of one blade); ``shaft`` = the bending moment that a
shaft-fixed fibre sees, ``shaft_tilt cos(azimuth) + shaft_yaw sin(azimuth)`` (m = 4, forged
steel): the main shaft rotates, so its fatigue cycle is the once-per-revolution reversal of the
non-rotating moment, which neither the stationary tilt moment nor the resultant (>= 0) carries.

Lifetime weighting: only NTM (DLC 1.2, normal operation) counts. Each NTM wind speed of the set
stands for its bin (:func:`tlac_core.analysis.energy.wind_speed_bins`), weighted by the
Rayleigh probability of the bin for the turbine class (``V_ave = 0.2 V_ref``); the lifetime DEL
is ``(sum_v P_v dbar_v / (f_eq sum_v P_v))^(1/m)``, dbar_v the mean damage rate of the cases at
v: the 1 Hz DEL over the time the wind spends in the set's bins (not the full power curve).
Post-transient samples only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tlac_core.analysis.energy import match_cases, rayleigh_bin_probability, wind_speed_bins
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import post_transient_start
from tlac_core.config import TURBINE_CLASSES
from tlac_core.schema import ConfigError

__all__ = ["WOEHLER_EXPONENTS", "FATIGUE_CHANNELS", "reversals", "rainflow_cycles", "damage_sum",
           "damage_equivalent_load", "damage_rates", "lifetime_del", "FatigueChange", "del_change"]

#: report name -> Woehler exponent m
WOEHLER_EXPONENTS = {"tower_fa": 4.0, "blade_flap": 10.0, "shaft": 4.0}
#: report name -> stored channels it is built from
FATIGUE_CHANNELS = {"tower_fa": ("tower_base_fa",),
                    "blade_flap": ("blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3"),
                    "shaft": ("shaft_tilt", "shaft_yaw", "azimuth")}


def reversals(x) -> np.ndarray:
    """The turning points of ``x``: first and last sample and every local extremum (runs of equal
    values count once)."""
    a = np.asarray(x, float).ravel()
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise ConfigError("signal", f"{a.size} samples", "a non-empty finite signal")
    keep = np.concatenate([[True], np.diff(a) != 0])
    a = a[keep]
    if a.size < 3:
        return a
    d = np.diff(a)
    turn = np.flatnonzero(d[:-1] * d[1:] < 0) + 1
    return a[np.concatenate([[0], turn, [a.size - 1]])]


def rainflow_cycles(x) -> tuple[np.ndarray, np.ndarray]:
    """(ranges, counts) of the ASTM rainflow count of ``x`` (half cycles count 0.5)."""
    import rainflow

    r = reversals(x)
    if r.size < 2:
        return np.zeros(0), np.zeros(0)
    cycles = [(rng, n) for rng, _mean, n, _i, _j in rainflow.extract_cycles(r.tolist())]
    if not cycles:
        return np.zeros(0), np.zeros(0)
    out = np.asarray(cycles, float)
    return out[:, 0], out[:, 1]


def damage_sum(x, m: float) -> float:
    """sum_i n_i S_i^m of the rainflow count of ``x`` [unit^m]."""
    if not (isinstance(m, (int, float)) and m > 0):
        raise ConfigError("m", m, "a positive Woehler exponent")
    s, n = rainflow_cycles(x)
    return float(np.sum(n * s ** m))


def damage_equivalent_load(x, m: float, duration: float, f_eq: float = 1.0) -> float:
    """DEL [unit of x] of ``x`` lasting ``duration`` [s] at ``f_eq`` [Hz] equivalent cycles."""
    if not (isinstance(duration, (int, float)) and duration > 0 and f_eq > 0):
        raise ConfigError("duration", duration, "a positive duration [s] and f_eq [Hz]")
    return (damage_sum(x, m) / (f_eq * duration)) ** (1.0 / m)


def _signal(runs: RunData, name: str, case: int, a: int) -> list[np.ndarray] | None:
    chans = FATIGUE_CHANNELS[name]
    if not all(runs.has(c) for c in chans):
        return None
    if name == "shaft":
        phi = np.asarray(runs["azimuth"][case, a:], float)
        tilt, yaw = (np.asarray(runs[c][case, a:], float) for c in ("shaft_tilt", "shaft_yaw"))
        return [tilt * np.cos(phi) + yaw * np.sin(phi)]
    return [np.asarray(runs[c][case, a:], float) for c in chans]


def damage_rates(runs: RunData, names=tuple(WOEHLER_EXPONENTS)) -> pd.DataFrame:
    """The case table with one damage-rate column per fatigue channel present,
    ``sum n S^m / T`` [(N m)^m / s] over the post-transient part (blades: mean over blades);
    ``duration`` [s]."""
    starts = post_transient_start(runs)
    out = runs.cases.copy()
    out["duration"] = [float(runs.time[-1] - runs.time[a]) for a in starts]
    for name in names:
        m = WOEHLER_EXPONENTS[name]
        rates = []
        for i, a in enumerate(starts):
            sig = _signal(runs, name, i, int(a))
            if sig is None:
                break
            rates.append(np.mean([damage_sum(s, m) for s in sig]) / out["duration"].iloc[i])
        else:
            out[name] = rates
    return out


def _weights(speeds: np.ndarray, turbine_class: str) -> np.ndarray:
    if turbine_class not in TURBINE_CLASSES:
        raise ConfigError("turbine_class", turbine_class, "one of " + ", ".join(TURBINE_CLASSES))
    return rayleigh_bin_probability(wind_speed_bins(speeds), 0.2 * TURBINE_CLASSES[turbine_class])


def lifetime_del(rates: pd.DataFrame, name: str, turbine_class: str = "I", f_eq: float = 1.0) -> float:
    """Lifetime-weighted DEL [N m] of ``name`` from the NTM rows of a :func:`damage_rates` table."""
    ntm = rates[rates["model"] == "NTM"]
    if ntm.empty or name not in ntm:
        raise ConfigError("rates", name, "a damage-rate table with NTM cases and column " + name)
    g = ntm.groupby(ntm["wind_speed"].round(6), sort=True)[name].mean()
    w = _weights(g.index.to_numpy(float), turbine_class)
    return float((np.sum(w * g.to_numpy(float)) / (f_eq * np.sum(w))) ** (1.0 / WOEHLER_EXPONENTS[name]))


@dataclass(frozen=True, eq=False)
class FatigueChange:
    """Lifetime DELs [N m] baseline vs TLAC per fatigue channel, change [%] and its paired-seed
    bootstrap interval [%] (NaN with n_boot = 0)."""

    baseline: dict[str, float]
    tlac: dict[str, float]
    change_pct: dict[str, float]
    ci: dict[str, tuple[float, float]]
    confidence: float
    rates_baseline: pd.DataFrame
    rates_tlac: pd.DataFrame


def del_change(baseline: RunData, tlac: RunData, turbine_class: str = "I", *, n_boot: int = 200,
               seed: int = 0, confidence: float = 0.9, f_eq: float = 1.0) -> FatigueChange:
    """Lifetime DEL change of TLAC vs baseline, NTM cases paired on the case keys; the interval
    resamples seeds (with all their NTM cases, both runs alike) and recomputes the weighting."""
    idx = match_cases(baseline, tlac)
    rb = damage_rates(baseline)
    rt = damage_rates(tlac).iloc[idx].reset_index(drop=True)
    names = [n for n in WOEHLER_EXPONENTS if n in rb and n in rt]
    ntm = (rb["model"] == "NTM").to_numpy()
    if not ntm.any():
        raise ConfigError("baseline", "no NTM case", "a set with NTM (DLC 1.2) cases for the DELs")
    sub_b, sub_t = rb[ntm].reset_index(drop=True), rt[ntm].reset_index(drop=True)
    # per (seed, wind speed): summed damage rates and case counts, so a resample of seeds is a sum
    seeds, s_idx = np.unique(sub_b["seed"].to_numpy(), return_inverse=True)
    speeds, v_idx = np.unique(sub_b["wind_speed"].round(6).to_numpy(float), return_inverse=True)
    count = np.zeros((seeds.size, speeds.size))
    np.add.at(count, (s_idx, v_idx), 1.0)
    w = _weights(speeds, turbine_class)
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, seeds.size, (n_boot, seeds.size)) if seeds.size > 1 else np.zeros((0, 1), int)
    n_draw = count[draws].sum(axis=1)  # (n_boot, n_speeds) cases per bin in each resample
    keep = np.all(n_draw > 0, axis=1)  # a resample that lost a whole bin cannot be weighted like the set
    base, new, change, ci = {}, {}, {}, {}
    for name in names:
        m = WOEHLER_EXPONENTS[name]
        base[name] = lifetime_del(sub_b, name, turbine_class, f_eq)
        new[name] = lifetime_del(sub_t, name, turbine_class, f_eq)
        if base[name] == 0:  # no cycles at all (a constant signal): no change to speak of
            change[name], ci[name] = math.nan, (math.nan, math.nan)
            continue
        change[name] = 100.0 * (new[name] - base[name]) / base[name]
        dels = []
        for table in (sub_b, sub_t):
            total = np.zeros((seeds.size, speeds.size))
            np.add.at(total, (s_idx, v_idx), table[name].to_numpy(float))
            mean = total[draws].sum(axis=1)[keep] / n_draw[keep]  # per-bin mean damage rate
            dels.append((mean @ w / (f_eq * w.sum())) ** (1.0 / m))
        vals = 100.0 * (dels[1] / dels[0] - 1.0)
        ci[name] = (tuple(float(v) for v in np.quantile(vals, [(1 - confidence) / 2, (1 + confidence) / 2]))
                    if vals.size else (math.nan, math.nan))
    return FatigueChange(base, new, change, ci, float(confidence), rb, rt)
