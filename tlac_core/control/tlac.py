"""The TLAC supervisor (after Dong & Lio): shear statistics -> power set-point, batched.

Per step: second-order low-pass (damping 0.7) of the estimated U_eff, delta_v, delta_h at the
cut-off; resultant shear delta = sqrt(delta_h^2 + delta_v^2); its running mean and standard
deviation over the short buffer T_BS (O(1) running sums); thresholds delta_t,X(U) interpolated in
the filtered wind speed; per statistic X the piecewise-linear law

    P_sp(X) = 1                                                 X <  delta_t
              1 - (1 - p_lim) (X - delta_t) / (delta_UB - delta_t)   delta_t <= X <= delta_UB
              p_lim                                             X >  delta_UB

P_sp = min over the statistics used, 1 outside [U_LB, U_UB] and until the short buffer is full,
then rate-limited. The long buffer (T_BL) does the same statistics over a longer window: when
its mean or std exceeds its threshold, the long mode holds P_sp at most at p_lim until both fall
below ``long_hysteresis`` x threshold, and multiplies the pitch PI gains by ``long_pitch_gain``.

The law and the statistics are shared by the online stage and the offline replay
(:mod:`tlac_core.analysis.replay`), so both compute the same detector. The stage takes its
parameters, thresholds and cut-off per case (:class:`CaseParameters`), so one batch may mix
parameter sets (a batched sweep) with each case's numbers those of a batch of its own set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tlac_core.control import filters
from tlac_core.control.baseline import DERATING_STRATEGIES
from tlac_core.control.stage import Signals
from tlac_core.schema import ConfigError, Params, param
from tlac_core.turbine.sensors import Channel

__all__ = ["TlacParams", "PRESETS", "preset", "preset_of", "ThresholdTable", "TlacSupervisor", "CaseParameters",
           "psp_law", "combine_setpoints", "long_mode_update", "hold_long", "upper_bounds", "SUPERVISOR_CHANNELS",
           "FILTER_DAMPING"]

#: Damping of the supervisor's estimate filters (the paper: 0.7).
FILTER_DAMPING = 0.7


@dataclass(frozen=True)
class TlacParams(Params):
    """The tuning knobs of the TLAC supervisor."""

    quantile: float = param(0.8, help="threshold quantile q of the statistic over the case set", lo=0.5, hi=0.999)
    population: str = param("all", help="cases the thresholds are taken over", choices=("all", "ntm"))
    statistics: str = param("both", help="statistics of the resultant shear that derate", choices=("mean", "std",
                                                                                                  "both"))
    p_lim: float = param(0.8, help="lowest power set-point (fraction of rated)", lo=0.3, hi=1.0)
    ub_mode: str = param("factor", help="upper bound delta_UB as a factor over the threshold, or absolute",
                         choices=("factor", "absolute"))
    ub_factor: float = param(1.5, help="delta_UB = factor x threshold (ub_mode factor)", lo=1.01, hi=10.0)
    ub_mean: float = param(0.06, unit="1/s", help="delta_UB of the mean statistic (ub_mode absolute)", lo=1e-4,
                           hi=1.0)
    ub_std: float = param(0.03, unit="1/s", help="delta_UB of the std statistic (ub_mode absolute)", lo=1e-4,
                          hi=1.0)
    t_bs: float = param(60.0, unit="s", help="short buffer length T_BS", lo=5.0, hi=600.0)
    t_bl: float = param(600.0, unit="s", help="long buffer length T_BL", lo=30.0, hi=7200.0)
    cutoff: float | None = param(None, unit="Hz", help="estimate filter cut-off; omitted: the frequency where the "
                                 "estimate/actual coherence falls to 0.5", lo=0.005, hi=1.0)
    u_lb: float = param(8.0, unit="m/s", help="lower wind speed of the active band U_LB", lo=3.0, hi=25.0)
    u_ub: float = param(16.0, unit="m/s", help="upper wind speed of the active band U_UB", lo=3.0, hi=25.0)
    strategy: str = param("torque", help="down-regulation strategy of the baseline controller",
                          choices=DERATING_STRATEGIES)
    rate_limit: float = param(0.02, unit="1/s", help="largest change of P_sp per second", lo=1e-4, hi=10.0)
    long_buffer: bool = param(True, help="enable the long-buffer mode")
    long_hysteresis: float = param(0.9, help="long mode ends below this fraction of its threshold", lo=0.1,
                                   hi=1.0)
    long_pitch_gain: float = param(1.3, help="pitch PI gain factor in the long mode", lo=0.5, hi=3.0)

    def _check(self) -> None:
        if self.u_lb >= self.u_ub:
            raise ConfigError("u_lb", self.u_lb, f"< u_ub ({self.u_ub:g} m/s)")
        if self.t_bl <= self.t_bs:
            raise ConfigError("t_bl", self.t_bl, f"> t_bs ({self.t_bs:g} s)")

    @property
    def uses(self) -> tuple[str, ...]:
        """The statistics used: ('mean',), ('std',) or both."""
        return ("mean", "std") if self.statistics == "both" else (self.statistics,)

    @property
    def uses_mean(self) -> bool:
        return "mean" in self.uses

    @property
    def uses_std(self) -> bool:
        return "std" in self.uses

    @property
    def factor_mode(self) -> bool:
        """delta_UB is a factor over the threshold (else absolute)."""
        return self.ub_mode == "factor"


#: Named parameter sets (TlacParams keyword arguments, SI; unnamed fields at their defaults).
#: ``paper``: the method's authors' evaluation, the set-point drops to p_lim almost as soon as a
#: statistic crosses its threshold (delta_UB = 1.05 x threshold) and no long-buffer mode.
#: ``default``: this workbench's defaults (a gentle law, delta_UB = 1.5 x threshold, long buffer on).
PRESETS: dict[str, dict] = {
    "paper": {"quantile": 0.8, "p_lim": 0.8, "ub_mode": "factor", "ub_factor": 1.05, "t_bs": 60.0,
              "long_buffer": False},
    "default": {},
}


def preset(name: str) -> TlacParams:
    """The parameter set of preset ``name`` (one of :data:`PRESETS`)."""
    if name not in PRESETS:
        raise ConfigError("preset", name, "one of " + ", ".join(PRESETS))
    return TlacParams(**PRESETS[name])


def preset_of(params: TlacParams) -> str | None:
    """The name of the preset ``params`` equals, or None."""
    return next((name for name in PRESETS if preset(name) == params), None)


@dataclass(frozen=True)
class ThresholdTable(Params):
    """Wind-speed-dependent thresholds of the statistics (short and long buffer) [1/s]."""

    wind_speeds: tuple[float, ...] = param(unit="m/s", help="bin centres", lo=0.0, hi=50.0)
    mean: tuple[float, ...] = param(unit="1/s", help="threshold of the short-buffer mean", lo=0.0, hi=1.0)
    std: tuple[float, ...] = param(unit="1/s", help="threshold of the short-buffer std", lo=0.0, hi=1.0)
    long_mean: tuple[float, ...] = param(unit="1/s", help="threshold of the long-buffer mean", lo=0.0, hi=1.0)
    long_std: tuple[float, ...] = param(unit="1/s", help="threshold of the long-buffer std", lo=0.0, hi=1.0)

    def _check(self) -> None:
        n = len(self.wind_speeds)
        for name in ("mean", "std", "long_mean", "long_std"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per wind speed)")
        if n < 1 or np.any(np.diff(self.wind_speeds) <= 0):
            raise ConfigError("wind_speeds", self.wind_speeds, "at least one, strictly increasing")

    def at(self, name: str, wind_speed: np.ndarray) -> np.ndarray:
        """Threshold ``name`` at (filtered estimated) wind speeds [m/s], held beyond the table."""
        return np.interp(wind_speed, self.wind_speeds, getattr(self, name))


def upper_bounds(params, thr_mean: np.ndarray, thr_std: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """delta_UB of the mean and std statistics for the thresholds (never below the threshold).
    ``params``: a :class:`TlacParams` or :class:`CaseParameters` (per-case arrays)."""
    f = params.factor_mode
    return (np.where(f, params.ub_factor * thr_mean, np.maximum(params.ub_mean, thr_mean * 1.0001)),
            np.where(f, params.ub_factor * thr_std, np.maximum(params.ub_std, thr_std * 1.0001)))


def psp_law(x: np.ndarray, threshold: np.ndarray, upper: np.ndarray, p_lim) -> np.ndarray:
    """The piecewise-linear set-point of one statistic (see module docstring)."""
    span = np.maximum(upper - threshold, 1e-12)
    frac = np.clip((x - threshold) / span, 0.0, 1.0)
    return 1.0 - (1.0 - p_lim) * frac


def combine_setpoints(params, x_mean, x_std, thr_mean, thr_std, u_f, ready) -> np.ndarray:
    """P_sp before the rate limit: min over the statistics used, 1 outside the band or before the
    short buffer is full. ``params``: a :class:`TlacParams` or :class:`CaseParameters`."""
    ub_mean, ub_std = upper_bounds(params, thr_mean, thr_std)
    p = np.ones(np.shape(x_mean))
    p = np.where(params.uses_mean, np.minimum(p, psp_law(x_mean, thr_mean, ub_mean, params.p_lim)), p)
    p = np.where(params.uses_std, np.minimum(p, psp_law(x_std, thr_std, ub_std, params.p_lim)), p)
    in_band = (u_f >= params.u_lb) & (u_f <= params.u_ub)
    return np.where(in_band & ready, p, 1.0)


def long_mode_update(on: np.ndarray, x_mean, x_std, thr_mean, thr_std, ready, hysteresis) -> np.ndarray:
    """Hysteresis of the long mode: on when either statistic exceeds its threshold, off when both
    are below ``hysteresis`` x threshold."""
    start = ready & ((x_mean > thr_mean) | (x_std > thr_std))
    stop = (x_mean < hysteresis * thr_mean) & (x_std < hysteresis * thr_std)
    return np.where(on, ~stop, start)


def hold_long(params, demand: np.ndarray, long_on: np.ndarray, u_f: np.ndarray) -> np.ndarray:
    """In the long mode (and inside the wind-speed band) the set-point is held at most at p_lim."""
    in_band = (u_f >= params.u_lb) & (u_f <= params.u_ub)
    return np.where(long_on & in_band, np.minimum(demand, params.p_lim), demand)


def _per_case(value, n: int, name: str) -> tuple:
    """``value`` for each of ``n`` cases: one for all, or a sequence of one per case."""
    if isinstance(value, list | tuple):
        if len(value) != n:
            raise ConfigError(name, len(value), f"one for all cases or one per case ({n})")
        return tuple(value)
    return (value,) * n


@dataclass(frozen=True, eq=False)
class CaseParameters:
    """The supervisor's parameters as per-case arrays (n,): one batch may mix parameter sets
    (each case keeps the numbers a batch of its own set would give). Attribute names as in
    :class:`TlacParams`, so the law functions above take either."""

    p_lim: np.ndarray  #: lowest set-point [-]
    u_lb: np.ndarray  #: active band, lower wind speed [m/s]
    u_ub: np.ndarray  #: active band, upper wind speed [m/s]
    ub_factor: np.ndarray  #: delta_UB factor [-]
    ub_mean: np.ndarray  #: absolute delta_UB of the mean [1/s]
    ub_std: np.ndarray  #: absolute delta_UB of the std [1/s]
    long_hysteresis: np.ndarray  #: long-mode end fraction [-]
    long_pitch_gain: np.ndarray  #: pitch gain factor in the long mode [-]
    rate_limit: np.ndarray  #: largest change of P_sp [1/s]
    t_bs: np.ndarray  #: short buffer [s]
    t_bl: np.ndarray  #: long buffer [s]
    cutoff: np.ndarray  #: estimate filter cut-off [Hz]
    factor_mode: np.ndarray  #: bool: delta_UB as a factor
    uses_mean: np.ndarray  #: bool
    uses_std: np.ndarray  #: bool
    long_buffer: np.ndarray  #: bool
    tables: tuple[ThresholdTable, ...]  #: distinct threshold tables
    table_index: np.ndarray  #: int: each case's table in ``tables``

    @classmethod
    def of(cls, params, thresholds, cutoff, n: int) -> CaseParameters:
        """From one :class:`TlacParams`, :class:`ThresholdTable` and cut-off [Hz] for all ``n``
        cases, or a sequence of one per case of each."""
        ps = _per_case(params, n, "params")
        thr = _per_case(thresholds, n, "thresholds")
        cuts = _per_case(cutoff, n, "cutoff")
        for c in cuts:
            if not (c and math.isfinite(c) and c > 0):
                raise ConfigError("cutoff", c, "a resolved cut-off frequency > 0 Hz")
        tables: list[ThresholdTable] = []
        index = []
        for t in thr:
            if t not in tables:
                tables.append(t)
            index.append(tables.index(t))

        def arr(name, dtype=float):
            return np.array([getattr(p, name) for p in ps], dtype)

        return cls(**{k: arr(k) for k in ("p_lim", "u_lb", "u_ub", "ub_factor", "ub_mean", "ub_std",
                                           "long_hysteresis", "long_pitch_gain", "rate_limit", "t_bs", "t_bl")},
                   cutoff=np.array(cuts, float),
                   **{k: arr(k, bool) for k in ("factor_mode", "uses_mean", "uses_std", "long_buffer")},
                   tables=tuple(tables), table_index=np.array(index, np.int64))

    def threshold(self, name: str, wind_speed: np.ndarray) -> np.ndarray:
        """Threshold ``name`` of each case's table at its (filtered estimated) wind speed [m/s]."""
        if len(self.tables) == 1:
            return self.tables[0].at(name, wind_speed)
        out = np.empty(np.shape(wind_speed))
        for i, table in enumerate(self.tables):
            sel = self.table_index == i
            out[sel] = table.at(name, wind_speed[sel])
        return out

    def window_lengths(self, buffer: str, dt: float) -> np.ndarray:
        """Samples of the short (``t_bs``) or long (``t_bl``) buffer per case at step ``dt`` [s]."""
        return np.array([max(1, round(t / dt)) for t in getattr(self, buffer)], np.int64)

    def lowpass(self, dt: float) -> filters.Biquad:
        """The estimate filter with each case's cut-off (coefficients (n,) arrays)."""
        unique = {c: filters.lowpass2(c, FILTER_DAMPING, dt) for c in np.unique(self.cutoff).tolist()}
        per = [unique[c] for c in self.cutoff.tolist()]
        coef = [np.array([getattr(f, k) for f in per]) for k in ("b0", "b1", "b2", "a1", "a2")]
        return filters.Biquad(tuple(coef[:3]), tuple(coef[3:]), self.cutoff.size)


