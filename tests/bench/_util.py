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
