"""The wind-condition estimator stage compiled: one numba kernel per step over the cases.

The same arithmetic as :class:`~tlac_core.estimation.estimator.WindEstimator` (thrust balance,
Coleman transform, calibration, torque balance, and its two filters), in the same order of
operations, so the outputs agree with the Python stage to the last bit or within a few units in
the last place (the transcendental functions of numpy and of LLVM may round differently). The
Python stage stays the reference and the fallback (``Setup.compiled_stages = False``);
tests/core/simulation/test_compiled_stages.py cross-checks the two in closed loop.
"""

from __future__ import annotations

import numpy as np

from tlac_core._jit import njit
from tlac_core.control import filters
from tlac_core.control.compiled import _interp
from tlac_core.control.stage import Signals
from tlac_core.estimation.calibration import EstimatorConfig
from tlac_core.estimation.estimator import ESTIMATE_CHANNELS
from tlac_core.estimation.tables import EstimatorTables

__all__ = ["CompiledWindEstimator"]

_MIN_OMEGA = 0.05  # rad/s, as blade_wind and torque_balance
_OFFSETS = (0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0)
_OUT = tuple(ESTIMATE_CHANNELS)


class CompiledWindEstimator:
    """Engine stage, drop-in for WindEstimator (same inputs, outputs and numbers).

    After :meth:`reset`, ``kernel_args`` are the kernel's states and constants: a step is
    ``_estimator_kernel(*inputs, *kernel_args, kernel_out)`` with the signals ``kernel_inputs``,
    writing ``kernel_outputs`` (the compiled time loop calls it so, tlac_core/simulation/compiled_loop.py)."""

    outputs = ESTIMATE_CHANNELS
    kernel_inputs = ("blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3", "pitch", "rotor_speed",
                     "azimuth", "generator_torque")
    kernel_outputs = _OUT

    def __init__(self, tables: EstimatorTables, config: EstimatorConfig):
        self.tables, self.config = tables, config

    def _pack(self) -> None:
        """The tables and the calibration as flat arrays for the kernel (at reset: once per batch)."""
        t, c = self.tables, self.config
        self._tabs = (np.ascontiguousarray(t.thrust.tsr, dtype=np.float64),
                      np.ascontiguousarray(t.torque.tsr, dtype=np.float64),
                      np.array([t.thrust.pitch0, t.thrust.dpitch, t.thrust.g0, t.thrust.dg,
                                t.torque.pitch0, t.torque.dpitch, t.torque.g0, t.torque.dg]),
                      np.asarray(t.r_eq_wind, float), np.asarray(t.r_eq, float))
        n_ws = len(c.wind_speeds)
        self._cal = (np.asarray(c.wind_speeds, float), np.asarray(c.offset_u_eff, float),
                     np.asarray(c.offset_delta_v, float), np.asarray(c.offset_delta_h, float),
                     np.asarray(c.shear_gain, float) if c.shear_gain else np.ones(n_ws),
                     np.asarray(c.shear_phase, float) if c.shear_phase else np.zeros(n_ws))
        self._flags = np.array([c.calibrate, bool(c.shear_gain), bool(c.shear_phase)], dtype=np.bool_)

    def reset(self, signals: Signals, dt: float) -> None:
        n = signals["rotor_speed"].shape[0]
        t = self.tables
        self._pack()
        wind = filters.LowPass1(self.config.wind_filter_time, dt, n)
        wind.reset(signals["hub_wind_speed"])
        speed = filters.lowpass2(self.config.acceleration_filter_frequency, 0.7, dt, n)
        speed.reset(signals["rotor_speed"])
        self._state = np.ascontiguousarray(np.stack([wind.y, speed.z1, speed.z2,
                                                     np.array(signals["rotor_speed"], float)]))
        self._par = np.array([wind.alpha, speed.b0, speed.b1, speed.b2, speed.a1, speed.a2, dt, t.tip_radius,
                              t.hub_radius, t.rho, t.area, float(t.n_blades), t.inertia, t.gearbox_ratio,
                              t.tip_radius**3])
        self.kernel_args = (self._state, self._par, *self._tabs, *self._cal, self._flags)
        self.kernel_out = np.empty((len(_OUT), n))
        #: the arrays a step carries to the next, the case axis last (a warm start restores them)
        self.kernel_state = (self._state, self.kernel_out)
        self.step(signals)

    def step(self, signals: Signals) -> None:
        _estimator_kernel(*(np.ascontiguousarray(signals[k], dtype=np.float64) for k in self.kernel_inputs),
                          *self.kernel_args, self.kernel_out)
        out = self.kernel_out.copy()  # the engine keeps references to written arrays
        for i, name in enumerate(_OUT):
            signals[name] = out[i]


