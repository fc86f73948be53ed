"""The TLAC supervisor stage compiled: its three estimate filters, both running windows, the set-
point law, the long mode and the rate limit in one numba kernel per step over the cases.

Same arithmetic, in the same order, as :class:`~tlac_core.control.tlac.TlacSupervisor` (the
reference and the fallback, ``Setup.compiled_stages = False``), so the outputs are bit-identical;
parameters, thresholds, cut-off and buffer lengths are per case as there (a batch may mix sets);
tests/core/simulation/test_compiled_stages.py cross-checks the two in closed loop.
"""

from __future__ import annotations

import numpy as np

from tlac_core._jit import njit
from tlac_core.control.compiled import _clip, _interp
from tlac_core.control.stage import Signals
from tlac_core.control.tlac import SUPERVISOR_CHANNELS, TlacSupervisor

__all__ = ["CompiledTlacSupervisor"]

_OUT = ("tlac_u_filtered", "tlac_delta_filtered", "tlac_delta_mean", "tlac_delta_std", "tlac_threshold_mean",
        "tlac_threshold_std", "tlac_psp_demand", "power_setpoint", "tlac_active", "tlac_long_mode",
        "pitch_gain_factor")
assert set(_OUT) == set(SUPERVISOR_CHANNELS)


class CompiledTlacSupervisor(TlacSupervisor):
    """Engine stage, drop-in for TlacSupervisor (same inputs, outputs and numbers; per-case
    parameters as there). The kernel interface as
    :class:`~tlac_core.estimation.compiled.CompiledWindEstimator`'s."""

    kernel_inputs = ("est_u_eff", "est_delta_v", "est_delta_h")
    kernel_outputs = _OUT

    def reset(self, signals: Signals, dt: float) -> None:
        super().reset(signals, dt)  # the per-case parameters, filter coefficients and states, initial outputs
        cp, n = self.cp, signals["est_u_eff"].shape[0]
        fl = [self.filters[k] for k in ("est_u_eff", "est_delta_v", "est_delta_h")]
        self._coef = np.ascontiguousarray(np.stack([np.broadcast_to(getattr(fl[0], k), (n,))
                                                    for k in ("b0", "b1", "b2", "a1", "a2")], axis=1))  # (n, 5)
        self._z = np.ascontiguousarray(np.stack([np.stack([f.z1, f.z2]) for f in fl]))  # (3, 2, n)
        self._win = [np.ascontiguousarray(w.buffer) for w in (self.short, self.long)]
        self._moments = np.ascontiguousarray(np.stack([self.short.mean, self.short.m2, self.long.mean, self.long.m2]))
        self._counters = np.ascontiguousarray(np.stack([self.short.count, self.short.pos, self.long.count,
                                                        self.long.pos, self.short.length, self.long.length]))
        self._rate_y = np.array(self.rate.y, float)
        self._long_on = np.array(self.long_on, np.bool_)
        # each case's threshold table, padded to the longest (its own size in _table_size)
        m = max(len(t.wind_speeds) for t in cp.tables)
        tabs = np.zeros((5, len(cp.tables), m))
        for i, t in enumerate(cp.tables):
            for j, k in enumerate(("wind_speeds", "mean", "std", "long_mean", "long_std")):
                tabs[j, i, : len(t.wind_speeds)] = getattr(t, k)
        self._tables = tabs
        self._table_size = np.array([len(t.wind_speeds) for t in cp.tables], np.int64)
        self._table_index = np.ascontiguousarray(cp.table_index)
        max_step = np.broadcast_to(np.asarray(self.rate.max_step, float), (n,))
        self._par = np.ascontiguousarray(np.stack([
            cp.ub_factor, cp.ub_mean, cp.ub_std, cp.p_lim, cp.u_lb, cp.u_ub, cp.long_hysteresis, cp.long_pitch_gain,
            max_step, cp.factor_mode, cp.uses_mean, cp.uses_std, cp.long_buffer]).astype(float))  # (13, n)
        self.kernel_args = (self._coef, self._z, self._win[0], self._win[1], self._moments, self._counters,
                            self._rate_y, self._long_on, self._tables, self._table_size, self._table_index, self._par)
        self.kernel_out = np.empty((len(_OUT), n))

    def step(self, signals: Signals) -> None:
        _supervisor_kernel(*(np.ascontiguousarray(signals[k], dtype=np.float64) for k in self.kernel_inputs),
                           *self.kernel_args, self.kernel_out)
        out = self.kernel_out.copy()  # the engine keeps references to written arrays
        for i, name in enumerate(_OUT):
            signals[name] = out[i]


