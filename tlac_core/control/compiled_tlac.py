"""The TLAC supervisor stage compiled: its three estimate filters, both running windows, the set-
point law, the long mode and the rate limit in one numba kernel per step over the cases.

Same arithmetic, in the same order, as :class:`~tlac_core.control.tlac.TlacSupervisor` (the
reference and the fallback, ``Setup.compiled_stages = False``), so the outputs are bit-identical;
tests/core/simulation/test_compiled_stages.py cross-checks the two in closed loop.
"""

from __future__ import annotations

import numba
import numpy as np

from tlac_core.control.compiled import _clip, _interp
from tlac_core.control.stage import Signals
from tlac_core.control.tlac import SUPERVISOR_CHANNELS, TlacSupervisor

__all__ = ["CompiledTlacSupervisor"]

_OUT = ("tlac_u_filtered", "tlac_delta_filtered", "tlac_delta_mean", "tlac_delta_std", "tlac_threshold_mean",
        "tlac_threshold_std", "tlac_psp_demand", "power_setpoint", "tlac_active", "tlac_long_mode",
        "pitch_gain_factor")
assert set(_OUT) == set(SUPERVISOR_CHANNELS)


class CompiledTlacSupervisor(TlacSupervisor):
    """Engine stage, drop-in for TlacSupervisor (same inputs, outputs and numbers)."""

    def reset(self, signals: Signals, dt: float) -> None:
        super().reset(signals, dt)  # the filters' coefficients and initial states, the initial outputs
        p, thr = self.p, self.thr
        fl = [self.filters[k] for k in ("est_u_eff", "est_delta_v", "est_delta_h")]
        self._coef = np.array([[f.b0, f.b1, f.b2, f.a1, f.a2] for f in fl])
        self._z = np.ascontiguousarray(np.stack([np.stack([f.z1, f.z2]) for f in fl]))  # (3, 2, n)
        self._win = [np.ascontiguousarray(w.buffer) for w in (self.short, self.long)]
        self._moments = np.ascontiguousarray(np.stack([self.short.mean, self.short.m2, self.long.mean, self.long.m2]))
        self._counters = np.array([self.short.count, self.short.pos, self.long.count, self.long.pos], np.int64)
        self._rate_y = np.array(self.rate.y, float)
        self._long_on = np.array(self.long_on, np.bool_)
        self._tables = tuple(np.asarray(getattr(thr, k), float)
                             for k in ("wind_speeds", "mean", "std", "long_mean", "long_std"))
        uses = p.uses
        self._par = np.array([p.ub_factor, p.ub_mean, p.ub_std, p.p_lim, p.u_lb, p.u_ub, p.long_hysteresis,
                              p.long_pitch_gain, float(np.asarray(self.rate.max_step)),
                              float(p.ub_mode == "factor"), float("mean" in uses), float("std" in uses),
                              float(p.long_buffer)])

    def step(self, signals: Signals) -> None:
        f = np.ascontiguousarray
        out = np.empty((len(_OUT), self._rate_y.size))
        _supervisor_kernel(f(signals["est_u_eff"], dtype=np.float64), f(signals["est_delta_v"], dtype=np.float64),
                           f(signals["est_delta_h"], dtype=np.float64), self._coef, self._z, self._win[0],
                           self._win[1], self._moments, self._counters, self._rate_y, self._long_on, *self._tables,
                           self._par, out)
        for i, name in enumerate(_OUT):
            signals[name] = out[i]


@numba.njit(cache=True, nogil=True)
def _window(x, buf, moments, row, counters, k):
    """RunningWindow.step over all cases: updates buf, moments[row] (mean), moments[row + 1] (m2)
    and counters[k] (count), counters[k + 1] (pos); returns the sample count of the window."""
    length, n = buf.shape
    count, pos = counters[k], counters[k + 1]
    mean, m2 = moments[row], moments[row + 1]
    if count < length:  # growing window: plain Welford
        count += 1
        for c in range(n):
            d = x[c] - mean[c]
            mean[c] = mean[c] + d / count
            m2[c] = m2[c] + d * (x[c] - mean[c])
    else:  # sliding: replace the oldest sample
        for c in range(n):
            old = buf[pos, c]
            new_mean = mean[c] + (x[c] - old) / length
            m2[c] = m2[c] + (x[c] - old) * (x[c] - new_mean + old - mean[c])
            mean[c] = new_mean
        count += 1
    for c in range(n):
        buf[pos, c] = x[c]
    pos = (pos + 1) % length
    if pos == 0:  # once per window: exact (numpy's row-by-row reductions over axis 0)
        for c in range(n):
            s = buf[0, c]
            for i in range(1, length):
                s += buf[i, c]
            mean[c] = s / length
        for c in range(n):
            d = buf[0, c] - mean[c]
            s = d * d
            for i in range(1, length):
                d = buf[i, c] - mean[c]
                s += d * d
            m2[c] = s
    counters[k], counters[k + 1] = count, pos
    return min(count, length)


