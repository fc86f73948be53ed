"""Options and helpers shared by the sub-commands that touch the store or run cases."""

from __future__ import annotations

import contextlib
import math
import os
import sys

from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError


def add_cache_dir(p) -> None:
    p.add_argument("--cache-dir", default=None,
                   help="results store and caches (default: $TLAC_CACHE_DIR, else the project's cached_runs/)")


def add_machine_args(p) -> None:
    p.add_argument("--turbine", default=None, help="turbine definition TOML (default: the packaged DTU 10 MW)")
    p.add_argument("--controller-file", default=None, help="baseline controller constants TOML (default: DTUWEC)")


EXECUTORS = ("local", "process", "dask")


def default_workers() -> int:
    """The cores this process may use (its CPU affinity, else the CPU count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def add_executor_args(p, dask: bool = False) -> None:
    kinds = "local (this process, for debugging), process (a pool, the default)" + (" or dask" if dask else "")
    p.add_argument("--executor", default="process", help=kinds)
    p.add_argument("--workers", default=None, help="worker processes of the pool (default: the machine's cores)")
    if dask:
        p.add_argument("--dask-scheduler", default=None, help="address of a running Dask scheduler (default: a "
                       "LocalCluster on 127.0.0.1)")


def executor_from_args(args):
    """:func:`make_executor` for the ``--executor``/``--workers`` options (checked first)."""
    workers = None if args.workers is None else number("--workers", args.workers, int, 1, 256)
    allowed = EXECUTORS if hasattr(args, "dask_scheduler") else EXECUTORS[:2]
    if args.executor not in allowed:
        raise ConfigError("--executor", args.executor, f"one of {', '.join(allowed)}")
    return make_executor(args.executor, workers, getattr(args, "dask_scheduler", None))


@contextlib.contextmanager
def make_executor(kind: str, workers: int | None, scheduler: str | None = None):
    """An executor for ``kind`` (None for local, or for a pool of one worker: the same numbers,
    without a process start), shut down on exit. The runner cuts a set into the same batches on
    every executor, so the results do not depend on it."""
    if kind not in EXECUTORS:
        raise ConfigError("--executor", kind, f"one of {', '.join(EXECUTORS)}")
    n = workers or default_workers()
    if kind == "local" or (kind == "process" and n == 1):
        yield None
        return
    if kind == "process":
        from tlac_core.simulation.runner import process_pool

        with process_pool(n) as ex:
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


def open_store(args):
    from tlac_core.store import Store

    return Store(resolve_cache_dir(args.cache_dir))


def number(flag: str, text: str, kind: type = float, lo: float | None = None, hi: float | None = None,
           allowed: str | None = None):
    """Parse a number given on the command line; errors name the flag and the range (``allowed``
    overrides the text, e.g. with a field's own range that its validator checks later)."""
    if allowed is None:
        allowed = ("an integer" if kind is int else "a number") + (
            f" in {lo:g}..{hi:g}" if lo is not None and hi is not None else "")
    try:
        value = kind(text)
    except (TypeError, ValueError):
        raise ConfigError(flag, text, allowed) from None
    if (kind is float and not math.isfinite(value)) or (lo is not None and value < lo) or (
            hi is not None and value > hi):
        raise ConfigError(flag, text, allowed)
    return value


@contextlib.contextmanager
def progress_bar(total: int, label: str, enabled: bool = True):
    """A terminal progress bar on stderr (tqdm); yields update(done, total)."""
    if not enabled:
        yield lambda done, total: None
        return
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit="case", file=sys.stderr, leave=True,
               mininterval=0.2 if sys.stderr.isatty() else 5.0,
               bar_format="{l_bar}{bar}| {n:.1f}/{total} cases [{elapsed}<{remaining}]")
    last = [0.0]

    def update(done: float, total_: int) -> None:
        if total_ != bar.total:  # a total that becomes known on the way (e.g. a sweep's phases)
            bar.total = total_
        bar.update(done - last[0])
        last[0] = done

    try:
        yield update
    finally:
        bar.close()