@njit(cache=True, nogil=True)
def _bilinear1(table, fi, fj):
    """tables._bilinear for one point."""
    ni, nj = table.shape
    x = min(max(fi, 0.0), ni - 1.000001)
    y = min(max(fj, 0.0), nj - 1.000001)
    i, j = int(x), int(y)
    a, b = x - i, y - j
    return ((1 - a) * ((1 - b) * table[i, j] + b * table[i, j + 1])
            + a * ((1 - b) * table[i + 1, j] + b * table[i + 1, j + 1]))


@njit(cache=True, nogil=True)
def _estimator_kernel(m1, m2, m3, pitch, omega, azimuth, q_gen, state, par, thrust, torque, meta, r_eq_wind, r_eq,
                      cal_ws, off_u, off_v, off_h, gain, phase, flags, out):
    alpha, b0, b1, b2, a1, a2, dt = par[0], par[1], par[2], par[3], par[4], par[5], par[6]
    big_r, hub_r, rho, area = par[7], par[8], par[9], par[10]
    nb, inertia, ratio, r3 = par[11], par[12], par[13], par[14]
    calibrate, has_gain, has_phase = flags[0], flags[1], flags[2]
    ub = np.empty(3)
    for c in range(m1.size):
        u_f = state[0, c]
        req = _interp(u_f, r_eq_wind, r_eq)
        om = max(omega[c], _MIN_OMEGA)
        tip = om * big_r
        den = rho * area * req * tip * tip
        fi = (pitch[c] - meta[0]) / meta[1]
        for i in range(3):
            m = m1[c] if i == 0 else (m2[c] if i == 1 else m3[c])
            g = (2.0 * nb) * m / den
            ub[i] = tip / _bilinear1(thrust, fi, (g - meta[2]) / meta[3])
        # Coleman transform at the radius from the rotor centre
        scale = 2.0 / (3.0 * (req + hub_r))
        u = (ub[0] + ub[1] + ub[2]) / 3.0
        cs = 0.0
        sn = 0.0
        for i in range(3):
            psi = azimuth[c] + _OFFSETS[i]
            cs += np.cos(psi) * ub[i]
            sn += np.sin(psi) * ub[i]
        dv = scale * cs
        dh = -scale * sn
        state[0, c] = u_f + alpha * (u - u_f)  # LowPass1 of the raw U_eff
        x = omega[c]  # the biquad of the rotor speed (direct form II transposed)
        omega_f = b0 * x + state[1, c]
        state[1, c] = b1 * x - a1 * omega_f + state[2, c]
        state[2, c] = b2 * x - a2 * omega_f
        omega_dot = (omega_f - state[3, c]) / dt
        state[3, c] = omega_f
        # calibration at the filtered U_eff of the previous step
        if calibrate:
            o_u = _interp(u_f, cal_ws, off_u)
            o_v = _interp(u_f, cal_ws, off_v)
            o_h = _interp(u_f, cal_ws, off_h)
            gg = _interp(u_f, cal_ws, gain) if has_gain else 1.0
            ph = _interp(u_f, cal_ws, phase) if has_phase else 0.0
            ca, cb = gg * np.cos(ph), gg * np.sin(ph)
            v, h = dv - o_v, dh - o_h
            out[0, c], out[1, c], out[2, c] = u - o_u, ca * v - cb * h, cb * v + ca * h
        else:
            out[0, c], out[1, c], out[2, c] = u - 0.0, dv - 0.0, dh - 0.0
        out[3, c], out[4, c], out[5, c] = u, dv, dh
        # torque balance
        omt = max(omega_f, _MIN_OMEGA)
        q_aero = inertia * omega_dot + ratio * q_gen[c]
        gq = 2.0 * q_aero / (rho * area * r3 * omt * omt)
        out[6, c] = omt * big_r / _bilinear1(torque, (pitch[c] - meta[4]) / meta[5], (gq - meta[6]) / meta[7])
        out[7, c], out[8, c], out[9, c] = ub[0], ub[1], ub[2]
