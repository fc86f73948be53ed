"""Quarantine of corrupt entries and the sweep of writers' leftovers in tmp/."""

from __future__ import annotations

import datetime as _dt
import json
import logging
import os
import time
import uuid
from pathlib import Path
from typing import Any

from .fsutil import DIR_MODE, fsync_dir, read_limited, remove_tree, write_file

__all__ = ["utcnow", "quarantine_entry", "list_quarantined", "sweep_dir"]

log = logging.getLogger("tlac.store")


def utcnow() -> str:
    """The current UTC time as ISO 8601 with microseconds and a Z."""
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def quarantine_entry(src: Path, qdir: Path, key: str, reason: str, ino: int | None) -> Path | None:
    """Move entry directory ``src`` to ``qdir/<key>-<timestamp>/`` and write reason.json there.

    Skipped (None) when ``src`` is gone or no longer the inode ``ino`` that was found bad (a
    fresh entry replaced it meanwhile). Raises OSError when the move itself fails.
    """
    try:
        if ino is not None and os.lstat(src).st_ino != ino:
            return None
        os.makedirs(qdir, mode=DIR_MODE, exist_ok=True)
        stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%S%fZ")
        dst = qdir / f"{key}-{stamp}"
        if os.path.lexists(dst):
            dst = dst.with_name(f"{dst.name}-{os.getpid()}-{uuid.uuid4().hex[:8]}")
        os.rename(src, dst)
    except FileNotFoundError:
        return None  # someone else moved it
    note = json.dumps({"key": key, "reason": reason, "quarantined_utc": utcnow(), "pid": os.getpid()},
                      indent=1).encode()
    inside = dst.is_dir() and not dst.is_symlink()
    for path in ([dst / "reason.json"] if inside else []) + [dst.with_name(dst.name + ".reason.json")]:
        try:
            write_file(path, note)
            break
        except OSError:
            continue
    try:
        fsync_dir(src.parent)
    except OSError:
        pass
    log.warning("quarantined entry %s… to %s: %s", key[:12], dst, reason)
    return dst


def list_quarantined(qdir: Path) -> list[dict[str, Any]]:
    """``{"name", "key", "reason", "quarantined_utc"}`` for each quarantined entry, by name."""
    out: list[dict[str, Any]] = []
    try:
        names = sorted(os.listdir(qdir))
    except FileNotFoundError:
        return out
    for name in names:
        if name.endswith(".reason.json"):
            continue
        p = qdir / name
        info: dict[str, Any] = {}
        for r in (p / "reason.json", p.with_name(name + ".reason.json")):
            try:
                info = json.loads(read_limited(r, 1 << 20))
                break
            except (OSError, ValueError):
                continue
        if not isinstance(info, dict):
            info = {}
        out.append({"name": name, "key": name[:64], "reason": info.get("reason", "unknown"),
                    "quarantined_utc": info.get("quarantined_utc")})
    return out


def sweep_dir(tmp: Path, max_age: float) -> int:
    """Remove items of ``tmp`` whose newest mtime (item or direct child) is ``max_age`` s old."""
    now, removed = time.time(), 0
    try:
        items = list(os.scandir(tmp))
    except OSError:
        return 0
    for item in items:
        try:
            newest = item.stat(follow_symlinks=False).st_mtime
            if item.is_dir(follow_symlinks=False):
                for sub in os.scandir(item.path):
                    newest = max(newest, sub.stat(follow_symlinks=False).st_mtime)
        except OSError:
            continue
        if now - newest >= max_age:
            remove_tree(Path(item.path))
            removed += 1
    if removed:
        log.info("swept %d leftover(s) from %s", removed, tmp)
    return removed
