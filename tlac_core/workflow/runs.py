"""Case sets in the store: run what is missing, load what is there as RunData."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from tlac_core.analysis.runs import RunData
from tlac_core.config import Case
from tlac_core.schema import ConfigError
from tlac_core.simulation.runner import DEFAULT_BATCH, RunSummary, run_cases, run_keys
from tlac_core.simulation.setup import Setup
from tlac_core.workflow.snapshots import load_snapshot, save_snapshot

__all__ = ["case_row", "run_keys", "load_runs", "ensure_runs", "missing_cases"]


def case_row(case: Case) -> dict:
    """The RunData case row of ``case``."""
    return {"model": case.model, "dlc": case.dlc, "wind_speed": case.wind_speed, "seed": case.seed,
            "direction_deg": round(math.degrees(case.direction), 9), "turbulence_class": case.turbulence_class,
            "transient": case.transient, "label": case.label}


def missing_cases(store, setup: Setup, cases: Sequence[Case]) -> list[Case]:
    """The cases of ``cases`` that ``store`` does not hold for ``setup``."""
    return [c for c, k in zip(cases, run_keys(store, setup, cases), strict=True) if not store.contains(k)]


def _from_snapshot(store, keys: list[str], rows: list[dict]) -> RunData | None:
    """The snapshot of ``keys`` when every entry is in ``store`` and the snapshot is valid, else None."""
    root = getattr(store, "root", None)
    if root is None or not keys or not all(store.contains(k) for k in keys):
        return None
    return load_snapshot(root, keys, rows)


def load_runs(store, setup: Setup, cases: Sequence[Case]) -> RunData:
    """The stored channels of ``cases`` run with ``setup``; raises ConfigError when one is missing.

    A set read once is kept as a snapshot (:mod:`tlac_core.workflow.snapshots`) and read from
    it the next time, while all its entries are still in the store."""
    keys = run_keys(store, setup, cases)
    rows = [case_row(c) for c in cases]
    snap = _from_snapshot(store, keys, rows)
    return snap if snap is not None else _from_entries(store, setup, cases, keys, rows)


def _from_entries(store, setup: Setup, cases: Sequence[Case], keys: list[str], rows: list[dict]) -> RunData:
    """:func:`load_runs` entry by entry (each one verified), and the set's snapshot written."""
    entries, units = [], None
    for c, key in zip(cases, keys, strict=True):
        e = store.get(key)
        if e is None:
            raise ConfigError("runs", c.label, f"a stored run of this case with setup {setup.digest} "
                              "(run `tlac simulate` first)")
        entries.append(e.arrays)
        units = units or {k: tuple(v) for k, v in e.meta.get("units", {}).items()}
    data = RunData.from_cases(entries, rows, units or {})
    root = getattr(store, "root", None)
    if root is not None and getattr(store, "writable", True):
        save_snapshot(root, keys, data)
    return data


def ensure_runs(store, setup: Setup, cases: Sequence[Case], *, executor=None, progress=None,
                cache_dir=None, time_limit: float | None = None, batch_size: int = DEFAULT_BATCH,
                load: bool = True) -> tuple[RunData | None, RunSummary]:
    """Run the missing cases (within ``time_limit`` [s]), then load all of them (None without
    ``load``).

    With ``load``, a set whose entries are all in the store and whose snapshot is valid is read
    from the snapshot, without the runner's check of each entry: the snapshot's checksum covers
    the data it gives (the check read and hashed every payload, 0.15 s for the 60 runs of the
    reference set's threshold set). An entry damaged meanwhile is found by the next read of
    it, which quarantines it; the set's snapshot is then no longer used, and the next call
    runs the case again."""
    if not load:
        return None, run_cases(cases, setup, store, executor=executor, progress=progress, cache_dir=cache_dir,
                               time_limit=time_limit, batch_size=batch_size)
    started = time.perf_counter()
    keys = run_keys(store, setup, cases)
    rows = [case_row(c) for c in cases]
    snap = _from_snapshot(store, keys, rows)
    if snap is not None:
        if progress is not None:
            progress(len(cases), len(cases))
        return snap, RunSummary(len(cases), 0, len(cases), time.perf_counter() - started, keys)
    summary = run_cases(cases, setup, store, executor=executor, progress=progress, cache_dir=cache_dir,
                        time_limit=time_limit, batch_size=batch_size)
    # the snapshot missed above: the set is read entry by entry (and its snapshot written anew)
    return _from_entries(store, setup, cases, keys, rows), summary