@numba.njit(cache=True, nogil=True)
def _psp_law(x, threshold, upper, p_lim):
    span = max(upper - threshold, 1e-12)
    frac = _clip((x - threshold) / span, 0.0, 1.0)
    return 1.0 - (1.0 - p_lim) * frac


@numba.njit(cache=True, nogil=True)
def _supervisor_kernel(u_raw, dv_raw, dh_raw, coef, z, short_buf, long_buf, moments, counters, rate_y, long_on,
                       ws, thr_mean, thr_std, thr_long_mean, thr_long_std, par, out):
    ub_factor, ub_mean, ub_std, p_lim, u_lb, u_ub, hyst, long_gain, max_step = (par[0], par[1], par[2], par[3],
                                                                                par[4], par[5], par[6], par[7],
                                                                                par[8])
    factor_mode, use_mean, use_std, long_buffer = par[9] != 0.0, par[10] != 0.0, par[11] != 0.0, par[12] != 0.0
    n = u_raw.size
    u_f = np.empty(n)
    delta = np.empty(n)
    for c in range(n):
        y = np.empty(3)
        for j in range(3):
            x = u_raw[c] if j == 0 else (dv_raw[c] if j == 1 else dh_raw[c])
            y[j] = coef[j, 0] * x + z[j, 0, c]
            z[j, 0, c] = coef[j, 1] * x - coef[j, 3] * y[j] + z[j, 1, c]
            z[j, 1, c] = coef[j, 2] * x - coef[j, 4] * y[j]
        u_f[c] = y[0]
        delta[c] = np.hypot(y[1], y[2])
    n_short = _window(delta, short_buf, moments, 0, counters, 0)
    short_full = counters[0] >= short_buf.shape[0]
    n_long = 1
    long_full = False
    if long_buffer:
        n_long = _window(delta, long_buf, moments, 2, counters, 2)
        long_full = counters[2] >= long_buf.shape[0]
    for c in range(n):
        mean = moments[0, c]
        std = np.sqrt(max(moments[1, c], 0.0) / n_short)
        tm, ts = _interp(u_f[c], ws, thr_mean), _interp(u_f[c], ws, thr_std)
        if factor_mode:
            um, us = ub_factor * tm, ub_factor * ts
        else:
            um, us = max(ub_mean, tm * 1.0001), max(ub_std, ts * 1.0001)
        p = 1.0
        if use_mean:
            p = min(p, _psp_law(mean, tm, um, p_lim))
        if use_std:
            p = min(p, _psp_law(std, ts, us, p_lim))
        in_band = u_f[c] >= u_lb and u_f[c] <= u_ub
        demand = p if (in_band and short_full) else 1.0
        if long_buffer:
            l_mean = moments[2, c]
            l_std = np.sqrt(max(moments[3, c], 0.0) / n_long)
            tlm, tls = _interp(u_f[c], ws, thr_long_mean), _interp(u_f[c], ws, thr_long_std)
            if long_on[c]:
                long_on[c] = not (l_mean < hyst * tlm and l_std < hyst * tls)
            else:
                long_on[c] = long_full and (l_mean > tlm or l_std > tls)
            if long_on[c] and in_band:
                demand = min(demand, p_lim)
        rate_y[c] = rate_y[c] + _clip(demand - rate_y[c], -max_step, max_step)
        psp = rate_y[c]
        out[0, c], out[1, c], out[2, c], out[3, c] = u_f[c], delta[c], mean, std
        out[4, c], out[5, c], out[6, c], out[7, c] = tm, ts, demand, psp
        out[8, c] = 1.0 if psp < 1.0 - 1e-9 else 0.0
        out[9, c] = 1.0 if long_on[c] else 0.0
        out[10, c] = long_gain if long_on[c] else 1.0
