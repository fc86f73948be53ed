"""Helpers shared by the benchmarks."""

from __future__ import annotations

import resource
import time
from contextlib import contextmanager


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far [MiB]."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


@contextmanager
def timer(results: dict, key: str):
    """Store the wall time of the block [s] in ``results[key]``."""
    t0 = time.perf_counter()
    yield
    results[key] = time.perf_counter() - t0


def timed_run_cases(cases, setup, store, cache, workers: int | None):
    """``run_cases`` in this process (``workers`` None) or on a spawn pool of ``workers``:
    (run summary, wall time [s])."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from tlac_core.simulation.runner import run_cases

    t0 = time.perf_counter()
    if workers is None:
        summary = run_cases(cases, setup, store, cache_dir=cache)
    else:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            summary = run_cases(cases, setup, store, executor=ex, cache_dir=cache)
    return summary, time.perf_counter() - t0
