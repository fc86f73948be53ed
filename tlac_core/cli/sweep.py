"""``tlac sweep``: a grid of TLAC parameter sets, closed loop, as a trade-off table."""

from __future__ import annotations

import sys

from tlac_core.cli._common import add_cache_dir, open_store, progress_bar
from tlac_core.cli._output import print_json


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="trade-off of load reduction vs energy loss over a parameter grid",
                              description=__doc__.splitlines()[0])
    p.add_argument("--grid", required=True, help="TOML file: [grid] lists of values, optional [base] table")
    p.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
    p.add_argument("--json", action="store_true", help="print the table as a JSON list of rows")
    add_cache_dir(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from tlac_core.cli._tlac import baseline_setup
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.workflow.sweep import load_grid, sweep

    grid = load_grid(args.grid)
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    with progress_bar(len(grid), "parameter sets", sys.stderr.isatty()) as update:
        table = sweep(store, grid, cases, baseline_setup(args), progress=update)
    if args.json:
        print_json(table.to_dict(orient="records"))
    else:
        cols = [c for c in table.columns if c in ("quantile", "p_lim", "t_bs", "statistics", "population")]
        cols += ["tower_fa_p0.01_pct", "blade_flap_p0.01_pct", "energy_loss_aep_pct", "energy_loss_etm_pct",
                 "derated_ntm", "pareto"]
        print(table[[c for c in cols if c in table.columns]].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0
