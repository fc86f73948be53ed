"""Fit and check the estimator calibration on steady deterministic shear cases.

Per wind speed four steady cases (tlac_core.wind.deterministic, no turbulence, uniform profile):
no shear, delta_v = s, delta_h = s, and both. The mean of every estimate over the second half of
a case (the first half lets the rotor, the controller and the estimator's filters settle) is
compared with the exact imposed shear.

- :func:`fit_calibration`: with the raw (uncalibrated) estimator, the offsets are the no-shear
  case's mean errors, and the gain and phase the least-squares fit of the sheared cases
  (tlac_core.estimation.calibration.fit_shear_calibration); the table's abscissa is the mean raw
  U_eff estimate of the no-shear case (what the estimator looks it up with).
- :func:`check_rows`: with a calibrated setup, per wind speed the gain on delta_v and on delta_h
  (the response to the imposed shear, relative to the no-shear case, over s), the
  cross-coupling (the response of the other component, over s), and the mean resultant
  sqrt(delta_v^2 + delta_h^2) with no shear.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from tlac_core.config import Case
from tlac_core.estimation.calibration import EstimatorConfig, fit_shear_calibration
from tlac_core.schema import ConfigError
from tlac_core.simulation.cases import CaseSet
from tlac_core.simulation.runner import run_cases
from tlac_core.simulation.setup import Setup

__all__ = ["TOLERANCES", "steady_shear_set", "steady_shear_means", "fit_calibration", "check_rows",
           "DEFAULT_SHEAR", "DEFAULT_DURATION"]

#: imposed shear s [1/s] of the calibration and check cases (a strong but common ETM shear)
DEFAULT_SHEAR = 0.03
#: simulated time [s] per case; the second half is averaged
DEFAULT_DURATION = 120.0
#: the acceptance limits of issue 16 (gain, cross-coupling [-], no-shear resultant [1/s])
TOLERANCES = {"gain": (0.95, 1.05), "cross_coupling": 0.05, "no_shear_resultant": 0.002}

_SIGNALS = ("u_eff", "delta_v", "delta_h", "est_u_eff", "est_delta_v", "est_delta_h", "est_u_eff_raw",
            "est_delta_v_raw", "est_delta_h_raw")


def steady_shear_set(wind_speeds: Sequence[float], shear: float = DEFAULT_SHEAR,
                     duration: float = DEFAULT_DURATION) -> CaseSet:
    """The four steady cases per wind speed [m/s] (shear ``shear`` [1/s], ``duration`` [s])."""
    if not 0.0 < shear <= 0.2:
        raise ConfigError("shear", shear, "a shear > 0 and <= 0.2 1/s")
    return CaseSet(name="steady-shear", models=("steady",), wind_speeds=tuple(float(u) for u in wind_speeds),
                   seeds=(0,), directions=(0.0,), vertical_shear_per_s=(0.0, shear),
                   horizontal_shear_per_s=(0.0, shear), duration=duration, transient=duration / 2.0)


def steady_shear_means(setup: Setup, store, cases: list[Case],
                       progress: Callable[[float, int], None] | None = None) -> list[dict[str, float]]:
    """Run ``cases`` with ``setup`` (through the store) and return per case the second-half
    mean of the actual and estimated rotor averages, plus the mean estimated resultant."""
    summary = run_cases(cases, setup, store, progress=progress)
    rows = []
    for case, key in zip(cases, summary.keys, strict=True):
        entry = store.get(key)
        keep = entry["time"] >= case.transient
        row = {"wind_speed": case.wind_speed, "vertical_shear": case.vertical_shear,
               "horizontal_shear": case.horizontal_shear}
        for name in _SIGNALS:
            row[name] = float(np.mean(np.asarray(entry[name], float)[keep]))
        row["est_resultant"] = float(np.mean(np.hypot(np.asarray(entry["est_delta_v"], float)[keep],
                                                      np.asarray(entry["est_delta_h"], float)[keep])))
        rows.append(row)
    return rows


def _by_speed(rows: list[dict]) -> dict[float, list[dict]]:
    out: dict[float, list[dict]] = {}
    for r in rows:
        out.setdefault(r["wind_speed"], []).append(r)
    return out


def _no_shear(group: list[dict]) -> dict:
    zero = [r for r in group if r["vertical_shear"] == 0.0 and r["horizontal_shear"] == 0.0]
    if not zero:
        raise ConfigError("cases", group[0]["wind_speed"], "a no-shear steady case at every wind speed")
    return zero[0]


def fit_calibration(rows: list[dict], base: EstimatorConfig, setup_digest: str) -> tuple[EstimatorConfig, list]:
    """The calibrated :class:`EstimatorConfig` (``base`` settings) from the rows of
    :func:`steady_shear_means` run with the raw estimator, and a per-speed report.

    The offsets are the no-shear cases' mean errors, at the nodes of the table (their mean raw
    U_eff). The estimator looks the table up at its own raw U_eff, which a shear moves by up to
    0.2 m/s, so the gain and phase are fitted at the lookup speed of every sheared case: with
    c(w) = g exp(i phi) interpolated linearly between the nodes (hat functions phi_k), the complex
    least squares of sum_k phi_k(w_j) c_k (s_raw,j - o(w_j)) = s_j over all sheared cases j
    (linear in the c_k). The per-node fit of fit_shear_calibration is kept for its asymmetry."""
    table, zeros, sheared = [], [], []
    for u, group in sorted(_by_speed(rows).items()):
        zero = _no_shear(group)
        zeros.append(zero)
        off = {q: zero[f"est_{q}_raw"] - zero[q] for q in ("u_eff", "delta_v", "delta_h")}
        others = [r for r in group if r is not zero]
        sheared += others
        raw = np.array([[r["est_delta_v_raw"] - off["delta_v"], r["est_delta_h_raw"] - off["delta_h"]]
                        for r in others])
        act = np.array([[r["delta_v"], r["delta_h"]] for r in others])
        fit = fit_shear_calibration(raw, act)
        table.append({"wind_speed": u, "lookup_speed": zero["est_u_eff_raw"], **{f"offset_{q}": v for q, v in
                      off.items()}, "node_gain": fit["gain"], "node_phase": fit["phase"],
                      "asymmetry": fit["asymmetry"]})
    if len(table) < 2:
        raise ConfigError("wind_speeds", [t["wind_speed"] for t in table], "at least two wind speeds")
    nodes = np.array([t["lookup_speed"] for t in table])
    if np.any(np.diff(nodes) <= 0):
        raise ConfigError("wind_speeds", nodes.tolist(), "raw U_eff estimates that increase with the wind speed")
    w = np.array([r["est_u_eff_raw"] for r in sheared])
    hats = np.stack([np.interp(w, nodes, np.eye(nodes.size)[k]) for k in range(nodes.size)], axis=1)
    o_v = np.interp(w, nodes, [t["offset_delta_v"] for t in table])
    o_h = np.interp(w, nodes, [t["offset_delta_h"] for t in table])
    r = np.array([r_["est_delta_v_raw"] for r_ in sheared]) - o_v + 1j * (
        np.array([r_["est_delta_h_raw"] for r_ in sheared]) - o_h)
    target = np.array([r_["delta_v"] + 1j * r_["delta_h"] for r_ in sheared])
    coef = np.linalg.lstsq(hats * r[:, None], target, rcond=None)[0]
    for t, c in zip(table, coef, strict=True):
        t["shear_gain"], t["shear_phase"] = float(abs(c)), float(np.angle(c))
    config = dataclasses.replace(
        base, calibrate=True, wind_speeds=tuple(float(x) for x in nodes), setup_digest=setup_digest,
        **{k: tuple(float(t[k]) for t in table) for k in ("offset_u_eff", "offset_delta_v", "offset_delta_h",
                                                           "shear_gain", "shear_phase")})
    return config, table


def check_rows(rows: list[dict], shear: float) -> list[dict]:
    """Per wind speed: gains, cross-coupling, no-shear resultant and whether each meets
    :data:`TOLERANCES` (rows of :func:`steady_shear_means` run with the calibrated estimator)."""
    lo, hi = TOLERANCES["gain"]
    out = []
    for u, group in sorted(_by_speed(rows).items()):
        zero = _no_shear(group)
        only_v = [r for r in group if r["vertical_shear"] == shear and r["horizontal_shear"] == 0.0]
        only_h = [r for r in group if r["horizontal_shear"] == shear and r["vertical_shear"] == 0.0]
        if not only_v or not only_h:
            raise ConfigError("cases", u, "a pure delta_v and a pure delta_h case at every wind speed")
        v, h = only_v[0], only_h[0]
        gain_v = (v["est_delta_v"] - zero["est_delta_v"]) / shear
        gain_h = (h["est_delta_h"] - zero["est_delta_h"]) / shear
        cross_v = (v["est_delta_h"] - zero["est_delta_h"]) / shear  # delta_h read from a pure delta_v
        cross_h = (h["est_delta_v"] - zero["est_delta_v"]) / shear
        cross = max(abs(cross_v), abs(cross_h))
        res = zero["est_resultant"]
        out.append({"wind_speed": u, "gain_delta_v": gain_v, "gain_delta_h": gain_h,
                    "cross_delta_v_to_h": cross_v, "cross_delta_h_to_v": cross_h, "cross_coupling": cross,
                    "no_shear_resultant": res, "no_shear_u_eff_error": zero["est_u_eff"] - zero["u_eff"],
                    "ok": bool(lo <= gain_v <= hi and lo <= gain_h <= hi and cross < TOLERANCES["cross_coupling"]
                               and res < TOLERANCES["no_shear_resultant"])})
    return out
