"""``tlac simulate``: run a case set closed loop and keep the results in the store."""

from __future__ import annotations

import sys

from tlac_core.cli._common import (
    add_cache_dir,
    add_executor_args,
    add_machine_args,
    executor_from_args,
    open_store,
    progress_bar,
)
from tlac_core.cli._output import print_json
from tlac_core.cli._tlac import add_preset_args, add_threshold_args
from tlac_core.schema import ConfigError


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="run a case set closed loop (results go to the store)",
                              description=__doc__.splitlines()[0])
    p.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
    p.add_argument("--controller", default="baseline", help="baseline or tlac")
    p.add_argument("--params", default=None, help="TLAC parameters TOML (with --controller tlac)")
    add_preset_args(p)
    add_threshold_args(p)
    add_executor_args(p, dask=True)
    add_cache_dir(p)
    add_machine_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON summary object")
    p.set_defaults(func=run)


def run(args) -> int:
    from tlac_core.cli._tlac import baseline_setup, load_params
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.simulation.runner import run_cases

    if args.controller not in ("baseline", "tlac"):
        raise ConfigError("--controller", args.controller, "baseline or tlac")
    if args.params is not None and args.controller != "tlac":
        raise ConfigError("--params", args.params, "only with --controller tlac")
    case_set = resolve_case_set(args.case_set)
    base = baseline_setup(args)
    params = load_params(args.params, args.preset) if args.controller == "tlac" else None
    store = open_store(args)
    cases = case_set.cases()
    show = sys.stderr.isatty() or not args.json
    with executor_from_args(args) as ex, \
            progress_bar(len(cases), f"{case_set.name} {args.controller}", show) as update:
        if params is None:
            summary = run_cases(cases, base, store, executor=ex, progress=update)
        else:
            from tlac_core.workflow.tlac import run_tlac  # its analysis imports (pandas) only when used

            # the closed-loop runs are stored for later reading, and the summary is all it prints
            run = run_tlac(store, params, cases, base, executor=ex, progress=update, thresholds=args.thresholds,
                           load_closed_loop=False, replay=False)
            summary = run.tlac_summary
            if run.baseline_summary.computed and not args.json:
                print(f"baseline: {run.baseline_summary.computed} case(s) computed; thresholds {run.threshold_mode} "
                      f"(seeds {', '.join(map(str, run.threshold_seeds))})")
    d = summary.as_dict()
    if args.json:
        print_json(d)
    else:
        print(f"{d['cases']} cases: {d['computed']} computed, {d['from_store']} from the store, "
              f"{d['wall_s']:.1f} s wall, {d['turbine_s_per_wall_s']:.0f} turbine-s per wall-s"
              + (f" ({d['resumed_s']:.0f} turbine-s resumed from the baseline runs)" if d["resumed_s"] else "")
              + f"; store: {store.root}")
    return 0
