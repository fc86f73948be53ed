"""DTU Wind Energy Controller-like baseline: generator torque and collective pitch, with derating.

Torque: a PI controller on the filtered rotor speed Omega whose output is clamped between limits
that follow DTU's build of the DTUWEC (BasicDTUController 0.5, ``torquecontroller`` in
``turbine_controller.f90``; our torque is the shaft torque, so every torque below is the DTUWEC's
divided by the generator efficiency eta). Its reference switches between the minimum and the
rated speed at their midpoint. With K the optimal gain, r the limit-opening speed ratio (DTUWEC
constant 35, 0.95) and ramp(x, a, b) = clip((x - a) / (b - a), 0, 1) (the build's
``switch_spline``, which is linear: called in tests/core/control/test_dtuwec.py):

- full load: Q_full = min(P / (eta max(Omega, Omega_min)), Q_max), constant power;
- partial load, lower: min(K Omega^2 ramp(Omega, Omega_min, Omega_min / r), K ((2r - 1) Omega_r)^2);
- partial load, upper: max(K Omega^2 (1 - x) + Q_full x, K (Omega_min / r)^2), with
  x = ramp(Omega, (2r - 1) Omega_r, r Omega_r);
- switch on the measured pitch theta: s = ramp(theta, theta_min, theta_min + band) (band: constant
  34, 2 deg), latched to 1 once theta >= theta_min + band and released when theta <= theta_min +
  0.01 rad (hard-coded in the DTUWEC); limits = (1 - s) partial + s Q_full, lower <= upper.

So the rotor is held at the minimum speed until the torque reaches K (Omega_min / r)^2, then runs at
that torque up to Omega_min / r, follows K Omega^2 up to (2r - 1) Omega_r, and holds K ((2r - 1)
Omega_r)^2 until the upper limit closes onto constant power at r Omega_r. Pitch: a PI controller on
the rotor-speed error with the gain schedule 1 / (1 + theta/KK1 + theta^2/KK2) on the filtered
pitch, the integrator clamped between the wind-speed-dependent minimum pitch and the maximum pitch
(anti-windup), and a rate limit on the demand.

Derating: the power set-point ``power_setpoint`` (fraction of rated, default 1) sets P = P_sp
P_rated in Q_full. With the ``torque`` strategy the speed reference stays at rated and the pitch
sheds the surplus; with the ``speed`` strategy the speed reference drops along the cubic power law
through the rated point, Omega_ref = Omega_rated P_sp^(1/3) (clipped to the minimum speed), so P_sp
= 1 regulates to rated speed (K Omega^3 eta reaches rated power at 8.93 rpm, below rated speed:
a law anchored on it would derate a turbine asked for full power). Omega_r in the limits is the
speed reference: the rated speed with the torque strategy, Omega_ref with the speed strategy (the
envelope the DTUWEC would have if its rated power and speed, constants 1 and 3, were set to the
derated point). Below P_sp = 1 the upper
limit is in addition capped at max(U_1 - D, Q_full), where U_1 is the upper limit at P_sp = 1 and
rated reference and D = (1 - P_sp) P_rated / (eta max(Omega, Omega_min)) the constant-power torque
the set-point removes: without it the torque strategy at P_sp = 0.8 would let the torque follow
K Omega^2 up to 0.9 rad/s (9.6 MW there; 9.1 MW settled at 11 m/s); with it the power never exceeds
the set-point by more than the DTUWEC's own envelope exceeds rated power near rated speed. At P_sp
= 1 the cap is not applied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import numpy as np

from tlac_core._jit import njit
from tlac_core.control import filters
from tlac_core.control.stage import Signals
from tlac_core.schema import ConfigError, Params, load_toml, param
from tlac_core.turbine.sensors import Channel
from tlac_core.turbine.steady import Schedule

__all__ = ["BaselineParams", "BaselineController", "load_controller", "DERATING_STRATEGIES", "schedule_for",
           "derated_speed", "TorqueLimits", "torque_limits", "ramp"]

DERATING_STRATEGIES = ("torque", "speed")
#: pitch above the minimum pitch [rad] at or below which the full-load switch is released
#: (hard-coded 0.01 rad in the DTUWEC's torquecontroller)
FULL_LOAD_RELEASE_PITCH = 0.01


@dataclass(frozen=True)
class BaselineParams(Params):
    """Constants of the DTUWEC-like baseline controller (all speeds at the low-speed shaft)."""

    rated_power: float = param(unit="W", edge="kW", help="rated electrical power", lo=1e3, hi=1e9)
    min_speed: float = param(unit="rad/s", edge="rpm", help="minimum rotor speed", lo=0.01, hi=10.0)
    rated_speed: float = param(unit="rad/s", edge="rpm", help="rated rotor speed", lo=0.01, hi=10.0)
    max_generator_torque: float = param(unit="N m", help="torque limit at the low-speed shaft", lo=1.0, hi=1e9)
    max_torque_rate: float = param(unit="N m/s", help="torque rate limit", lo=1.0, hi=1e10)
    max_pitch: float = param(unit="rad", edge="deg", help="maximum pitch", lo=0.0, hi=1.6)
    max_pitch_rate: float = param(unit="rad/s", edge="deg", help="pitch demand rate limit (TOML: deg/s)",
                                  lo=1e-3, hi=1.0)
    speed_filter_frequency: float = param(unit="Hz", help="generator-speed low-pass frequency", lo=0.01, hi=5.0)
    speed_filter_damping: float = param(help="generator-speed low-pass damping", lo=0.1, hi=2.0)
    optimal_gain: float = param(unit="N m s^2", help="optimal-torque gain K in Q_g = K Omega^2", lo=0.0, hi=1e12)
    torque_kp: float = param(unit="N m s", help="torque PI proportional gain on the speed error", lo=0.0, hi=1e12)
    torque_ki: float = param(unit="N m", help="torque PI integral gain", lo=0.0, hi=1e12)
    pitch_kp: float = param(unit="s", help="pitch PI proportional gain [rad/(rad/s)]", lo=0.0, hi=100.0)
    pitch_ki: float = param(unit="-", help="pitch PI integral gain [rad/rad]", lo=0.0, hi=100.0)
    gain_kk1: float = param(unit="rad", edge="deg", help="gain-schedule linear coefficient KK1", lo=1e-4, hi=100.0)
    gain_kk2: float = param(unit="rad^2", edge="deg2", help="gain-schedule quadratic coefficient KK2", lo=1e-6,
                            hi=1000.0)
    wind_filter_revolutions: float = param(unit="-", help="wind-speed filter time constant for the minimum pitch "
                                           "[rated-speed revolutions]", lo=0.0, hi=100.0)
    pitch_filter_revolutions: float = param(unit="-", help="pitch filter time constant for the gain schedule "
                                            "[rated-speed revolutions]", lo=0.0, hi=100.0)
    min_pitch_wind: tuple[float, ...] = param(unit="m/s", help="wind speeds of the minimum-pitch table", lo=0.0,
                                              hi=100.0)
    min_pitch: tuple[float, ...] = param(unit="rad", edge="deg", help="minimum pitch at those wind speeds",
                                         lo=-0.2, hi=0.5)
    torque_limit_speed_ratio: float = param(unit="-", help="limit-opening speed ratio r: the torque limits open "
                                            "between Omega_min and Omega_min / r and between (2r - 1) and r times the "
                                            "speed reference (DTUWEC constant 35)", lo=0.5, hi=1.0, lo_open=True,
                                            hi_open=True)
    full_load_pitch_band: float = param(unit="rad", edge="deg", help="pitch above the minimum pitch over which the "
                                        "torque limits switch to constant power (DTUWEC constant 34)",
                                        lo=FULL_LOAD_RELEASE_PITCH, hi=0.5, lo_open=True)

    def _check(self) -> None:
        if self.min_speed >= self.rated_speed:
            raise ConfigError("min_speed_rpm", self.min_speed * 30 / math.pi,
                              f"< rated_speed_rpm ({self.rated_speed * 30 / math.pi:.4g} rpm)")
        if len(self.min_pitch) != len(self.min_pitch_wind) or len(self.min_pitch) < 1:
            raise ConfigError("min_pitch_deg", len(self.min_pitch), f"{len(self.min_pitch_wind)} values")
        if np.any(np.diff(self.min_pitch_wind) <= 0):
            raise ConfigError("min_pitch_wind", self.min_pitch_wind, "strictly increasing wind speeds")
        r = self.torque_limit_speed_ratio
        if self.min_speed / r >= (2 * r - 1) * self.rated_speed:
            raise ConfigError("torque_limit_speed_ratio", r, "a ratio for which min_speed / r < (2 r - 1) x "
                              "rated_speed (the two limit-opening bands must not overlap)")


def load_controller(path: str | Path | None = None) -> BaselineParams:
    """Read baseline constants (default: the packaged DTUWEC tuning of the DTU 10 MW)."""
    if path is None:
        path = Path(str(resources.files("tlac_core.turbines").joinpath("dtu10mw_dtuwec.toml")))
    path = Path(path)
    if not path.is_file():
        raise ConfigError("controller", str(path), "an existing controller TOML file")
    return load_toml(BaselineParams, path)


def derated_speed(p: BaselineParams, power_setpoint):
    """Speed reference [rad/s] of the speed-based strategy at ``power_setpoint`` (fraction of rated):
    Omega_rated P_sp^(1/3), the speed at which a cubic power law through the rated point (rated
    power at rated speed) delivers P_sp P_rated; clipped to [min_speed, rated_speed]."""
    a = np.asarray(power_setpoint, dtype=float)
    out = np.empty(a.size)
    _speed_references(np.ascontiguousarray(a.reshape(-1)), p.rated_speed, p.min_speed, out)
    return out.reshape(a.shape)[()]


@njit(cache=True, nogil=True)
def speed_reference(power_setpoint, rated_speed, min_speed):
    """:func:`derated_speed` of one case (scalars, compiled). The cube root is libm's in numpy-driven
    and compiled code alike (numpy's own vectorised cbrt rounds differently, and by CPU)."""
    return min(max(rated_speed * np.cbrt(max(power_setpoint, 0.0)), min_speed), rated_speed)


@njit(cache=True, nogil=True)
def _speed_references(p_sp, rated_speed, min_speed, out):
    for i in range(p_sp.size):
        out[i] = speed_reference(p_sp[i], rated_speed, min_speed)


def schedule_for(p: BaselineParams, efficiency: float, power_setpoint: float = 1.0,
                 strategy: str = "torque") -> Schedule:
    """The steady schedule this controller settles to at a constant power set-point."""
    if strategy not in DERATING_STRATEGIES:
        raise ConfigError("strategy", strategy, f"one of {DERATING_STRATEGIES}")
    power = power_setpoint * p.rated_power
    rated = p.rated_speed if strategy == "torque" else float(derated_speed(p, power_setpoint))
    return Schedule(p.min_speed, rated, power, p.optimal_gain, p.min_pitch_wind, p.min_pitch)


class TorqueLimits(NamedTuple):
    """The torque limits of one controller step, per case."""

    lower: np.ndarray  #: lower torque limit [N m, low-speed shaft]
    upper: np.ndarray  #: upper torque limit [N m, low-speed shaft]
    switch: np.ndarray  #: partial (0) to full load (1) switch s [-]
    full_load: np.ndarray  #: the switch's latch after this step (bool)


def torque_limits(p: BaselineParams, efficiency: float, omega, pitch, min_pitch, full_load,
                  power_setpoint=1.0, speed_reference=None) -> TorqueLimits:
    """The DTUWEC's torque limits (module docstring) at filtered rotor speed ``omega`` [rad/s],
    measured pitch ``pitch`` [rad], minimum pitch ``min_pitch`` [rad], the latch ``full_load`` of
    the previous step (bool), ``power_setpoint`` (fraction of rated) and ``speed_reference``
    [rad/s] (the rated speed the limits open around; default rated_speed)."""
    omega = np.ascontiguousarray(omega, dtype=float)
    shape = omega.shape

    def arr(v, dtype=float):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype), shape)).ravel()

    w_ref = p.rated_speed if speed_reference is None else speed_reference
    n = omega.size
    lower, upper, s = np.empty(n), np.empty(n), np.empty(n)
    latch = np.empty(n, np.bool_)
    _limits_kernel(omega.ravel(), arr(pitch), arr(min_pitch), arr(full_load, np.bool_), arr(power_setpoint),
                   arr(w_ref), _kernel_constants(p, efficiency), lower, upper, s, latch)
    return TorqueLimits(lower.reshape(shape), upper.reshape(shape), s.reshape(shape), latch.reshape(shape))


