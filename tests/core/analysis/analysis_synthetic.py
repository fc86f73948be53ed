"""Small synthetic RunData sets for the analysis tests (no simulation)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import CASE_COLUMNS, RunData

DT = 0.1
DURATION = 700.0
TIME = np.round(np.arange(int(round(DURATION / DT)) + 1) * DT, 10)  # 0 .. 700 s, as the engine records

UNITS = {
    "u_eff": ("m/s", "actual rotor average"), "est_u_eff": ("m/s", "estimate"),
    "delta_v": ("1/s", "vertical shear"), "delta_h": ("1/s", "horizontal shear"),
    "est_delta_v": ("1/s", "estimate"), "est_delta_h": ("1/s", "estimate"),
    "tower_base_fa": ("N m", "tower base"), "shaft_resultant": ("N m", "shaft"),
    "blade_root_moop_1": ("N m", "blade 1"), "blade_root_moop_2": ("N m", "blade 2"),
    "blade_root_moop_3": ("N m", "blade 3"), "generator_torque": ("N m", "torque"),
    "power_electrical": ("W", "power"), "power_setpoint": ("-", "set-point"), "tlac_active": ("-", "flag"),
    "rotor_speed": ("rad/s", "speed"),
}


def case_rows(specs) -> list[dict]:
    """Case rows from (model, wind_speed, seed, direction_deg) tuples."""
    rows = []
    for model, v, seed, d in specs:
        rows.append(dict(model=model, dlc="1.2" if model == "NTM" else "1.3", wind_speed=float(v),
                         seed=int(seed), direction_deg=float(d), turbulence_class="A", transient=100.0,
                         label=f"{model} {v:g} m/s s{seed} {d:+.0f}deg"))
    return rows


def make_runs(channels: dict[str, np.ndarray], specs, time: np.ndarray = TIME) -> RunData:
    """RunData of the cases ``specs`` with ``channels`` (each (n_cases, n_t))."""
    cases = pd.DataFrame(case_rows(specs), columns=list(CASE_COLUMNS))
    return RunData(time, {k: np.asarray(v, float) for k, v in channels.items()}, cases,
                   {k: UNITS.get(k, ("-", "")) for k in channels})
