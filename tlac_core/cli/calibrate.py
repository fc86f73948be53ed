"""``tlac calibrate``: fit the estimator's calibration offsets on dedicated calibration runs.

The calibration set uses its own seeds (101, 102), so the reference set stays an independent
check: NTM and ETM, class A, 6 to 20 m/s in 2 m/s, no yaw misalignment, 700 s.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from tlac_core.cli._common import add_cache_dir, open_store, progress_bar
from tlac_core.cli._output import print_json

CALIBRATION_SET = dict(name="calibration", wind_speeds=tuple(float(u) for u in range(6, 21, 2)), seeds=(101, 102),
                       directions=(0.0,))


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("calibrate", help="fit the estimator calibration offsets",
                              description=__doc__.splitlines()[0])
    p.add_argument("--output", default=None, help="where to write the estimator TOML (default: the packaged "
                   "calibration next to the turbine definition)")
    add_cache_dir(p)
    p.add_argument("--json", action="store_true", help="print the offsets as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from tlac_core.config import BoxConfig
    from tlac_core.estimation.calibration import (
        CALIBRATED,
        default_calibration_path,
        fit_offsets,
        write_estimator_config,
    )
    from tlac_core.simulation.cases import CaseSet
    from tlac_core.simulation.runner import run_cases
    from tlac_core.simulation.setup import default_setup

    setup = default_setup()
    case_set = CaseSet(**CALIBRATION_SET)
    # a longer box than the reference one: 700 s at 20 m/s
    box = BoxConfig.covering(max(case_set.wind_speeds), case_set.duration)
    raw = dataclasses.replace(setup, box=box, estimator=setup.estimator.replace(calibrate=False))
    cases = case_set.cases()
    store = open_store(args)
    with progress_bar(len(cases), "calibration runs", not args.json) as update:
        summary = run_cases(cases, raw, store, progress=update)
    entries = [store.get(k) for k in summary.keys]
    time = entries[0]["time"]
    valid = time >= cases[0].transient
    est = {q: np.stack([e[f"est_{q}_raw"] for e in entries]) for q in CALIBRATED}
    act = {q: np.stack([e[q] for e in entries]) for q in CALIBRATED}
    fit = fit_offsets(np.array([c.wind_speed for c in cases]), est, act, valid)
    config = setup.estimator.replace(
        calibrate=True, wind_speeds=tuple(float(u) for u in fit["wind_speeds"]),
        **{f"offset_{q}": tuple(float(v) for v in fit[q]) for q in CALIBRATED})
    path = Path(args.output) if args.output else default_calibration_path()
    write_estimator_config(config, path, header=(
        "Calibration of the tlac wind-condition estimator for the packaged DTU 10 MW model, written by\n"
        "`tlac calibrate`: mean estimate - actual rotor average per wind speed over NTM and ETM runs\n"
        f"(seeds {CALIBRATION_SET['seeds']}, {len(cases)} cases of 700 s, first 100 s discarded).\n"
        f"Turbine {setup.turbine.digest[:12]}, setup {raw.digest}."))
    result = {"path": str(path), "wind_speeds": list(config.wind_speeds),
              **{q: list(getattr(config, f"offset_{q}")) for q in CALIBRATED}}
    if args.json:
        print_json(result)
    else:
        print(f"wrote {path}")
        for i, u in enumerate(config.wind_speeds):
            print(f"  {u:5.1f} m/s: U_eff {config.offset_u_eff[i]:+.3f} m/s, "
                  f"delta_v {config.offset_delta_v[i]:+.5f} 1/s, delta_h {config.offset_delta_h[i]:+.5f} 1/s")
    return 0