def _kernel_constants(p: BaselineParams, efficiency: float) -> np.ndarray:
    return np.array([p.optimal_gain, p.torque_limit_speed_ratio, p.min_speed, p.rated_speed, p.rated_power,
                     float(efficiency), p.max_generator_torque, p.full_load_pitch_band, FULL_LOAD_RELEASE_PITCH])


@njit(cache=True, nogil=True)
def ramp(x, a, b):
    """0 at or below ``a``, 1 at or above ``b``, linear between (the DTUWEC build's switch_spline);
    scalars (compiled)."""
    return min(max((x - a) / (b - a), 0.0), 1.0)


@njit(cache=True, nogil=True)
def _envelope(w, power, w_ref, k, r, w_min, eta, q_max):
    """Partial-load lower and upper limits and the full-load torque Q_full [N m] at speed ``w``."""
    q_full = min(power / (eta * max(w, w_min)), q_max)
    w_open = w_min / r
    w_close = (2.0 * r - 1.0) * w_ref
    k_w2 = k * w * w
    lower = min(k_w2 * ramp(w, w_min, w_open), k * w_close * w_close)
    x = ramp(w, w_close, r * w_ref)
    upper = max(k_w2 * (1.0 - x) + q_full * x, k * w_open * w_open)
    return lower, upper, q_full


