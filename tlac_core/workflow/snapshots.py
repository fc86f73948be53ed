"""Set snapshots: the stacked channels of a set of stored runs in one file, so a set loads fast.

Loading a set entry by entry reads and verifies about 50 arrays a run (about 12 ms a run, 1.2 s
for the reference set and its threshold set, the dashboard's first view). A snapshot is the
RunData of one ordered list of store keys: one ``.npy`` of shape (n_channels, n_cases, n_t)
and a JSON header (channel names, units, the time grid, the keys, the SHA-256 of the array).
It is derived data under ``<store root>/snapshots/``, named by a digest of the keys (an entry's
content is fixed by its key, so the same keys give the same data). A snapshot is used only when
every one of its keys is still in the store and its checksum holds (checked on the array's
first read, then while the file stays the one checked: ``<digest>.verified``); anything else
(missing, corrupt, another format) reads as a miss and the caller loads entry by entry and writes
a fresh one. Nothing is unpickled (``allow_pickle=False``). A loaded snapshot's channels are read-only
views of the memory-mapped file.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import CASE_COLUMNS, RunData
from tlac_core.paths import least_recent, write_atomically

__all__ = ["snapshot_path", "load_snapshot", "save_snapshot", "FORMAT"]

log = logging.getLogger(__name__)

FORMAT = 1
#: snapshots kept (least recently used removed first): the sets a session goes back to
#: (baseline, threshold set, a few parameter sets), bounded on disk (~100 MB each for 700 s sets)
MAX_SNAPSHOTS = 8
_MAX_HEADER = 1 << 22  # bytes; a header is a few kB per case


def snapshot_path(root: str | os.PathLike, keys: Sequence[str]) -> Path:
    """Where the snapshot of ``keys`` (in this order) lives under the store ``root``."""
    digest = hashlib.sha256(("\n".join(["tlac-snapshot", str(FORMAT), *keys])).encode()).hexdigest()[:32]
    return Path(root) / "snapshots" / digest


def _sha256(a: np.ndarray) -> str:
    return hashlib.sha256(memoryview(np.ascontiguousarray(a)).cast("B")).hexdigest()


def _stamp(path: Path) -> list[int]:
    st = path.stat()
    return [st.st_ino, st.st_size, st.st_mtime_ns]


def _verified(base: Path, stack: np.ndarray, sha256: str) -> bool:
    """Whether the array file of ``base`` holds ``sha256``: checked on its first read (the
    dashboard's two sets, 112 MB, took 0.06-0.11 s of each start), then trusted while the file is the one that was
    checked (same inode, size and modification time, kept in ``<base>.verified``), as the store
    checks an entry on its first read."""
    npy, seal = base.with_suffix(".npy"), base.with_suffix(".verified")
    stamp = _stamp(npy)
    with contextlib.suppress(OSError, ValueError):
        if json.loads(seal.read_bytes()) == {"sha256": sha256, "file": stamp}:
            return True
    if _sha256(stack) != sha256:
        return False
    with contextlib.suppress(OSError):
        write_atomically(seal, lambda fh: fh.write(json.dumps({"sha256": sha256, "file": stamp}).encode()))
    return True


def load_snapshot(root: str | os.PathLike, keys: Sequence[str], case_rows: Sequence[dict]) -> RunData | None:
    """The RunData of ``keys`` from its snapshot, or None (no snapshot, or not valid)."""
    base = snapshot_path(root, keys)
    try:
        with open(base.with_suffix(".json"), "rb") as f:
            raw = f.read(_MAX_HEADER + 1)
        if len(raw) > _MAX_HEADER:
            raise ValueError("header too large")
        head = json.loads(raw)
        if head.get("format") != FORMAT or head.get("keys") != list(keys):
            raise ValueError("another format or other keys")
        # mapped, not read: the page cache serves it, shared and read-only (reading 70 MB into fresh
        # memory took 0.9 s of page faults on a 2-core VM, mapping it and checking its sum 0.06 s;
        # the sum is checked on its first read only)
        stack = np.load(base.with_suffix(".npy"), allow_pickle=False, mmap_mode="r")
        names = head["channels"]
        time = np.asarray(head["time"], dtype=float)
        if stack.shape != (len(names), len(keys), time.size) or not _verified(base, stack, head["sha256"]):
            raise ValueError("shape or checksum mismatch")
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        log.warning("snapshot %s unusable (%s); loading the runs one by one", base.name, exc)
        return None
    with contextlib.suppress(OSError):
        os.utime(base.with_suffix(".json"))  # recently used: pruned last (the array's times stay its own)
    channels = {name: stack[i] for i, name in enumerate(names)}
    units = {k: tuple(v) for k, v in head["units"].items()}
    return RunData(time, channels, pd.DataFrame(list(case_rows), columns=list(CASE_COLUMNS)), units)


def save_snapshot(root: str | os.PathLike, keys: Sequence[str], data: RunData) -> Path | None:
    """Write the snapshot of ``data`` (the runs of ``keys``); None when its channels do not share
    one dtype or the directory is not writable (a snapshot is an optimisation, never required)."""
    names = list(data.channels)
    dtypes = {data.channels[n].dtype for n in names}
    if len(dtypes) != 1 or not names:
        return None
    stack = np.stack([np.asarray(data.channels[n]) for n in names])
    head = {"format": FORMAT, "keys": list(keys), "channels": names, "time": data.time.tolist(),
            "units": {k: list(v) for k, v in data.units.items()}, "sha256": _sha256(stack)}
    base = snapshot_path(root, keys)
    try:  # the array first: the header names its checksum
        write_atomically(base.with_suffix(".npy"), lambda fh: np.save(fh, stack, allow_pickle=False))
        write_atomically(base.with_suffix(".json"), lambda fh: fh.write(json.dumps(head).encode()))
    except OSError as exc:
        log.warning("snapshot %s not written (%s)", base.name, exc)
        return None
    _prune(base.parent)
    return base


def _prune(directory: Path) -> None:
    """Remove all but the :data:`MAX_SNAPSHOTS` most recently used snapshots."""
    for old in least_recent(directory, "*.json", MAX_SNAPSHOTS):  # a load touches the header
        for p in (old.with_suffix(".npy"), old.with_suffix(".verified"), old):
            p.unlink(missing_ok=True)
