"""``tlac report``: the estimation and TLAC figures of a case set (runs missing runs first)."""

from __future__ import annotations

import sys

from tlac_core.cli._common import add_cache_dir, add_machine_args, open_store, progress_bar
from tlac_core.cli._output import print_json


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("report", help="estimation or TLAC report", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="report", metavar="REPORT")
    for name, helptext in (("estimation", "coherence, estimation errors, ETM/NTM separation"),
                           ("tlac", "load change, energy loss and derated time of TLAC vs baseline")):
        r = sub.add_parser(name, help=helptext)
        r.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
        if name == "tlac":
            r.add_argument("--params", default=None, help="TLAC parameters TOML (default: the defaults)")
        r.add_argument("--json", action="store_true", help="print one JSON object")
        add_cache_dir(r)
        add_machine_args(r)
        r.set_defaults(func=run_estimation if name == "estimation" else run_tlac_report)
    p.set_defaults(func=lambda args: p.print_help() or 0)


def run_estimation(args) -> int:
    from tlac_core.cli._tlac import baseline_setup
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.workflow.reports import estimation_report
    from tlac_core.workflow.runs import ensure_runs

    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    with progress_bar(len(cases), "baseline runs", sys.stderr.isatty()) as update:
        runs, _ = ensure_runs(store, baseline_setup(args), cases, progress=update)
    rep = estimation_report(runs)
    if args.json:
        print_json(rep)
        return 0
    print("coherence falls to 0.5 at [Hz]: " + ", ".join(
        f"{k} {'never' if v is None else f'{v:.3f}'}" for k, v in rep["coherence_crossing_hz"].items()))
    print("estimation error (estimate - actual), bias / std:")
    for k, v in rep["error"].items():
        unit = "m/s" if k == "u_eff" else "1/s"
        print(f"  {k:8s} {v['bias']:+.5f} / {v['std']:.5f} {unit}")
    print("ETM/NTM separation, ROC AUC of the estimated segment statistics:")
    for stat, by in rep["separation_auc"].items():
        print(f"  {stat:11s} " + "  ".join(f"{u} m/s: {'-' if a is None else f'{a:.2f}'}" for u, a in by.items()))
    return 0


def run_tlac_report(args) -> int:
    from tlac_core.cli._tlac import baseline_setup, load_params
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.workflow.reports import tlac_report
    from tlac_core.workflow.tlac import run_tlac

    params = load_params(args.params)
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    with progress_bar(len(cases), "runs", sys.stderr.isatty()) as update:
        run = run_tlac(store, params, cases, baseline_setup(args), progress=update)
    rep = tlac_report(run.baseline, run.tlac, replay_s=run.replay.elapsed_s)
    if args.json:
        print_json(rep)
        return 0
    print(f"TLAC vs baseline on {len(cases)} cases (cut-off {run.prepared.cutoff:.3f} Hz, setup "
          f"{run.prepared.setup.digest}); load change at exceedance probability per 100 s segment:")
    for load, by in rep["load_change_pct"].items():
        print(f"  {load:10s} " + "  ".join(f"p={p[1:]}: {v:+.2f} %" for p, v in by.items()))
    e = rep["energy_loss_pct"]
    print(f"energy loss: NTM {e['ntm']:.2f} %, ETM {e['etm']:.2f} %, AEP-weighted {e['aep']:.2f} %")
    d = rep["derated_fraction"]
    print(f"time derated: NTM {100 * d['ntm']:.1f} %, ETM {100 * d['etm']:.1f} %; replay {rep['replay_s']:.3f} s")
    return 0