@njit(cache=True, nogil=True)
def _limits_kernel(omega, pitch, min_pitch, latch_in, p_sp, w_ref, c, lower, upper, s_out, latch_out):
    # compiled: ~60 numpy calls per step on a few dozen cases cost more than the law itself
    k, r, w_min, w_rated, p_rated, eta, q_max, band, release = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8]
    for i in range(omega.shape[0]):
        w = omega[i]
        lo, up, q_full = _envelope(w, p_sp[i] * p_rated, w_ref[i], k, r, w_min, eta, q_max)
        top = min_pitch[i] + band
        if pitch[i] >= top:
            latch = True
        elif pitch[i] <= min_pitch[i] + release:
            latch = False
        else:
            latch = latch_in[i]
        s = 1.0 if latch else ramp(pitch[i], min_pitch[i], top)
        lo = (1.0 - s) * lo + s * q_full
        up = (1.0 - s) * up + s * q_full
        if p_sp[i] != 1.0:  # derated: the rated envelope lowered by the constant-power torque removed
            _, up_1, q_full_1 = _envelope(w, p_rated, w_rated, k, r, w_min, eta, q_max)
            up_1 = (1.0 - s) * up_1 + s * q_full_1
            up = min(up, max(up_1 - (q_full_1 - q_full), q_full))
        up = min(up, q_max)
        lower[i], upper[i], s_out[i], latch_out[i] = min(lo, up), up, s, latch


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


