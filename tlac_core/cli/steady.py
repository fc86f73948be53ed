"""``tlac steady``: the steady operating curve of the turbine under the baseline schedule."""

from __future__ import annotations

import math

import numpy as np

from tlac_core.cli._common import add_machine_args, number
from tlac_core.cli._output import print_json, print_table
from tlac_core.schema import ConfigError

COLUMNS = ["wind_speed_mps", "pitch_deg", "rotor_speed_rpm", "power_aero_kw", "power_el_kw", "thrust_kn",
           "cp", "ct", "r_eq_m"]
FORMATS = {"wind_speed_mps": ".1f", "pitch_deg": ".3f", "rotor_speed_rpm": ".3f", "power_aero_kw": ".1f",
           "power_el_kw": ".1f", "thrust_kn": ".1f", "cp": ".4f", "ct": ".4f", "r_eq_m": ".2f"}


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("steady", help="steady operating points and coefficients",
                              description=__doc__.splitlines()[0])
    p.add_argument("--wind-speeds", default="4:25:1",
                   help="START:STOP:STEP (inclusive) or a comma list [m/s], within 3..30 (default 4:25:1)")
    p.add_argument("--json", action="store_true", help="print a JSON list of rows")
    add_machine_args(p)
    p.set_defaults(func=run)


def parse_speeds(text: str) -> np.ndarray:
    flag = "--wind-speeds"
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ConfigError(flag, text, "START:STOP:STEP or a comma list")
        start, stop, step = (number(flag, s, float) for s in parts)
        if step <= 0 or stop < start or (stop - start) / step > 500:
            raise ConfigError(flag, text, "START <= STOP, STEP > 0, at most 500 points")
        speeds = start + step * np.arange(int(math.floor((stop - start) / step + 1e-9)) + 1)
    else:
        speeds = np.array([number(flag, s, float) for s in text.split(",")])
    bad = speeds[(speeds < 3.0) | (speeds > 30.0)]
    if bad.size:
        raise ConfigError(flag, float(bad[0]), "wind speeds in 3..30 m/s")
    return speeds


def steady_rows(speeds: np.ndarray, turbine_path=None, controller_path=None) -> list[dict]:
    from tlac_core.control.baseline import load_controller, schedule_for
    from tlac_core.turbine.definition import load_turbine
    from tlac_core.turbine.model import TurbineModel
    from tlac_core.turbine.steady import operating_points

    turbine = load_turbine(turbine_path)
    model = TurbineModel(turbine)
    op = operating_points(model, schedule_for(load_controller(controller_path), turbine.generator.efficiency),
                          speeds)
    return [
        {"wind_speed_mps": float(op.wind_speed[i]), "pitch_deg": math.degrees(op.pitch[i]),
         "rotor_speed_rpm": op.rotor_speed[i] * 30 / math.pi, "power_aero_kw": op.power_aero[i] / 1e3,
         "power_el_kw": op.power_electrical[i] / 1e3, "thrust_kn": op.thrust[i] / 1e3, "cp": float(op.cp[i]),
         "ct": float(op.ct[i]), "r_eq_m": float(op.r_eq[i])}
        for i in range(op.wind_speed.size)
    ]


def run(args) -> int:
    rows = steady_rows(parse_speeds(args.wind_speeds), args.turbine, args.controller_file)
    if args.json:
        print_json(rows)
    else:
        print_table(rows, COLUMNS, FORMATS)
    return 0
