"""``tlac calibrate``: fit the estimator calibration (offsets, shear gain and phase) on steady cases.

Per wind speed (default 4 to 25 m/s in 0.5 m/s, 0.25 m/s around rated) four steady
deterministic cases without turbulence (no shear, delta_v = s, delta_h = s, both; s = 0.03 1/s;
120 s, the second half averaged) run with the uncalibrated estimator; the no-shear case gives
the offsets, the sheared ones the gain
and phase (tlac_core.workflow.estimator_calibration). The table records the calibration digest
of the setup it was fitted for; a run with another setup stops with an error until it is
refitted. Deterministic, so the same command gives the same table; no turbulence seed is used,
so no evaluation seed is ever seen by the fit.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from tlac_core.cli._common import add_cache_dir, add_machine_args, number, open_store, progress_bar
from tlac_core.cli._output import print_json, print_table

#: the calibration table's wind speeds: 0.5 m/s, and 0.25 m/s around rated (11.4 m/s)
DEFAULT_SPEEDS = "4:25:0.5,10.25:12.75:0.5"


def parse_speed_list(text: str):
    """Union of comma-separated START:STOP:STEP ranges and numbers [m/s], sorted."""
    import numpy as np

    from tlac_core.cli.steady import parse_speeds

    parts = [parse_speeds(part) for part in text.split(",")] if ":" in text else [parse_speeds(text)]
    return np.unique(np.round(np.concatenate(parts), 9))


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("calibrate", help="fit the estimator calibration on steady shear cases",
                              description=__doc__.splitlines()[0])
    p.add_argument("--wind-speeds", default=DEFAULT_SPEEDS, help="START:STOP:STEP ranges and numbers, comma "
                   f"separated [m/s] (default {DEFAULT_SPEEDS}: finer around rated, where the gain turns)")
    p.add_argument("--shear", default="0.03", help="imposed shear s [1/s] (default 0.03)")
    p.add_argument("--duration", default="120", help="simulated time per case [s], second half averaged "
                   "(default 120)")
    p.add_argument("--output", default=None, help="where to write the estimator TOML (default: the packaged "
                   "calibration next to the turbine definition)")
    add_cache_dir(p)
    add_machine_args(p)
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from tlac_core.cli._tlac import baseline_setup
    from tlac_core.estimation.calibration import default_calibration_path, write_estimator_config
    from tlac_core.workflow.estimator_calibration import fit_calibration, steady_shear_means, steady_shear_set

    speeds = parse_speed_list(args.wind_speeds)
    shear = number("--shear", args.shear, float, 1e-4, 0.2)
    duration = number("--duration", args.duration, float, 20.0, 3600.0)
    setup = baseline_setup(args)
    base = setup.estimator.replace(calibrate=False, setup_digest=None)
    raw = dataclasses.replace(setup, estimator=base)
    cases = steady_shear_set(speeds, shear, duration).cases()
    store = open_store(args)
    with progress_bar(len(cases), "calibration runs", not args.json) as update:
        rows = steady_shear_means(raw, store, cases, progress=update)
    config, table = fit_calibration(rows, base, raw.calibration_digest)
    path = Path(args.output) if args.output else default_calibration_path()
    write_estimator_config(config, path, header=(
        "Calibration of the tlac wind-condition estimator, written by\n"
        f"`tlac calibrate --wind-speeds {args.wind_speeds} --shear {args.shear} --duration {args.duration}`:\n"
        "offsets = mean raw estimate - actual in steady uniform wind without shear; shear_gain and\n"
        "shear_phase = the gain and rotation that map the raw response to an imposed linear shear onto it\n"
        "(steady deterministic cases, no turbulence; see tlac_core/estimation/calibration.py).\n"
        f"Turbine {setup.turbine.digest[:12]}; setup_digest is Setup.calibration_digest of the fitting setup."))
    result = {"path": str(path), "setup_digest": config.setup_digest, "table": table}
    if args.json:
        print_json(result)
        return 0
    print(f"wrote {path} (setup digest {config.setup_digest})")
    rows_out = [{"U_mps": t["wind_speed"], "lookup_mps": t["lookup_speed"], "off_u_mps": t["offset_u_eff"],
                 "off_dv_1ps": t["offset_delta_v"], "off_dh_1ps": t["offset_delta_h"], "gain": t["shear_gain"],
                 "phase_deg": math.degrees(t["shear_phase"]), "asymmetry": t["asymmetry"]} for t in table]
    print_table(rows_out, list(rows_out[0]), {"U_mps": ".1f", "lookup_mps": ".2f", "off_u_mps": "+.3f",
                                              "off_dv_1ps": "+.5f", "off_dh_1ps": "+.5f", "gain": ".3f",
                                              "phase_deg": "+.1f", "asymmetry": ".3f"})
    return 0
