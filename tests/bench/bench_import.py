"""Import of a 600 s, 113-channel OpenFAST .outb (Test2, FileID 2, 10 Hz) into a fresh store:
reading alone, reading + the OpenFAST channel map, and the whole import (also stored), best of 5."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from tlac_core.io import apply_map, load_channel_map, read_result
from tlac_core.store import Store
from tlac_core.workflow.imports import import_files

TEST2 = Path(__file__).resolve().parents[1] / "core" / "io" / "fixtures" / "Test2.outb"


def _best(fn, n=5) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> dict:
    cmap = load_channel_map("openfast")
    out = {"read_s": _best(lambda: read_result(TEST2)),
           "read_map_s": _best(lambda: apply_map(read_result(TEST2).series, cmap))}

    def fresh_import():
        with tempfile.TemporaryDirectory() as d:
            import_files(Store(d), [TEST2], channel_map="openfast")

    out["import_s"] = _best(fresh_import)
    for k, v in out.items():
        print(f"{k}: {v * 1e3:.1f} ms")
    return out
