"""numba's on-disk cache, keyed on the sources of every compiled module of tlac_core.

numba invalidates a cached function only when its own file changes. A kernel that calls kernels
of other files (the compiled step calls the model's and the field's; the model's kernel calls
the aerodynamics of aero.py) would keep stale machine code after those change. So the cache
lives in a directory named by a digest of every tlac_core module that uses numba: a change to
any of them starts a fresh cache (and the others are removed). It must be set before the first
cached dispatcher is made, which is why :func:`tlac_core._jit.activate` calls it before it
builds the kernels.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


@functools.cache  # read once per process (the numba cache and the operating-curve cache key use it)
def sources_digest(package: Path = _PACKAGE) -> str:
    """SHA-256 (16 hex digits) of the path and text of every module of ``package`` that uses numba."""
    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        data = path.read_bytes()
        if b"numba" in data or b"jit" in data:
            h.update(path.relative_to(package).as_posix().encode() + b"\0" + data + b"\0")
    return h.hexdigest()[:16]


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def configure() -> Path | None:
    """Point numba's cache at ``tlac_core/__pycache__/numba-<digest>`` (or, when the package is
    not writable, ``$XDG_CACHE_HOME/tlac/numba-<digest>``); returns the directory, or None when
    neither is writable (numba then compiles in memory). A ``NUMBA_CACHE_DIR`` set by the user
    is respected as the parent directory."""
    import numba

    name = f"numba-{sources_digest()}"
    user = os.environ.get("NUMBA_CACHE_DIR")
    xdg = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "tlac"
    parents = [Path(user)] if user else [_PACKAGE / "__pycache__", xdg]
    for parent in parents:
        target = parent / name
        fresh = not target.exists()
        if _writable(target):
            if fresh:  # the caches of earlier sources can never be used again
                for old in parent.glob("numba-*"):
                    if old != target:
                        shutil.rmtree(old, ignore_errors=True)
            numba.config.CACHE_DIR = str(target)
            return target
    return None
