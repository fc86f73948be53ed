"""Where tlac keeps its data on disk.

The results store and the caches (turbulence boxes, steady tables) live under one cache
directory: ``$TLAC_CACHE_DIR`` when set, else the project's ``cached_runs/`` (next to the
``tlac_core`` package in a source checkout), else ``./cached_runs``.
"""

from __future__ import annotations

import os
from pathlib import Path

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
