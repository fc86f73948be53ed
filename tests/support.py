"""Shared test helpers: deterministic inflow fields, a plain RK4 integrator of the model, and
stopping a server with every process it started."""

from __future__ import annotations

import errno
import math
import os

import numpy as np

from tlac_core.config import BoxConfig
from tlac_core.store import Store
from tlac_core.turbine.model import StateLayout, TurbineModel
from tlac_core.wind.field import WindField

#: a coarse box that spans the DTU 10 MW rotor; its content is set by the tests
COARSE_BOX = BoxConfig(nx=512, ny=6, nz=6, dx=20.0, dy=40.0, dz=40.0)  # 10 km: no wrap-around


def uniform_field(wind_speeds, *, step_at=None, step=0.0, shear_exponent=0.0, box=COARSE_BOX) -> WindField:
    """Uniform wind (no turbulence) for each case; optionally a step of ``step`` m/s in u that
    reaches the rotor at time ``step_at`` [s] (a ramp over one box cell)."""
    u = np.atleast_1d(np.asarray(wind_speeds, float))
    n = u.size
    boxes = np.zeros((n, 3, box.nx, box.ny, box.nz), np.float32)
    if step_at is not None:
        for i in range(n):
            x_step = u[i] * step_at
            ix = int(math.ceil(x_step / box.dx))
            boxes[i, 0, ix:] = step
    return WindField(boxes, box, np.arange(n), u, np.ones(n), np.zeros(n), 119.0, shear_exponent)


def rk4_hold(model: TurbineModel, x, inflow, pitch_ref, torque, dt, n_steps, freeze=()):
    """Integrate ``model`` with fixed inflow and commands; derivatives of the state columns in
    ``freeze`` are zeroed (held). Returns the state history (n_steps + 1, n, n_states)."""
    x = np.array(x, float)
    hist = [x.copy()]
    for _ in range(n_steps):
        def f(z):
            d = model.derivatives(z, pitch_ref, torque, inflow).dx
            for c in freeze:
                d[:, c] = 0.0
            return d
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        hist.append(x.copy())
    return np.array(hist)


def uniform_inflow(model: TurbineModel, u, v=0.0, w=0.0):
    n = np.size(u)
    shape = (n, 3, model.n_elements)
    return (np.broadcast_to(np.reshape(u, (n, 1, 1)), shape).copy(), np.full(shape, float(v)),
            np.full(shape, float(w)))


L = StateLayout


def stop_process_tree(proc) -> None:
    """Terminate ``proc`` (a subprocess.Popen) and kill every process it started (background
    jobs, the image renderer)."""
    import subprocess

    import psutil

    try:
        kids = psutil.Process(proc.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        kids = []
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)
    for k in kids:
        try:
            k.kill()
        except psutil.NoSuchProcess:
            pass


def dtuwec_files():
    """The real DTUWEC's files (tlac_core.control.dtuwec.find_dtuwec), or a skip, or a failure
    under TLAC_REQUIRE_DTUWEC=1 (set by test.sh when it installed the extra)."""
    import pytest

    from tlac_core.control import dtuwec

    try:
        return dtuwec.find_dtuwec()
    except dtuwec.DtuwecUnavailable as exc:
        if os.environ.get("TLAC_REQUIRE_DTUWEC") == "1":
            pytest.fail(f"TLAC_REQUIRE_DTUWEC=1 but {exc}")
        pytest.skip(str(exc))


class FullDiskStore(Store):
    """A store whose writes fail as on a full disk (importable by name, so that a pool's worker
    unpickles it too): its entries are checked, then the first write raises ENOSPC."""

    def _commit(self, key, arrays, parts):
        raise self._write_error(key, OSError(errno.ENOSPC, "No space left on device"))
