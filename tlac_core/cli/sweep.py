"""``tlac sweep``: a grid of TLAC parameter sets, closed loop, as a trade-off table."""

from __future__ import annotations

import sys

from tlac_core.cli._common import add_cache_dir, add_executor_args, executor_from_args, open_store, progress_bar
from tlac_core.cli._output import print_json
from tlac_core.cli._tlac import add_preset_args, add_threshold_args


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="trade-off of load reduction vs energy loss over a parameter grid",
                              description=__doc__.splitlines()[0])
    p.add_argument("--grid", required=True, help="TOML file: [grid] lists of values, optional [base] table")
    p.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
    p.add_argument("--json", action="store_true", help="print the table as a JSON list of rows")
    add_preset_args(p)
    add_threshold_args(p)
    p.add_argument("--no-ceiling", action="store_true", help="skip the actuator ceiling")
    p.add_argument("--n-boot", default="200", help="bootstrap resamples of the intervals (default 200)")
    add_executor_args(p)
    add_cache_dir(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from tlac_core.cli._common import number
    from tlac_core.cli._tlac import baseline_setup
    from tlac_core.control.tlac import preset
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.workflow.sweep import load_grid, sweep

    pool = executor_from_args(args)  # its options are checked first
    grid = load_grid(args.grid, preset(args.preset))
    n_boot = number("--n-boot", args.n_boot, int, 0, 10000)
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    runs = len(grid) * len(cases) * (1 if args.no_ceiling else 2)  # the bar follows the sweep's own count
    with pool as ex, progress_bar(runs, "runs (set x case)", sys.stderr.isatty()) as update:
        table = sweep(store, grid, cases, baseline_setup(args), executor=ex, progress=update,
                      thresholds=args.thresholds,
                      ceiling=not args.no_ceiling, n_boot=n_boot)
    if args.json:
        print_json(table.to_dict(orient="records"))
    else:
        cols = [c for c in table.columns if c in ("quantile", "p_lim", "t_bs", "statistics", "population")]
        cols += ["tower_fa_p0.01_pct", "tower_fa_p0.01_ci_low", "tower_fa_p0.01_ci_high", "tower_fa_p0.01_of_ceiling",
                 "blade_flap_p0.01_pct", "del_tower_fa_pct", "del_blade_flap_pct", "energy_loss_aep_pct",
                 "energy_loss_etm_pct", "derated_ntm", "thresholds", "pareto"]
        print(table[[c for c in cols if c in table.columns]].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0