@njit(cache=True, nogil=True)
def _window(x, c, buf, moments, row, counters, k, length):
    """RunningWindows.step for case ``c``: updates buf[:, c], moments[row, c] (mean),
    moments[row + 1, c] (m2), counters[k, c] (count), counters[k + 1, c] (pos); returns the
    sample count of the case's window of ``length`` samples."""
    count, pos = counters[k, c], counters[k + 1, c]
    mean, m2 = moments[row, c], moments[row + 1, c]
    if count < length:  # growing window: plain Welford
        count += 1
        d = x - mean
        mean = mean + d / count
        m2 = m2 + d * (x - mean)
    else:  # sliding: replace the oldest sample
        old = buf[pos, c]
        new_mean = mean + (x - old) / length
        m2 = m2 + (x - old) * (x - new_mean + old - mean)
        mean = new_mean
        count += 1
    buf[pos, c] = x
    pos = (pos + 1) % length
    if pos == 0:  # once per window: exact, the samples summed in order
        s = buf[0, c]
        for i in range(1, length):
            s += buf[i, c]
        mean = s / length
        d = buf[0, c] - mean
        s = d * d
        for i in range(1, length):
            d = buf[i, c] - mean
            s += d * d
        m2 = s
    moments[row, c], moments[row + 1, c] = mean, m2
    counters[k, c], counters[k + 1, c] = count, pos
    return min(count, length)


@njit(cache=True, nogil=True)
def _psp_law(x, threshold, upper, p_lim):
    span = max(upper - threshold, 1e-12)
    frac = _clip((x - threshold) / span, 0.0, 1.0)
    return 1.0 - (1.0 - p_lim) * frac


@njit(cache=True, nogil=True)
def _supervisor_kernel(u_raw, dv_raw, dh_raw, coef, z, short_buf, long_buf, moments, counters, rate_y, long_on,
                       tables, table_size, table_index, par, out):
    n = u_raw.size
    for c in range(n):
        ub_factor, ub_mean, ub_std, p_lim, u_lb, u_ub, hyst, long_gain, max_step = (
            par[0, c], par[1, c], par[2, c], par[3, c], par[4, c], par[5, c], par[6, c], par[7, c], par[8, c])
        factor_mode, use_mean, use_std = par[9, c] != 0.0, par[10, c] != 0.0, par[11, c] != 0.0
        long_buffer = par[12, c] != 0.0
        y = np.empty(3)
        for j in range(3):
            x = u_raw[c] if j == 0 else (dv_raw[c] if j == 1 else dh_raw[c])
            y[j] = coef[c, 0] * x + z[j, 0, c]
            z[j, 0, c] = coef[c, 1] * x - coef[c, 3] * y[j] + z[j, 1, c]
            z[j, 1, c] = coef[c, 2] * x - coef[c, 4] * y[j]
        u_f = y[0]
        delta = np.hypot(y[1], y[2])
        n_short = _window(delta, c, short_buf, moments, 0, counters, 0, counters[4, c])
        short_full = counters[0, c] >= counters[4, c]
        n_long = 1
        long_full = False
        if long_buffer:
            n_long = _window(delta, c, long_buf, moments, 2, counters, 2, counters[5, c])
            long_full = counters[2, c] >= counters[5, c]
        t, m = table_index[c], table_size[table_index[c]]
        ws = tables[0, t, :m]
        mean = moments[0, c]
        std = np.sqrt(max(moments[1, c], 0.0) / n_short)
        tm, ts = _interp(u_f, ws, tables[1, t, :m]), _interp(u_f, ws, tables[2, t, :m])
        if factor_mode:
            um, us = ub_factor * tm, ub_factor * ts
        else:
            um, us = max(ub_mean, tm * 1.0001), max(ub_std, ts * 1.0001)
        p = 1.0
        if use_mean:
            p = min(p, _psp_law(mean, tm, um, p_lim))
        if use_std:
            p = min(p, _psp_law(std, ts, us, p_lim))
        in_band = u_f >= u_lb and u_f <= u_ub
        demand = p if (in_band and short_full) else 1.0
        if long_buffer:
            l_mean = moments[2, c]
            l_std = np.sqrt(max(moments[3, c], 0.0) / n_long)
            tlm, tls = _interp(u_f, ws, tables[3, t, :m]), _interp(u_f, ws, tables[4, t, :m])
            if long_on[c]:
                long_on[c] = not (l_mean < hyst * tlm and l_std < hyst * tls)
            else:
                long_on[c] = long_full and (l_mean > tlm or l_std > tls)
            if long_on[c] and in_band:
                demand = min(demand, p_lim)
        rate_y[c] = rate_y[c] + _clip(demand - rate_y[c], -max_step, max_step)
        psp = rate_y[c]
        out[0, c], out[1, c], out[2, c], out[3, c] = u_f, delta, mean, std
        out[4, c], out[5, c], out[6, c], out[7, c] = tm, ts, demand, psp
        out[8, c] = 1.0 if psp < 1.0 - 1e-9 else 0.0
        out[9, c] = 1.0 if long_on[c] else 0.0
        out[10, c] = long_gain if long_on[c] else 1.0
