"""Small synthetic baseline and TLAC runs, and the real tlac_core results built from them, for the
figure and export tests (no simulation, no store).

Eight 400 s cases at 10 Hz (NTM and ETM, 10 and 12 m/s, seeds 1 and 2, 100 s transient): red
(AR(1)) turbulence and shears; the shear estimates carry white noise, so their coherence with the
actual shears falls below 0.5 inside the band, while the U_eff estimate is nearly exact (its
coherence never falls to 0.5). The TLAC runs derate the ETM cases to 0.8 between 200 and 260 s
(and the 12 m/s ETM cases again from 330 s to the end); the NTM cases are never derated.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import numpy as np
import pandas as pd
from scipy import signal

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.analysis.energy import aep_loss, derating_events, energy_loss
from tlac_core.analysis.estimation_error import estimation_errors
from tlac_core.analysis.exceedance import compare, exceedance, extremes
from tlac_core.analysis.replay import replay
from tlac_core.analysis.runs import CASE_COLUMNS, RunData
from tlac_core.analysis.segments import segment_table
from tlac_core.analysis.separation import separation
from tlac_core.analysis.sweep import tradeoff_table
from tlac_core.analysis.thresholds import compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import to_dict

DT = 0.1
TIME = np.round(np.arange(4001) * DT, 10)  # 0 .. 400 s
SPECS = [(m, v, s) for m in ("NTM", "ETM") for v in (10.0, 12.0) for s in (1, 2)]
RATED_POWER = 10.0e6  # [W]
CUTOFF = 0.08  # [Hz]
PARAMS = TlacParams(t_bs=30.0, t_bl=120.0, quantile=0.8)

UNITS = {
    "u_eff": ("m/s", "actual rotor average"),
    "est_u_eff": ("m/s", "estimate"),
    "delta_v": ("1/s", "vertical shear"),
    "delta_h": ("1/s", "horizontal shear"),
    "est_delta_v": ("1/s", "estimate"),
    "est_delta_h": ("1/s", "estimate"),
    "tower_base_fa": ("N m", "tower base"),
    "shaft_resultant": ("N m", "shaft"),
    "blade_root_moop_1": ("N m", "blade 1"),
    "blade_root_moop_2": ("N m", "blade 2"),
    "blade_root_moop_3": ("N m", "blade 3"),
    "generator_torque": ("N m", "HSS torque"),
    "rotor_speed": ("rad/s", "rotor speed"),
    "pitch": ("rad", "pitch"),
    "power_electrical": ("W", "power"),
    "power_setpoint": ("-", "set-point"),
    "tlac_active": ("-", "flag"),
    "tlac_delta_mean": ("1/s", "mean"),
    "tlac_delta_std": ("1/s", "std"),
    "tlac_threshold_mean": ("1/s", "threshold"),
    "tlac_threshold_std": ("1/s", "threshold"),
}


def _red(rng: np.random.Generator, n_cases: int, phi: float = 0.995) -> np.ndarray:
    """Unit-variance AR(1) noise (n_cases, n_t)."""
    x = signal.lfilter([1.0], [1.0, -phi], rng.standard_normal((n_cases, TIME.size)), axis=1)
    return x / x.std(axis=1, keepdims=True)


def cases_frame() -> pd.DataFrame:
    rows = [
        dict(
            model=m,
            dlc="1.2" if m == "NTM" else "1.3",
            wind_speed=v,
            seed=s,
            direction_deg=0.0,
            turbulence_class="A",
            transient=100.0,
            label=f"{m} {v:g} m/s s{s}",
        )
        for m, v, s in SPECS
    ]
    return pd.DataFrame(rows, columns=list(CASE_COLUMNS))


@functools.lru_cache(maxsize=1)
def baseline_runs() -> RunData:
    rng = np.random.default_rng(7)
    cases = cases_frame()
    n = len(cases)
    v = cases["wind_speed"].to_numpy(float)[:, None]
    etm = (cases["model"] == "ETM").to_numpy()[:, None]
    sigma = np.where(etm, 2.4, 1.4)
    u = v + sigma * _red(rng, n)
    dv = np.where(etm, 0.035, 0.02) + np.where(etm, 0.012, 0.006) * _red(rng, n, 0.99)
    dh = np.where(etm, 0.010, 0.005) * _red(rng, n, 0.99)
    ch = {
        "u_eff": u,
        "est_u_eff": u + 0.01 * rng.standard_normal(u.shape),
        "delta_v": dv,
        "delta_h": dh,
        "est_delta_v": dv + 0.01 * rng.standard_normal(u.shape),
        "est_delta_h": dh + 0.006 * rng.standard_normal(u.shape),
        "tower_base_fa": 5.0e7 + 4.0e6 * (u - v) + 1.0e6 * rng.standard_normal(u.shape),
        "shaft_resultant": 3.0e6 + 2.0e7 * np.abs(dv) + 3.0e5 * rng.standard_normal(u.shape),
        "generator_torque": 2.0e5 + 2.0e3 * (u - v),
        "rotor_speed": 0.94 + 0.01 * (u - v),
        "pitch": 0.06 + 0.01 * (u - v),
        "power_electrical": 9.8e6 + 5.0e4 * (u - v),
    }
    for i in range(3):
        ch[f"blade_root_moop_{i + 1}"] = (
            1.2e7
            + 8.0e5 * (u - v)
            + 1.5e8 * dv * np.cos(0.9 * TIME + 2.1 * i)
            + 2.0e5 * rng.standard_normal(u.shape)
        )
    return RunData(TIME, ch, cases, {k: UNITS[k] for k in ch})


@functools.lru_cache(maxsize=1)
def tlac_runs() -> RunData:
    base = baseline_runs()
    cases = base.cases
    etm = (cases["model"] == "ETM").to_numpy()
    psp = np.ones((base.n_cases, TIME.size))
    window = (TIME >= 200.0) & (TIME < 260.0)
    psp[np.ix_(etm, window)] = 0.8
    late = etm & (cases["wind_speed"] == 12.0).to_numpy()
    psp[np.ix_(late, TIME >= 330.0)] = 0.85
    ch = {k: np.array(v, float) for k, v in base.channels.items()}
    ch["power_electrical"] = ch["power_electrical"] * psp
    ch["tower_base_fa"] = 5.0e7 + 0.9 * (ch["tower_base_fa"] - 5.0e7)
    ch["power_setpoint"] = psp
    ch["tlac_active"] = (psp < 1.0).astype(float)
    ch["tlac_delta_mean"] = np.hypot(ch["est_delta_v"], ch["est_delta_h"])
    ch["tlac_delta_std"] = 0.3 * ch["tlac_delta_mean"]
    ch["tlac_threshold_mean"] = np.full_like(psp, 0.045)
    ch["tlac_threshold_std"] = np.full_like(psp, 0.014)
    return RunData(TIME, ch, cases, {k: UNITS[k] for k in ch})


def tradeoff_rows() -> list[dict]:
    rows = []
    for i, (q, p_lim, cost, benefit) in enumerate(
        [
            (0.7, 0.8, 0.40, 9.0),
            (0.8, 0.8, 0.20, 7.0),
            (0.9, 0.8, 0.10, 3.0),
            (0.8, 0.9, 0.30, 5.0),
            (0.95, 0.9, 0.05, 1.0),
        ]
    ):
        params = to_dict(PARAMS.replace(quantile=q, p_lim=p_lim))
        rows.append(
            {
                **params,
                "setup": f"{i:02d}" + "ab3f9c1d2e",
                "cutoff_hz": CUTOFF,
                "tower_fa_p0.01_pct": -benefit,
                "tower_fa_reduction_pct": benefit,
                "energy_loss_ntm_pct": cost,
                "energy_loss_etm_pct": 4 * cost,
                "energy_loss_aep_pct": cost,
                "derated_ntm": cost / 10,
                "derated_etm": cost / 2,
            }
        )
    return rows


@functools.lru_cache(maxsize=1)
def results() -> SimpleNamespace:
    """Every result type the builders draw, from the real tlac_core analysis functions."""
    base, tlac = baseline_runs(), tlac_runs()
    segments = segment_table(base)
    curves_b = exceedance(extremes(base), n_boot=20, seed=1)
    curves_t = exceedance(extremes(tlac), n_boot=20, seed=1)
    thr = compute_thresholds(base, PARAMS, CUTOFF)
    thr_high = compute_thresholds(base, PARAMS.replace(quantile=0.95), CUTOFF, statistics=thr.statistics)
    return SimpleNamespace(
        baseline=base,
        tlac=tlac,
        segments=segments,
        coherence=estimation_coherence(base),
        errors=estimation_errors(base),
        separation=separation(segments, estimated=True),
        curves_baseline=curves_b,
        curves_tlac=curves_t,
        compare=compare(curves_b, curves_t, probabilities=(0.1, 0.01)),
        loss=energy_loss(base, tlac),
        aep=aep_loss(base, tlac, turbine_class="I"),
        events=derating_events(tlac, base),
        thresholds=thr,
        thresholds_high=thr_high,
        replay=replay(base, PARAMS, thr.table, CUTOFF, RATED_POWER, statistics=thr.statistics),
        tradeoff=tradeoff_table(tradeoff_rows()),
    )
