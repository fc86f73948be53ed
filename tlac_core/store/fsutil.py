"""Small durable-filesystem helpers: write+fsync, directory fsync, atomic replace, cleanup."""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

from tlac_core.paths import release_written

__all__ = ["write_file", "append_line", "fsync_dir", "atomic_write", "remove_tree", "read_limited", "FILE_MODE"]

FILE_MODE = 0o600
DIR_MODE = 0o700
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def write_file(path: Path, data: bytes) -> None:
    """Create ``path`` (must not exist), write ``data``, flush and fsync it."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW, FILE_MODE)
    try:
        _write_all(fd, data)
        os.fsync(fd)
        release_written(fd)
    finally:
        os.close(fd)


def append_line(path: Path, line: bytes) -> int:
    """Append ``line`` and a newline to ``path`` (created if missing) and fsync it; a last line
    cut short by a kill is ended first, so ``line`` starts a line of its own. Returns the file's
    size after it."""
    fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT | _NOFOLLOW, FILE_MODE)
    try:
        end = os.fstat(fd).st_size
        torn = end > 0 and os.pread(fd, 1, end - 1) != b"\n"
        _write_all(fd, (b"\n" if torn else b"") + line + b"\n")
        os.fsync(fd)
        return os.fstat(fd).st_size
    finally:
        os.close(fd)


def fsync_dir(path: Path) -> None:
    """fsync a directory so that renames and creations inside it are durable."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write(path: Path, data: bytes, tmp_dir: Path, tag: str) -> None:
    """Write ``data`` to ``path`` atomically: a temp file in ``tmp_dir`` (same filesystem),
    fsync, ``os.replace``, fsync the parent. Readers see the old or the new file, never a mix."""
    tmp = tmp_dir / f"{tag}-{os.getpid()}-{os.urandom(6).hex()}"
    try:
        write_file(tmp, data)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    fsync_dir(path.parent)


def remove_tree(path: Path) -> None:
    """Remove a file or directory tree, ignoring errors (best-effort cleanup)."""
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            os.unlink(path)


def read_limited(path: Path, limit: int) -> bytes:
    """Read a regular file without following a final symlink; refuse more than ``limit`` bytes."""
    fd = os.open(path, os.O_RDONLY | _NOFOLLOW)
    try:
        # the whole file (and a byte more, so that one that grew shows) in one read: a single chunk
        # is returned as it is, where several are joined, a copy (a payload is a megabyte or two)
        want = os.fstat(fd).st_size + 1
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(max(want - total, 1 << 16), limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise ValueError(f"{path.name} is larger than {limit} bytes")
        return b"".join(chunks)
    finally:
        os.close(fd)