SUPERVISOR_CHANNELS = {
    "tlac_u_filtered": Channel("m/s", "low-passed estimated U_eff"),
    "tlac_delta_filtered": Channel("1/s", "resultant of the low-passed estimated shears"),
    "tlac_delta_mean": Channel("1/s", "running mean of the resultant shear over T_BS"),
    "tlac_delta_std": Channel("1/s", "running standard deviation of the resultant shear over T_BS"),
    "tlac_threshold_mean": Channel("1/s", "threshold of the mean at the filtered wind speed"),
    "tlac_threshold_std": Channel("1/s", "threshold of the std at the filtered wind speed"),
    "tlac_psp_demand": Channel("-", "set-point of the law before the rate limit"),
    "power_setpoint": Channel("-", "power set-point sent to the baseline controller (fraction of rated)"),
    "tlac_active": Channel("-", "1 while derating (power_setpoint < 1)"),
    "tlac_long_mode": Channel("-", "1 while the long-buffer mode holds derating"),
    "pitch_gain_factor": Channel("-", "factor on the pitch PI gains (long mode)"),
}


class TlacSupervisor:
    """Engine stage. Reads ``est_u_eff``, ``est_delta_v``, ``est_delta_h``; writes
    :data:`SUPERVISOR_CHANNELS`, among them ``power_setpoint`` and ``pitch_gain_factor`` for the
    baseline controller. ``params``, ``thresholds`` and the resolved ``cutoff`` [Hz]: one for all
    cases, or a sequence of one per case of the batch (a batch mixing parameter sets)."""

    outputs = SUPERVISOR_CHANNELS

    def __init__(self, params, thresholds, cutoff):
        for c in cutoff if isinstance(cutoff, list | tuple) else (cutoff,):
            if not (c and math.isfinite(c) and c > 0):
                raise ConfigError("cutoff", c, "a resolved cut-off frequency > 0 Hz")
        self.params, self.thresholds, self.cutoff = params, thresholds, cutoff

    def reset(self, signals: Signals, dt: float) -> None:
        n = signals["est_u_eff"].shape[0]
        self.cp = cp = CaseParameters.of(self.params, self.thresholds, self.cutoff, n)
        self.filters = {k: cp.lowpass(dt) for k in ("est_u_eff", "est_delta_v", "est_delta_h")}
        for k, f in self.filters.items():
            f.reset(signals[k])
        self.short = filters.RunningWindows(cp.window_lengths("t_bs", dt), n)
        self.long = filters.RunningWindows(cp.window_lengths("t_bl", dt), n)
        self.rate = filters.RateLimiter(cp.rate_limit, dt, n)
        self.rate.reset(np.ones(n))
        self.long_on = np.zeros(n, bool)
        u0 = signals["est_u_eff"]
        self._write(signals, u0, np.zeros(n), np.zeros(n), np.zeros(n), cp.threshold("mean", u0),
                    cp.threshold("std", u0), np.ones(n), np.ones(n))

    def _write(self, s, u_f, delta, mean, std, thr_m, thr_s, demand, psp) -> None:
        s.update(tlac_u_filtered=u_f, tlac_delta_filtered=delta, tlac_delta_mean=mean, tlac_delta_std=std,
                 tlac_threshold_mean=thr_m, tlac_threshold_std=thr_s, tlac_psp_demand=demand, power_setpoint=psp,
                 tlac_active=(psp < 1.0 - 1e-9).astype(float), tlac_long_mode=self.long_on.astype(float),
                 pitch_gain_factor=np.where(self.long_on, self.cp.long_pitch_gain, 1.0))

    def step(self, signals: Signals) -> None:
        cp = self.cp
        u_f = self.filters["est_u_eff"].step(signals["est_u_eff"])
        delta = np.hypot(self.filters["est_delta_v"].step(signals["est_delta_v"]),
                         self.filters["est_delta_h"].step(signals["est_delta_h"]))
        mean, std = self.short.step(delta)
        thr_m, thr_s = cp.threshold("mean", u_f), cp.threshold("std", u_f)
        demand = combine_setpoints(cp, mean, std, thr_m, thr_s, u_f, self.short.full)
        if cp.long_buffer.any():  # cases without the long buffer: never in the long mode
            l_mean, l_std = self.long.step(delta)
            on = long_mode_update(self.long_on, l_mean, l_std, cp.threshold("long_mean", u_f),
                                  cp.threshold("long_std", u_f), self.long.full, cp.long_hysteresis)
            self.long_on = on & cp.long_buffer
            demand = hold_long(cp, demand, self.long_on, u_f)
        self._write(signals, u_f, delta, mean, std, thr_m, thr_s, demand, self.rate.step(demand))
