"""Helpers shared by the results-store tests and their child processes (small arrays)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from tlac_core.store import Store

ROOT = Path(__file__).resolve().parents[3]
CHILD = Path(__file__).with_name("_store_child.py")


def arrays_for(key: str, n: int = 200) -> dict[str, np.ndarray]:
    """Deterministic arrays derived from a key (what a 'simulation' of that key returns)."""
    rng = np.random.default_rng(int(key[:12], 16))
    return {
        "t": np.arange(n) * 0.1,
        "omega": rng.standard_normal(n).astype(np.float32),
        "loads": rng.standard_normal((n, 3)),
        "derate": rng.integers(0, 2, n).astype(bool),
    }


def spec_for(i: int) -> dict:
    return {"case": {"model": "NTM", "wind_speed": 4.0 + i * 0.5, "seed": i}, "model_version": "test/1"}


def assert_intact(store: Store, keys: list[str]) -> None:
    for k in keys:
        e = store.get(k)
        assert e is not None, f"entry {k[:12]} lost"
        for name, a in arrays_for(k).items():
            assert np.array_equal(e[name], a) and e[name].dtype == a.dtype


def tree(path: Path) -> dict[str, tuple]:
    """Every path under ``path`` with (size, mtime_ns, mode): to prove nothing was written."""
    out = {}
    for p in sorted(path.rglob("*")):
        st = p.lstat()
        out[str(p.relative_to(path))] = (st.st_size, st.st_mtime_ns, st.st_mode)
    return out


def spawn(*args: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, str(CHILD), *args], env=env, cwd=str(ROOT),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(path: Path, proc: subprocess.Popen | None = None, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"child exited early ({proc.returncode}): {proc.stderr.read()}")
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {path}")
        time.sleep(0.005)
