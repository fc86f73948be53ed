"""``tlac check``: verification runs of the model against exact references.

``tlac check estimator``: steady deterministic shear cases (no turbulence) through the
calibrated estimator; per wind speed the gain on delta_v and delta_h, the cross-coupling and the
resultant with no shear, against the limits gain 0.95..1.05, cross-coupling < 5 %, resultant
< 0.002 1/s. Exit code 1 when a limit is missed.
"""

from __future__ import annotations

from tlac_core.cli._common import add_cache_dir, add_machine_args, number, open_store, progress_bar
from tlac_core.cli._output import print_json, print_table


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("check", help="verification runs (estimator)", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="check_command", metavar="WHAT")
    est = sub.add_parser("estimator", help="estimator gain, cross-coupling and zero-shear reading in steady shear")
    est.add_argument("--wind-speeds", default="6:24:2", help="START:STOP:STEP or a comma list [m/s] "
                     "(default 6:24:2)")
    est.add_argument("--shear", default="0.03", help="imposed shear [1/s] (default 0.03)")
    est.add_argument("--duration", default="120", help="simulated time per case [s], second half averaged "
                     "(default 120)")
    est.add_argument("--estimator", default=None, help="estimator TOML (default: the packaged calibration)")
    est.add_argument("--json", action="store_true", help="print a JSON object with the rows and the verdict")
    add_cache_dir(est)
    add_machine_args(est)
    est.set_defaults(func=run_estimator)
    p.set_defaults(func=lambda args: p.print_help() or 0)


def run_estimator(args) -> int:
    import dataclasses

    from tlac_core.cli._tlac import baseline_setup
    from tlac_core.cli.steady import parse_speeds
    from tlac_core.estimation.calibration import load_estimator_config
    from tlac_core.workflow.estimator_calibration import TOLERANCES, check_rows, steady_shear_means, steady_shear_set

    speeds = parse_speeds(args.wind_speeds)
    shear = number("--shear", args.shear, float, 1e-4, 0.2)
    duration = number("--duration", args.duration, float, 20.0, 3600.0)
    setup = baseline_setup(args)
    if args.estimator is not None:
        setup = dataclasses.replace(setup, estimator=load_estimator_config(args.estimator))
    setup.check_calibration()
    cases = steady_shear_set(speeds, shear, duration).cases()
    store = open_store(args)
    with progress_bar(len(cases), "estimator check", not args.json) as update:
        rows = check_rows(steady_shear_means(setup, store, cases, progress=update), shear)
    ok = all(r["ok"] for r in rows)
    if args.json:
        print_json({"ok": ok, "shear": shear, "tolerances": TOLERANCES, "calibrated": setup.estimator.calibrate,
                    "rows": rows})
    else:
        print_table(rows, ["wind_speed", "gain_delta_v", "gain_delta_h", "cross_coupling", "no_shear_resultant",
                           "ok"], {"wind_speed": ".1f", "gain_delta_v": ".3f", "gain_delta_h": ".3f",
                                   "cross_coupling": ".3f", "no_shear_resultant": ".5f"})
        print("all within limits" if ok else "LIMITS MISSED (gain 0.95..1.05, cross-coupling < 0.05, "
              "no-shear resultant < 0.002 1/s)")
    return 0 if ok else 1
