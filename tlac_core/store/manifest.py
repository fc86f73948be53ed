"""The manifest: a derived index ``key -> small row`` of the entries.

It is never the source of truth: ``objects/`` is. It is two files under the root:

- ``manifest.json``, the rows as of its last rewrite, only ever replaced whole (temp file +
  fsync + ``os.replace``), so a reader sees a complete old or new version;
- ``manifest.log``, the changes since: one JSON line ``{"add": {key: row}, "drop": [key]}`` per
  update, appended and fsynced. An update therefore costs its own rows, not the store's (a batch
  of 18 runs on a store of 5,000: 0.6 ms, where rewriting the rows took 58 ms; ``tests/bench/run.py
  store``). Once the log outgrows the rows file, an update folds it in (a rewrite, then the log
  emptied).

Updates happen under an exclusive ``fcntl.flock`` on ``manifest.lock``, so that concurrent
writers of different keys do not drop each other's rows. A reader takes no lock: it reads the log
before the rows file, and a rewrite replaces the rows file before it empties the log, so what it
reads is never older than either. A line cut short by a kill, or damaged, is skipped (the next
append starts on a line of its own). Every listing reconciles the rows with the key directories
present in ``objects/`` (adds rows for unindexed objects, drops rows whose object is gone), so
even an update lost to a kill or to a filesystem without locks is repaired the next time anyone
lists the store.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from .fsutil import FILE_MODE, append_line, atomic_write, read_limited
from .keys import FORMAT_VERSION, is_key

try:  # POSIX only; without it updates are unlocked and listing repairs any lost row
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = ["Manifest"]

log = logging.getLogger("tlac.store")

_LIMIT = 1 << 30
#: the log is folded into the rows file once it is larger than this and than the rows file [bytes]
_LOG_MIN = 256 << 10
Rows = dict[str, dict[str, Any]]


class Manifest:
    """Load and update ``manifest.json`` and ``manifest.log`` under ``root`` (temp files go to
    ``tmp_dir``)."""

    def __init__(self, root: Path, tmp_dir: Path):
        self.path = root / "manifest.json"
        self.log_path = root / "manifest.log"
        self.lock_path = root / "manifest.lock"
        self.tmp_dir = tmp_dir

    def load(self) -> tuple[Rows, bool]:
        """``(rows, ok)``; ``ok`` is False when either file is unreadable or malformed, or the rows
        file is missing (rows empty)."""
        changes = self._read_log()  # first: see the module docstring
        rows, ok = self._read_rows()
        if not ok or changes is None:
            return {}, False
        for add, drop in changes:
            rows.update(add)
            for key in drop:
                rows.pop(key, None)
        return rows, True

    def _read_rows(self) -> tuple[Rows, bool]:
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
            or not _rows_ok(rows)
        ):
            log.warning("manifest %s is malformed; it will be rebuilt from objects/", self.path)
            return {}, False
        return rows, True

    def _read_log(self) -> list[tuple[Rows, list[str]]] | None:
        """The log's changes in order ([] without a log), or None when it cannot be read. A line
        that is not a change is skipped: the update it held is lost, as one lost to a kill, and
        the next listing repairs the rows."""
        try:
            data = read_limited(self.log_path, _LIMIT)
        except FileNotFoundError:
            return []
        except (OSError, ValueError) as exc:
            log.warning("manifest log %s unreadable (%s); the manifest will be rebuilt", self.log_path, exc)
            return None
        lines = data.split(b"\n")
        changes, skipped = [], 0
        for i, line in enumerate(lines):
            try:
                doc = json.loads(line)
                add, drop = doc["add"], doc["drop"]
                if not (isinstance(add, dict) and _rows_ok(add) and isinstance(drop, list)
                        and all(is_key(k) for k in drop)):
                    raise ValueError("not a change")
            except (ValueError, TypeError, KeyError, RecursionError):
                skipped += i < len(lines) - 1  # the last: empty, or cut short by a kill while appended
                continue
            changes.append((add, drop))
        if skipped:
            log.warning("manifest log %s: %d line(s) that are not a change skipped; the next listing "
                        "repairs the rows", self.log_path, skipped)
        return changes

    def save(self, rows: Mapping[str, Mapping[str, Any]]) -> None:
        """Replace the rows file atomically with ``rows``, then empty the log (caller holds the lock)."""
        doc = {"store_format": FORMAT_VERSION, "rows": {k: rows[k] for k in sorted(rows)}}
        data = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()
        atomic_write(self.path, data, self.tmp_dir, "manifest")
        with contextlib.suppress(FileNotFoundError):
            os.truncate(self.log_path, 0)

    def _append(self, add: Mapping[str, Mapping[str, Any]], drop: list[str]) -> int:
        """Append one change to the log (caller holds the lock); the log's size after it."""
        line = json.dumps({"add": add, "drop": drop}, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return append_line(self.log_path, line.encode())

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
    ) -> None:
        """Add rows and drop rows (only those whose object really is gone), atomically: one line
        appended to the log. Without a rows file (a new store), and when the log has outgrown
        it, the rows are written whole instead (``rebuild()`` supplies them when the files do
        not give them)."""
        with self.locked():
            gone = [key for key in drop if not exists(key)]
            try:
                whole = os.stat(self.path).st_size
            except FileNotFoundError:
                whole = -1
            if whole >= 0 and self._append(dict(add), gone) <= max(whole, _LOG_MIN):
                return
            rows, ok = self.load()
            if not ok:
                rows = rebuild()
            rows.update({k: dict(v) for k, v in add.items()})
            for key in gone:
                rows.pop(key, None)
            self.save(rows)

    def rewrite(self, rows: Mapping[str, Mapping[str, Any]]) -> None:
        """Replace the manifest with ``rows`` (under the lock): for a rebuild from objects/."""
        with self.locked():
            self.save(rows)


def _rows_ok(rows: dict) -> bool:
    return all(is_key(k) and isinstance(v, dict) for k, v in rows.items())
