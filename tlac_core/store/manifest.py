"""The manifest: ``<root>/manifest.json``, a derived index ``key -> small row`` of the entries.

It is never the source of truth: ``objects/`` is. The file is only ever replaced whole
(temp file + fsync + ``os.replace``), so a reader sees a complete old or new version. Updates are
read-modify-write under an exclusive ``fcntl.flock`` on ``manifest.lock`` so that concurrent
writers of different keys do not drop each other's rows; and every listing reconciles the rows
with the key directories present in ``objects/`` (adds rows for unindexed objects, drops rows
whose object is gone), so even an update lost to a kill or to a filesystem without locks is
repaired the next time anyone lists the store.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from .fsutil import FILE_MODE, atomic_write, read_limited
from .keys import FORMAT_VERSION, is_key

try:  # POSIX only; without it updates are unlocked and listing repairs any lost row
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = ["Manifest"]

log = logging.getLogger("tlac.store")

_LIMIT = 1 << 30
Rows = dict[str, dict[str, Any]]


class Manifest:
    """Load and update ``manifest.json`` under ``root`` (temp files go to ``tmp_dir``)."""

    def __init__(self, root: Path, tmp_dir: Path):
        self.path = root / "manifest.json"
        self.lock_path = root / "manifest.lock"
        self.tmp_dir = tmp_dir

    def load(self) -> tuple[Rows, bool]:
        """``(rows, ok)``; ``ok`` is False when the file is missing or unreadable (rows empty)."""
        try:
            doc = json.loads(read_limited(self.path, _LIMIT))
        except FileNotFoundError:
            return {}, False
        except (OSError, ValueError, RecursionError) as exc:
            log.warning("manifest %s unreadable (%s); it will be rebuilt from objects/", self.path, exc)
            return {}, False
        rows = doc.get("rows") if isinstance(doc, dict) else None
        if (
            not isinstance(doc, dict)
            or doc.get("store_format") != FORMAT_VERSION
            or not isinstance(rows, dict)
            or not all(is_key(k) and isinstance(v, dict) for k, v in rows.items())
        ):
            log.warning("manifest %s is malformed; it will be rebuilt from objects/", self.path)
            return {}, False
        return rows, True

    def save(self, rows: Mapping[str, Mapping[str, Any]]) -> None:
        """Replace the file atomically with ``rows`` (caller holds the lock)."""
        doc = {"store_format": FORMAT_VERSION, "rows": {k: rows[k] for k in sorted(rows)}}
        data = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()
        atomic_write(self.path, data, self.tmp_dir, "manifest")

    @contextlib.contextmanager
    def locked(self) -> Iterator[None]:
        """Exclusive lock for read-modify-write of the manifest (between processes)."""
        if fcntl is None:
            yield
            return
        fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, FILE_MODE)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            yield
        finally:
            os.close(fd)  # closing releases the lock

    def update(
        self,
        add: Mapping[str, Mapping[str, Any]],
        drop: Iterable[str],
        *,
        exists: Callable[[str], bool],
        rebuild: Callable[[], Rows],
    ) -> Rows:
        """Add rows and drop rows (only those whose object really is gone), atomically.

        When the current file is missing or corrupt, ``rebuild()`` supplies the full row set.
        Returns the rows written.
        """
        with self.locked():
            rows, ok = self.load()
            if not ok:
                rows = rebuild()
            rows.update({k: dict(v) for k, v in add.items()})
            for key in drop:
                if key in rows and not exists(key):
                    del rows[key]
            self.save(rows)
            return rows
