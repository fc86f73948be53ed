"""The read protocol: find entries, verify an entry (size, sha256, strict parse), list rows.

Verification results are cached per process by the files' signature (inode, size, mtime_ns of
meta.json and data.npz), so re-reading an unchanged entry skips the sha256. Files modified less
than ``RACY_SECONDS`` before verification are never cached (a rewrite within the filesystem's
timestamp granularity would otherwise keep the same signature; cf. git's "racy" index entries).
"""

from __future__ import annotations

import hashlib
import os
import stat
import threading
import time
from pathlib import Path

from .entry import META_NAME, PAYLOAD_NAME, Entry, parse_record, row_of
from .errors import CorruptEntry
from .fsutil import read_limited
from .keys import is_key
from .payload import decode_npz

__all__ = ["load_entry", "forget", "scan_keys", "read_rows", "META_LIMIT", "RACY_SECONDS"]

META_LIMIT = 64 << 20
RACY_SECONDS = 2.0

_VERIFIED: dict[tuple[str, str], tuple] = {}
_VERIFIED_LOCK = threading.Lock()
_VERIFIED_MAX = 100_000


def forget(root: str, key: str) -> None:
    """Drop the cached verified state of ``key`` in the store at ``root``."""
    with _VERIFIED_LOCK:
        _VERIFIED.pop((root, key), None)


def load_entry(root: str, key: str, d: Path, st: os.stat_result) -> Entry:
    """Read and verify the entry directory ``d`` (``st`` = its lstat). Raises CorruptEntry with
    the reason when the entry is bad, OSError when it cannot be read (not proven bad)."""
    rec, data, remember = _checked_payload(root, key, d, st)
    arrays = decode_npz(data, rec["arrays"])
    remember()
    return Entry(key=key, arrays=arrays, meta=rec["meta"], summary=rec["summary"], spec=rec.get("spec"),
                 created_utc=rec["created_utc"], record=rec)


def check_entry(root: str, key: str, d: Path, st: os.stat_result) -> bool:
    """:func:`load_entry`'s checks short of decoding the arrays (the record, the payload's size and
    sha256): True, or raises as :func:`load_entry` does."""
    _checked_payload(root, key, d, st)[2]()
    return True


def _checked_payload(root: str, key: str, d: Path, st: os.stat_result):
    """(record, payload bytes, a callable that remembers the verified files' signature, so that the
    next read in this process skips the sha256) of a sound entry; raises CorruptEntry or OSError."""
    if not stat.S_ISDIR(st.st_mode):
        raise CorruptEntry("the entry is not a directory (symlink or file)")
    try:
        mst = os.lstat(d / META_NAME)
        meta_bytes = read_limited(d / META_NAME, META_LIMIT)
    except FileNotFoundError:
        raise CorruptEntry("meta.json is missing") from None
    except ValueError as exc:
        raise CorruptEntry(str(exc)) from None
    rec = parse_record(meta_bytes, key)
    size, digest = rec["payload"]["size"], rec["payload"]["sha256"]
    p = d / PAYLOAD_NAME
    try:
        pst = os.lstat(p)
    except FileNotFoundError:
        raise CorruptEntry("data.npz is missing") from None
    if not stat.S_ISREG(pst.st_mode):
        raise CorruptEntry("data.npz is not a regular file")
    if pst.st_size != size:
        what = "empty (0 bytes, e.g. lost in a crash)" if pst.st_size == 0 else f"{pst.st_size} bytes"
        raise CorruptEntry(f"data.npz is {what}; meta.json says {size} bytes (truncated or partial write)")
    try:
        data = read_limited(p, size)
    except ValueError:
        raise CorruptEntry("data.npz grew while being read") from None
    if len(data) != size:
        raise CorruptEntry(f"data.npz read {len(data)} bytes, expected {size}")
    sig = (st.st_ino, mst.st_ino, mst.st_size, mst.st_mtime_ns, pst.st_ino, pst.st_size, pst.st_mtime_ns)
    ck = (root, key)
    with _VERIFIED_LOCK:
        cached = _VERIFIED.get(ck) == sig
    if not cached:
        found = hashlib.sha256(data).hexdigest()
        if found != digest:
            raise CorruptEntry(
                f"data.npz sha256 is {found[:16]}…, meta.json says {digest[:16]}… (bit rot or tampering)"
            )

    def remember() -> None:
        if not cached and time.time() - max(mst.st_mtime_ns, pst.st_mtime_ns) / 1e9 > RACY_SECONDS:
            with _VERIFIED_LOCK:
                if len(_VERIFIED) >= _VERIFIED_MAX:
                    _VERIFIED.clear()
                _VERIFIED[ck] = sig

    return rec, data, remember


def scan_keys(objects: Path) -> set[str]:
    """Keys of the entry directories under ``objects/<k0k1>/`` (names only; nothing is read)."""
    keys: set[str] = set()
    try:
        fans = list(os.scandir(objects))
    except FileNotFoundError:
        return keys
    for fan in fans:
        if len(fan.name) != 2 or not fan.is_dir(follow_symlinks=False):
            continue
        try:
            for e in os.scandir(fan.path):
                if is_key(e.name) and e.name[:2] == fan.name:
                    keys.add(e.name)
        except OSError:
            continue
    return keys


def read_rows(objects: Path, keys: set[str]) -> tuple[dict[str, dict], set[str]]:
    """Manifest rows from the meta.json of ``keys`` (payloads not read); and the keys whose
    meta.json is bad (the caller verifies those with a full read, which quarantines them)."""
    rows, bad = {}, set()
    for key in keys:
        d = objects / key[:2] / key
        try:
            rows[key] = row_of(parse_record(read_limited(d / META_NAME, META_LIMIT), key))
        except FileNotFoundError:
            if os.path.lexists(d):
                bad.add(key)
        except (OSError, ValueError, CorruptEntry):
            bad.add(key)
    return rows, bad