class BaselineController:
    """The baseline as an engine stage, batched over ``n`` cases.

    Reads ``rotor_speed`` [rad/s], ``pitch`` [rad], ``hub_wind_speed`` [m/s], and, when present,
    ``power_setpoint`` (fraction of rated) and ``pitch_gain_factor`` (multiplies the pitch PI
    gains; the TLAC long buffer schedules it). Writes ``pitch_reference`` [rad] and
    ``generator_torque_reference`` [N m, low-speed shaft].
    """

    outputs = {
        "pitch_reference": Channel("rad", "collective pitch demand"),
        "generator_torque_reference": Channel("N m", "generator torque demand at the low-speed shaft"),
        "filtered_rotor_speed": Channel("rad/s", "rotor speed after the speed filter"),
        "min_pitch": Channel("rad", "minimum pitch from the filtered wind speed"),
    }

    def __init__(self, params: BaselineParams, efficiency: float, strategy: str = "torque"):
        if strategy not in DERATING_STRATEGIES:
            raise ConfigError("strategy", strategy, f"one of {DERATING_STRATEGIES}")
        self.p = params
        self.efficiency = float(efficiency)
        self.strategy = strategy

    def reset(self, signals: Signals, dt: float) -> None:
        p, n = self.p, signals["rotor_speed"].shape[0]
        self.dt = dt
        rev = 2 * math.pi / p.rated_speed
        self.speed_filter = filters.lowpass2(p.speed_filter_frequency, p.speed_filter_damping, dt, n)
        self.wind_filter = filters.LowPass1(p.wind_filter_revolutions * rev, dt, n)
        self.pitch_filter = filters.LowPass1(p.pitch_filter_revolutions * rev, dt, n)
        self.pitch_rate = filters.RateLimiter(p.max_pitch_rate, dt, n)
        self.torque_rate = filters.RateLimiter(p.max_torque_rate, dt, n)
        omega, pitch = signals["rotor_speed"], signals["pitch"]
        self.speed_filter.reset(omega)
        self.wind_filter.reset(signals["hub_wind_speed"])
        self.pitch_filter.reset(pitch)
        self.pitch_rate.reset(pitch)
        torque0 = signals["generator_torque_reference"]
        self.torque_rate.reset(torque0)
        # the full-load latch as the DTUWEC sets it on its way to the initial pitch
        self.full_load = np.asarray(pitch >= self._min_pitch(signals["hub_wind_speed"]) + p.full_load_pitch_band)
        # buffers of the compiled limit law (torque_limits without its per-call conversions)
        self._consts = _kernel_constants(p, self.efficiency)
        self._lim = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.bool_)
        # integrators start where they hold the initial operating point
        self.pitch_int = np.array(pitch, float)
        self.torque_int = np.array(torque0, float)
        self._write(signals, pitch, torque0, omega, self._min_pitch(signals["hub_wind_speed"]))

    def _min_pitch(self, wind):
        return np.interp(wind, self.p.min_pitch_wind, self.p.min_pitch)

    def _write(self, signals, pitch_ref, torque_ref, omega_f, min_pitch) -> None:
        signals["pitch_reference"] = pitch_ref
        signals["generator_torque_reference"] = torque_ref
        signals["filtered_rotor_speed"] = omega_f
        signals["min_pitch"] = min_pitch

    def step(self, signals: Signals) -> None:
        p, dt = self.p, self.dt
        n = signals["rotor_speed"].shape[0]
        p_sp = signals.get("power_setpoint", np.ones(n))
        gain = signals.get("pitch_gain_factor", np.ones(n))
        omega = self.speed_filter.step(signals["rotor_speed"])
        min_pitch = self._min_pitch(self.wind_filter.step(signals["hub_wind_speed"]))
        rated = p.rated_speed if self.strategy == "torque" else derated_speed(p, p_sp)

        # torque: PI on the speed error, clamped by the DTUWEC's limits (anti-windup by clamping)
        lower, upper, switch, latch = self._lim
        _limits_kernel(omega, _f64(signals["pitch"]), min_pitch, self.full_load, _f64(p_sp),
                       _f64(np.broadcast_to(rated, (n,))), self._consts, lower, upper, switch, latch)
        self.full_load = latch.copy()
        near_min = omega < 0.5 * (p.min_speed + rated)
        err_q = omega - np.where(near_min, p.min_speed, rated)
        self.torque_int = np.clip(self.torque_int + p.torque_ki * err_q * dt, lower, upper)
        torque = self.torque_rate.step(np.clip(self.torque_int + p.torque_kp * err_q, lower, upper))

        # pitch: gain-scheduled PI on the speed error above the speed reference
        theta = self.pitch_filter.step(signals["pitch"])
        schedule = gain / (1.0 + theta / p.gain_kk1 + theta * theta / p.gain_kk2)
        err_p = omega - rated
        self.pitch_int = np.clip(self.pitch_int + p.pitch_ki * schedule * err_p * dt, min_pitch, p.max_pitch)
        demand = np.clip(self.pitch_int + p.pitch_kp * schedule * err_p, min_pitch, p.max_pitch)
        self._write(signals, self.pitch_rate.step(demand), torque, omega, min_pitch)
