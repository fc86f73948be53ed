"""Where tlac keeps its data on disk.

The results store and the caches (turbulence boxes, steady tables) live under one cache
directory: ``$TLAC_CACHE_DIR`` when set, else the project's ``cached_runs/`` (next to the
``tlac_core`` package in a source checkout), else ``./cached_runs``.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

_PROJECT_ROOT = Path(__file__).resolve().parents[1]


def default_cache_dir() -> Path:
    """The cache directory used when none is given (see module docstring)."""
    env = os.environ.get("TLAC_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    if (_PROJECT_ROOT / "pyproject.toml").exists():
        return _PROJECT_ROOT / "cached_runs"
    return Path.cwd() / "cached_runs"


def resolve_cache_dir(cache_dir: str | os.PathLike | None) -> Path:
    """``cache_dir`` as a Path, or the default."""
    return Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()


def wind_dir(cache_dir: Path) -> Path:
    """Turbulence-box cache (not committed; rebuilt on demand)."""
    return cache_dir / "wind"


def tables_dir(cache_dir: Path) -> Path:
    """Steady-state and aerodynamic-coefficient table cache (not committed)."""
    return cache_dir / "tables"


def least_recent(directory: Path, pattern: str, keep: int) -> list[Path]:
    """The files of ``directory`` matching ``pattern`` past the ``keep`` most recently modified
    (a cache's use touches its file), to remove; none when the directory cannot be read."""
    try:
        files = sorted(directory.glob(pattern), key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return []
    return files[keep:]


def release_written(fd: int) -> None:
    """Let the kernel drop the pages of a file just written and fsynced from its page cache
    (``POSIX_FADV_DONTNEED``; nothing where the OS lacks it). A written result or cache file is
    read later, if at all, and on a virtual machine whose memory the host backs on first touch
    (this project's), filling the cache with fresh pages was most of a write's CPU: 23 ms for a
    run's 2.2 MB payload, 0.9 ms with the released pages reused (``tests/bench/run.py store``)."""
    with contextlib.suppress(AttributeError, OSError):
        os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)


def write_atomically(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Write a cache file: ``write(fh)`` into a temporary file in the same directory, flush,
    fsync, rename over ``path``, fsync the directory. A killed writer leaves no partial file;
    concurrent writers of the same content are harmless (the last rename wins)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=path.suffix, dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
            release_written(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError):  # make the rename durable where the OS allows it
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
