"""``tlac report``: the estimation and TLAC figures of a case set (runs missing runs first)."""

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


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("report", help="estimation or TLAC report", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="report", metavar="REPORT")
    for name, helptext in (("estimation", "coherence, estimation errors, ETM/NTM separation"),
                           ("tlac", "load change, energy loss and derated time of TLAC vs baseline")):
        r = sub.add_parser(name, help=helptext)
        r.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
        if name == "tlac":
            r.add_argument("--params", default=None, help="TLAC parameters TOML (keys override the preset's)")
            add_preset_args(r)
            add_threshold_args(r)
            r.add_argument("--no-ceiling", action="store_true",
                           help="skip the actuator ceiling (P_sp = p_lim whenever in the band; one closed-loop run "
                           "of the set per p_lim, band and strategy, then cached)")
            r.add_argument("--n-boot", default="200", help="bootstrap resamples of the intervals (default 200)")
        r.add_argument("--json", action="store_true", help="print one JSON object")
        add_executor_args(r)
        add_cache_dir(r)
        add_machine_args(r)
        r.set_defaults(func=run_estimation if name == "estimation" else run_tlac_report)
    p.set_defaults(func=lambda args: p.print_help() or 0)


def run_estimation(args) -> int:
    from tlac_core.cli._tlac import baseline_setup
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.workflow.reports import estimation_report
    from tlac_core.workflow.runs import ensure_runs

    pool = executor_from_args(args)  # its options are checked first
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    with pool as ex, progress_bar(len(cases), "baseline runs", sys.stderr.isatty()) as update:
        runs, _ = ensure_runs(store, baseline_setup(args), cases, progress=update, executor=ex)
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
    from tlac_core.cli._common import number
    from tlac_core.cli._tlac import baseline_setup, load_params
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.workflow.reports import tlac_report
    from tlac_core.workflow.tlac import run_tlac

    pool = executor_from_args(args)  # its options are checked first
    params = load_params(args.params, args.preset)
    n_boot = number("--n-boot", args.n_boot, int, 0, 10000)
    cases = resolve_case_set(args.case_set).cases()
    store = open_store(args)
    with pool as ex, progress_bar(len(cases), "runs", sys.stderr.isatty()) as update:
        run = run_tlac(store, params, cases, baseline_setup(args), executor=ex, progress=update,
                       thresholds=args.thresholds, ceiling=not args.no_ceiling)
    rep = tlac_report(run.baseline, run.tlac, replay_s=run.replay.elapsed_s, ceiling=run.ceiling,
                      threshold_mode=run.threshold_mode, threshold_seeds=run.threshold_seeds,
                      evaluation_seeds=run.evaluation_seeds, n_boot=n_boot)
    rep["preset"] = args.preset if args.params is None else None
    rep["wall_s"] = run.wall_s
    if args.json:
        print_json(rep)
        return 0
    print_text(rep, len(cases), run.prepared.cutoff, run.prepared.setup.digest)
    return 0


def _ci(pair) -> str:
    lo, hi = pair
    return "-" if lo is None or hi is None else f"[{lo:+.2f}, {hi:+.2f}]"


def print_text(rep: dict, n_cases: int, cutoff: float, digest: str) -> None:
    """The report for a reader (the same figures as the JSON)."""
    mode = rep["threshold_mode"]
    label = "held-out" if mode == "held-out" else "IN-SAMPLE (optimistic: fitted on the evaluated cases)"
    print(f"TLAC vs baseline on {n_cases} cases, preset {rep.get('preset') or '(parameter file)'} (cut-off "
          f"{cutoff:.3f} Hz, setup {digest})")
    print(f"thresholds {label}: seeds {rep['threshold_seeds']}; evaluated on seeds {rep['evaluation_seeds']}")
    conf = round(100 * rep["confidence"])
    print(f"extreme-load change at exceedance probability per 100 s segment (fit per load, {conf} % paired-seed "
          f"bootstrap interval, * = excludes 0; ceiling = P_sp = p_lim whenever in the band):")
    subsets = [("pooled", rep["load_change_pct"], rep["ci90_pct"], rep.get("ceiling_pct"))]
    subsets += [(s, rep["per_dlc"][s], rep["per_dlc_ci90_pct"][s], (rep.get("ceiling_per_dlc") or {}).get(s))
                for s in rep["per_dlc"]]
    for name, change, ci, ceil in subsets:
        print(f"  {name} ({rep['blocks'][name]} blocks)")
        for load, by in change.items():
            parts = []
            for p, v in by.items():
                star = "*" if ci[load][p][0] is not None and (ci[load][p][0] > 0 or ci[load][p][1] < 0) else " "
                c = (ceil or {}).get(load, {}).get(p)
                frac = f", ceiling {c:+.2f} %" if c is not None else ""
                parts.append(f"p={p[1:]}: {v:+.2f} % {_ci(ci[load][p])}{star}{frac}")
            print(f"    {load:10s} [{rep['fit'][load]:6s}] " + "   ".join(parts))
    emp = rep["empirical"]
    print("  empirical quantiles (pooled): " + "; ".join(
        f"{load} " + ", ".join(f"p={p[1:]} {v:+.2f} % {_ci(emp['ci90_pct'][load][p])}" for p, v in by.items())
        for load, by in emp["change_pct"].items()))
    for w in rep["warnings"]:
        print(f"  warning: {w}")
    d, dc = rep["del_change_pct"], rep["del_ci90_pct"]
    print("lifetime DEL change (NTM, 1 Hz, Rayleigh-weighted): " + ", ".join(
        f"{k} {'-' if v is None else f'{v:+.2f} %'} {_ci(dc[k])}" for k, v in d.items()))
    e = rep["energy_loss_pct"]
    cov = rep["aep_coverage"]
    print(f"energy loss: NTM {e['ntm']:.2f} %, ETM {e['etm']:.2f} %, AEP-weighted {e['aep']:.2f} % "
          f"({cov['distribution']}, bins {cov['bins_m_s'][0][0]:g}-{cov['bins_m_s'][-1][1]:g} m/s, NTM only)")
    ce = rep.get("ceiling_energy_loss_pct")
    if ce:
        print(f"ceiling energy loss: NTM {ce['ntm']:.2f} %, ETM {ce['etm']:.2f} %, AEP-weighted {ce['aep']:.2f} %")
    dr = rep["derated_fraction"]
    replay = "" if rep["replay_s"] is None else f"; replay {rep['replay_s']:.3f} s"
    print(f"time derated: NTM {100 * dr['ntm']:.1f} %, ETM {100 * dr['etm']:.1f} %{replay}")
    if rep.get("wall_s"):
        print("computed now [s wall]: " + ", ".join(f"{k} {v:.1f}" for k, v in rep["wall_s"].items()))
