"""``tlac simulate``: run a case set closed loop and keep the results in the store."""

from __future__ import annotations

import contextlib
import os
import sys

from tlac_core.cli._common import add_cache_dir, add_machine_args, number, open_store, progress_bar
from tlac_core.cli._output import print_json
from tlac_core.cli._tlac import add_preset_args, add_threshold_args
from tlac_core.schema import ConfigError

EXECUTORS = ("local", "process", "dask")


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="run a case set closed loop (results go to the store)",
                              description=__doc__.splitlines()[0])
    p.add_argument("--set", dest="case_set", default="reference", help="'reference' or a case-matrix TOML file")
    p.add_argument("--controller", default="baseline", help="baseline or tlac")
    p.add_argument("--params", default=None, help="TLAC parameters TOML (with --controller tlac)")
    add_preset_args(p)
    add_threshold_args(p)
    p.add_argument("--executor", default="local", help="local (this process), process (a pool) or dask")
    p.add_argument("--workers", default=None, help="worker processes for process/dask (default: CPU count)")
    p.add_argument("--dask-scheduler", default=None, help="address of a running Dask scheduler (default: a "
                   "LocalCluster on 127.0.0.1)")
    add_cache_dir(p)
    add_machine_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON summary object")
    p.set_defaults(func=run)


@contextlib.contextmanager
def make_executor(kind: str, workers: int | None, scheduler: str | None = None):
    """An executor for ``kind`` (None for local), shut down on exit."""
    if kind not in EXECUTORS:
        raise ConfigError("--executor", kind, f"one of {', '.join(EXECUTORS)}")
    if kind == "local":
        yield None
        return
    n = workers or os.cpu_count() or 1
    if kind == "process":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")) as ex:
            yield ex
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("--executor", kind, "local or process (install the dask extra for dask: "
                          "pip install 'tlac[dask]')") from None
    if scheduler:
        with Client(scheduler) as client:
            yield client.get_executor()
        return
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client.get_executor()


def run(args) -> int:
    from tlac_core.cli._tlac import baseline_setup, load_params
    from tlac_core.simulation.cases import resolve_case_set
    from tlac_core.simulation.runner import run_cases
    from tlac_core.workflow.tlac import run_tlac

    if args.controller not in ("baseline", "tlac"):
        raise ConfigError("--controller", args.controller, "baseline or tlac")
    if args.params is not None and args.controller != "tlac":
        raise ConfigError("--params", args.params, "only with --controller tlac")
    workers = None if args.workers is None else number("--workers", args.workers, int, 1, 256)
    case_set = resolve_case_set(args.case_set)
    base = baseline_setup(args)
    params = load_params(args.params, args.preset) if args.controller == "tlac" else None
    store = open_store(args)
    cases = case_set.cases()
    show = sys.stderr.isatty() or not args.json
    with make_executor(args.executor, workers, args.dask_scheduler) as ex, \
            progress_bar(len(cases), f"{case_set.name} {args.controller}", show) as update:
        if params is None:
            summary = run_cases(cases, base, store, executor=ex, progress=update)
        else:
            run = run_tlac(store, params, cases, base, executor=ex, progress=update, thresholds=args.thresholds)
            summary = run.tlac_summary
            if run.baseline_summary.computed and not args.json:
                print(f"baseline: {run.baseline_summary.computed} case(s) computed; thresholds {run.threshold_mode} "
                      f"(seeds {', '.join(map(str, run.threshold_seeds))})")
    d = summary.as_dict()
    if args.json:
        print_json(d)
    else:
        print(f"{d['cases']} cases: {d['computed']} computed, {d['from_store']} from the store, "
              f"{d['wall_s']:.1f} s wall, {d['turbine_s_per_wall_s']:.0f} turbine-s per wall-s; store: {store.root}")
    return 0
