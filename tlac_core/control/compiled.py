"""The baseline controller stage compiled: its filters, the torque-limit law and both PI loops in
numba kernels, one call per step over the cases.

Same arithmetic, in the same order, as :class:`~tlac_core.control.baseline.BaselineController`
(which stays the reference and the fallback, ``Setup.compiled_stages = False``), so the outputs
are bit-identical; tests/core/simulation/test_compiled_stages.py cross-checks the two.
"""

from __future__ import annotations

import math

import numpy as np

from tlac_core._jit import njit
from tlac_core.control import filters
from tlac_core.control.baseline import (
    BaselineController,
    _kernel_constants,
    _limits_kernel,
    speed_reference,
)
from tlac_core.control.stage import Signals

__all__ = ["CompiledBaselineController"]


class CompiledBaselineController(BaselineController):
    """Engine stage, drop-in for BaselineController (same inputs, outputs and numbers).

    The kernel interface as :class:`~tlac_core.estimation.compiled.CompiledWindEstimator`'s, with
    two more inputs after ``kernel_inputs``: the power set-point and the pitch-gain factor (ones
    when no stage writes them)."""

    kernel_inputs = ("rotor_speed", "hub_wind_speed", "pitch")
    kernel_outputs = ("pitch_reference", "generator_torque_reference", "filtered_rotor_speed", "min_pitch")
    optional_inputs = ("power_setpoint", "pitch_gain_factor")

    def reset(self, signals: Signals, dt: float) -> None:
        p, n = self.p, signals["rotor_speed"].shape[0]
        rev = 2 * math.pi / p.rated_speed
        speed = filters.lowpass2(p.speed_filter_frequency, p.speed_filter_damping, dt, n)
        wind = filters.LowPass1(p.wind_filter_revolutions * rev, dt, n)
        pitch_f = filters.LowPass1(p.pitch_filter_revolutions * rev, dt, n)
        omega, pitch = signals["rotor_speed"], signals["pitch"]
        speed.reset(omega)
        wind.reset(signals["hub_wind_speed"])
        pitch_f.reset(pitch)
        torque0 = np.array(signals["generator_torque_reference"], float)
        min_pitch = self._min_pitch(signals["hub_wind_speed"])
        # state rows: speed biquad z1, z2; wind and pitch low-passes; pitch and torque rate limiters;
        # pitch and torque integrators; the full-load latch (0/1)
        full = np.asarray(pitch >= min_pitch + p.full_load_pitch_band)
        state = np.ascontiguousarray(np.stack([speed.z1, speed.z2, wind.y, pitch_f.y, np.array(pitch, float), torque0,
                                               np.array(pitch, float), torque0.copy(), full.astype(float)]))
        par = np.array([speed.b0, speed.b1, speed.b2, speed.a1, speed.a2, wind.alpha, pitch_f.alpha, dt,
                        float(np.asarray(p.max_pitch_rate, float) * dt),
                        float(np.asarray(p.max_torque_rate, float) * dt), p.min_speed, p.torque_ki,
                        p.torque_kp, p.pitch_ki, p.pitch_kp, p.gain_kk1, p.gain_kk2, p.max_pitch,
                        float(self.strategy != "torque")])
        self.kernel_args = (state, par, _kernel_constants(p, self.efficiency), np.asarray(p.min_pitch_wind, float),
                            np.asarray(p.min_pitch, float), np.empty((5, n)), np.empty((2, n), np.bool_))
        self.kernel_out = np.empty((4, n))
        #: the arrays a step carries to the next (scratch too), the case axis last (a warm start restores them)
        self.kernel_state = (state, *self.kernel_args[-2:], self.kernel_out)
        self._ones = np.ones(n)
        self._write(signals, pitch, torque0, omega, min_pitch)

    def step(self, signals: Signals) -> None:
        f = np.ascontiguousarray
        inputs = [f(signals[k], dtype=np.float64) for k in self.kernel_inputs]
        inputs += [f(signals[k], dtype=np.float64) if k in signals else self._ones for k in self.optional_inputs]
        out = self.kernel_out
        _baseline_kernel(*inputs, *self.kernel_args, out)
        self._write(signals, out[0].copy(), out[1].copy(), out[2].copy(), out[3].copy())


@njit(cache=True, nogil=True)
def _interp(x, xp, fp):
    """np.interp for one point (numpy's formula: held beyond the ends, slope x offset + left)."""
    n = xp.size
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo])
    return slope * (x - xp[lo]) + fp[lo]


@njit(cache=True, nogil=True)
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, nogil=True)
def _baseline_kernel(omega_raw, hub_wind, pitch, p_sp, gain, st, par, consts, mp_wind, mp, work, latch, out):
    b0, b1, b2, a1, a2, alpha_w, alpha_p, dt = par[0], par[1], par[2], par[3], par[4], par[5], par[6], par[7]
    dp_max, dq_max, w_min, tki, tkp, pki, pkp, kk1, kk2, max_pitch = (par[8], par[9], par[10], par[11], par[12],
                                                                      par[13], par[14], par[15], par[16], par[17])
    speed_law, rated_speed = par[18] != 0.0, consts[3]
    n = omega_raw.size
    omega, min_pitch, lower, upper, rated = work[0], work[1], work[2], work[3], work[4]
    for c in range(n):
        rated[c] = speed_reference(p_sp[c], rated_speed, w_min) if speed_law else rated_speed
        x = omega_raw[c]
        y = b0 * x + st[0, c]
        st[0, c] = b1 * x - a1 * y + st[1, c]
        st[1, c] = b2 * x - a2 * y
        omega[c] = y
        st[2, c] = st[2, c] + alpha_w * (hub_wind[c] - st[2, c])
        min_pitch[c] = _interp(st[2, c], mp_wind, mp)
        latch[0, c] = st[8, c] != 0.0
    switch = np.empty(n)
    _limits_kernel(omega, pitch, min_pitch, latch[0], p_sp, rated, consts, lower, upper, switch, latch[1])
    for c in range(n):
        st[8, c] = 1.0 if latch[1, c] else 0.0
        w, ref = omega[c], rated[c]
        err_q = w - (w_min if w < 0.5 * (w_min + ref) else ref)
        st[7, c] = _clip(st[7, c] + tki * err_q * dt, lower[c], upper[c])
        demand_q = _clip(st[7, c] + tkp * err_q, lower[c], upper[c])
        st[5, c] = st[5, c] + _clip(demand_q - st[5, c], -dq_max, dq_max)
        st[3, c] = st[3, c] + alpha_p * (pitch[c] - st[3, c])
        theta = st[3, c]
        schedule = gain[c] / (1.0 + theta / kk1 + theta * theta / kk2)
        err_p = w - ref
        st[6, c] = _clip(st[6, c] + pki * schedule * err_p * dt, min_pitch[c], max_pitch)
        demand_p = _clip(st[6, c] + pkp * schedule * err_p, min_pitch[c], max_pitch)
        st[4, c] = st[4, c] + _clip(demand_p - st[4, c], -dp_max, dp_max)
        out[0, c], out[1, c], out[2, c], out[3, c] = st[4, c], st[5, c], w, min_pitch[c]
