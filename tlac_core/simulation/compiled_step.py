"""The plant's part of a time step as one compiled call: Runge-Kutta, wind samples, measurement.

:func:`tlac_core.simulation.engine.simulate` runs, per step, the stages (Python objects behind
the :class:`~tlac_core.control.stage.Stage` protocol) and then the plant: two element-position
evaluations and wind samples and two (rk3) or three (rk4) derivative evaluations, or one and one
(heun), the Runge-Kutta update, the servo limits and the next step's measurement (a derivative evaluation, the load
channels and the hub wind).
Driven from numpy, those cost about 0.25 ms of array overhead per step on top of the kernels;
here they are one call to :func:`_advance`, which calls the same kernels
(:mod:`tlac_core.turbine.model`, :mod:`tlac_core.wind.field`) with the same arguments in the same
order, and does the state arithmetic element by element in the order numpy does it, so the
result is bit-identical to the numpy path (tests/core/simulation/test_compiled_step.py).

The kernels called here live in other files: the numba cache of this module is kept valid by
:mod:`tlac_core._numba_cache`, which keys the whole cache on the sources of every compiled module.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from tlac_core._jit import njit
from tlac_core.turbine import model as _model
from tlac_core.turbine.model import TurbineModel
from tlac_core.wind import field as _field
from tlac_core.wind.field import WindField

__all__ = ["CompiledPlant"]

_jit = njit(cache=True, nogil=True, error_model="numpy")
_positions = _model._positions_kernel
_derivatives = _model._derivative_kernel
_channels = _model._channels_kernel
_servo = _model._pitch_servo
_sample = _field._sample_kernel


@_jit
def _sample_at(x, t, pos, fa, out):
    """Element positions of states ``x`` into ``pos`` (3, n, 3, n_el), then the wind there at
    time ``t`` [s] (n,) into ``out`` (3, n, 3 n_el)."""
    n = x.shape[0]
    _positions(x, fa.geo, fa.par, pos)
    p = pos.shape[2] * pos.shape[3]
    _sample(fa.box_address, fa.box_shape, fa.box_index, t, pos[0].reshape((n, p)), pos[1].reshape((n, p)),
            pos[2].reshape((n, p)), fa.speed, fa.sigma, fa.cos_t, fa.sin_t, fa.dx, fa.dy, fa.dz, fa.inv_zh, fa.det,
            fa.profile, fa.profile_row, out)


@_jit
def _measure(x, pitch_ref, torque, inflow, t, fa, buf, k1, channels, hub):
    """The measurement at states ``x``: the state rate into ``k1``, the load channels into
    ``channels`` (rows in TurbineModel.channel_names order) and the free hub wind into ``hub``."""
    n = x.shape[0]
    n_el = fa.geo.shape[1]
    _derivatives(x, pitch_ref, torque, inflow[0].reshape((n, 3, n_el)), inflow[1].reshape((n, 3, n_el)),
                 inflow[2].reshape((n, 3, n_el)), fa.geo, fa.cl, fa.cd, fa.par, k1, buf.sums, buf.acc_f,
                 buf.case, buf.no_elem)
    for c in range(n):
        for j in range(5):
            buf.cases[c, j] = buf.case[c, j]
        buf.cases[c, 5] = torque[c]
        buf.cases[c, 6] = pitch_ref[c]
        buf.cases[c, 7] = buf.case[c, 5]
    _channels(x, buf.sums, buf.acc_f, buf.cases, fa.load_par, channels)
    _sample(fa.box_address, fa.box_shape, fa.box_index, t, buf.zeros, buf.zeros, buf.zeros, fa.speed, fa.sigma,
            fa.cos_t, fa.sin_t, fa.dx, fa.dy, fa.dz, fa.inv_zh, fa.det, fa.profile, fa.profile_row, buf.hub)
    for c in range(n):
        hub[c] = buf.hub[0, c, 0]


@_jit
def _advance(x, torque, pitch_ref, torque_ref, k1, order, t, dt, t_next, lag_half, lag_end, limits, fa, buf,
             measure_next, channels, hub):
    """One Runge-Kutta step of states ``x`` (n, n_states) and generator torque ``torque`` (n,),
    both updated in place, from the rate ``k1`` of the step-start measurement (its pitch-rate
    column recomputed for the new ``pitch_ref``): by ``order``, Heun's trapezoidal rule (2: the end
    stage at the Euler step, one wind sample), Kutta's third order (3: no second half-step stage)
    or the classical RK4 (4); with ``measure_next`` the measurement at the new states
    follows at time ``t_next`` (the end sample's wind, as the engine's numpy path does; the hub
    wind at ``t_next``, which is (k + 1) dt there, not t + dt). Returns False when a mechanical
    state is not finite (the measurement is then skipped)."""
    n, m = x.shape
    h, hd, d6 = 0.5 * dt, dt, dt / 6.0
    for c in range(n):
        k1[c, 11] = _servo(x[c, 10], x[c, 11], pitch_ref[c], fa.par)
        buf.q_half[c] = torque_ref[c] + (torque[c] - torque_ref[c]) * lag_half
        buf.q_end[c] = torque_ref[c] + (torque[c] - torque_ref[c]) * lag_end
    n_el = fa.geo.shape[1]
    if order == 2:  # Heun: the end stage at the Euler step, no half-step stage
        for c in range(n):
            for i in range(m):
                buf.x2[c, i] = x[c, i] + hd * k1[c, i]
    else:
        for c in range(n):
            for i in range(m):
                buf.x2[c, i] = x[c, i] + h * k1[c, i]
        buf.t_half[:] = t + h
        _sample_at(buf.x2, buf.t_half, buf.pos, fa, buf.inflow_half)
        ih = buf.inflow_half
        u_h, v_h, w_h = ih[0].reshape((n, 3, n_el)), ih[1].reshape((n, 3, n_el)), ih[2].reshape((n, 3, n_el))
        _derivatives(buf.x2, pitch_ref, buf.q_half, u_h, v_h, w_h, fa.geo, fa.cl, fa.cd, fa.par, buf.k2, buf.sums,
                     buf.acc_f, buf.case, buf.no_elem)
        if order == 3:  # Kutta's third order: the end stage at x + dt (2 k2 - k1)
            for c in range(n):
                for i in range(m):
                    buf.x2[c, i] = x[c, i] + hd * (2.0 * buf.k2[c, i] - k1[c, i])
        else:
            for c in range(n):
                for i in range(m):
                    buf.x2[c, i] = x[c, i] + h * buf.k2[c, i]
            _derivatives(buf.x2, pitch_ref, buf.q_half, u_h, v_h, w_h, fa.geo, fa.cl, fa.cd, fa.par, buf.k3,
                         buf.sums, buf.acc_f, buf.case, buf.no_elem)
            for c in range(n):
                for i in range(m):
                    buf.x2[c, i] = x[c, i] + hd * buf.k3[c, i]
    buf.t_end[:] = t + dt
    _sample_at(buf.x2, buf.t_end, buf.pos, fa, buf.inflow_end)
    ie = buf.inflow_end
    _derivatives(buf.x2, pitch_ref, buf.q_end, ie[0].reshape((n, 3, n_el)), ie[1].reshape((n, 3, n_el)),
                 ie[2].reshape((n, 3, n_el)), fa.geo, fa.cl, fa.cd, fa.par, buf.k4, buf.sums, buf.acc_f, buf.case,
                 buf.no_elem)
    finite = True
    for c in range(n):
        for i in range(m):
            if order == 2:
                x[c, i] = x[c, i] + h * (k1[c, i] + buf.k4[c, i])
            elif order == 3:
                x[c, i] = x[c, i] + d6 * (k1[c, i] + 4.0 * buf.k2[c, i] + buf.k4[c, i])
            else:
                x[c, i] = x[c, i] + d6 * (k1[c, i] + 2.0 * (buf.k2[c, i] + buf.k3[c, i]) + buf.k4[c, i])
        # the servo's hard limits (TurbineModel.enforce_limits, same order of operations)
        pitch = x[c, 10]
        rate = min(max(x[c, 11], -limits[2]), limits[2])
        x[c, 10] = min(max(pitch, limits[0]), limits[1])
        if (pitch < limits[0] and rate < 0.0) or (pitch > limits[1] and rate > 0.0):
            rate = 0.0
        x[c, 11] = rate
        torque[c] = buf.q_end[c]
        for i in range(12):
            if not math.isfinite(x[c, i]):
                finite = False
    if finite and measure_next:
        buf.t_meas[:] = t_next
        _measure(x, pitch_ref, torque, buf.inflow_end, buf.t_meas, fa, buf, k1, channels, hub)
    return finite


#: the kernels' fixed arguments of a batch (a named tuple: numba caches functions taking tuples)
_Fixed = namedtuple("_Fixed", "geo cl cd par load_par box_address box_shape box_index speed sigma cos_t sin_t dx dy "
                               "dz inv_zh det profile profile_row")
#: the scratch arrays of a step
_Scratch = namedtuple("_Scratch", "sums acc_f case cases no_elem zeros hub q_half q_end x2 k2 k3 k4 t_half t_end "
                                  "t_meas pos inflow_half inflow_end")


class CompiledPlant:
    """The plant side of :func:`~tlac_core.simulation.engine.simulate` for one batch: the
    arguments of the model's and the field's kernels, and the scratch arrays of a step."""

    def __init__(self, model: TurbineModel, field: WindField, order: int):
        n, n_el, m = field.n_cases, model.n_elements, model.layout.size
        b = field.box
        self.fixed = _Fixed(
            model._geo, np.ascontiguousarray(model.el.cl_table), np.ascontiguousarray(model.el.cd_table),
            model._par, model._load_par, field._box_address, field._box_shape, field.box_index, field.wind_speed,
            field.sigma_u, field._cos, field._sin, field.dx, float(b.dy), float(b.dz), float(field._inv_zh),
            field.deterministic, field._profile, field._profile_row)
        self.buf = _scratch(n, n_el, m)
        self.order = order  #: SimulationConfig.order: 2 Heun, 3 Kutta's third order, 4 the classical RK4
        ps = model.turbine.pitch_servo
        self.limits = np.array([ps.min_angle, ps.max_angle, ps.max_rate], dtype=float)
        self.n_channels = len(model.channel_names)

    def compact(self, cases: np.ndarray) -> tuple:
        """(fixed arguments, scratch arrays) of the sub-batch ``cases`` (indices), in that order."""
        f = self.fixed
        fixed = f._replace(**{name: np.ascontiguousarray(getattr(f, name)[cases]) for name in _PER_CASE})
        return fixed, _scratch(len(cases), f.geo.shape[1], self.buf.x2.shape[1])

    def measure(self, t: float, x: np.ndarray, pitch_ref: np.ndarray, torque: np.ndarray):
        """(state rate, channels (n_channels, n), hub wind (n,)) at states ``x`` and time ``t`` [s],
        with a fresh wind sample."""
        n = x.shape[0]
        tt = np.full(n, float(t))
        inflow = np.empty_like(self.buf.inflow_end)
        _sample_at(x, tt, self.buf.pos, self.fixed, inflow)
        k1, channels, hub = np.empty_like(x), np.empty((self.n_channels, n)), np.empty(n)
        _measure(x, _f64(pitch_ref), _f64(torque), inflow, tt, self.fixed, self.buf, k1, channels, hub)
        return k1, channels, hub

    def advance(self, x, torque, pitch_ref, torque_ref, k1, t: float, dt: float, t_next: float, lag_half: float,
                lag_end: float, measure_next: bool):
        """See :func:`_advance` (``x``, ``torque`` and ``k1`` are updated in place); returns
        (finite, the next measurement's channels (n_channels, n), its hub wind (n,))."""
        n = x.shape[0]
        channels, hub = np.empty((self.n_channels, n)), np.empty(n)
        ok = _advance(x, torque, _f64(pitch_ref), _f64(torque_ref), k1, self.order, float(t), float(dt), float(t_next),
                      float(lag_half), float(lag_end), self.limits, self.fixed, self.buf, bool(measure_next), channels,
                      hub)
        return ok, channels, hub


#: the fields of _Fixed that hold one value (or row) per case
_PER_CASE = ("box_index", "speed", "sigma", "cos_t", "sin_t", "dx", "det", "profile_row")


def _scratch(n: int, n_el: int, m: int) -> _Scratch:
    """The scratch arrays of a step of ``n`` cases (``n_el`` elements a blade, ``m`` states)."""
    return _Scratch(
        np.empty((n, 3, 6)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 8)), np.empty((0, 0, 0, 0)),
        np.zeros((n, 1)), np.empty((3, n, 1)), np.empty(n), np.empty(n), np.empty((n, m)), np.empty((n, m)),
        np.empty((n, m)), np.empty((n, m)), np.empty(n), np.empty(n), np.empty(n), np.empty((3, n, 3, n_el)),
        np.empty((3, n, 3 * n_el)), np.empty((3, n, 3 * n_el)))


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)
