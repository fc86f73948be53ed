"""DTU Wind Energy Controller-like baseline: generator torque and collective pitch, with derating.

Torque: a PI controller on the filtered rotor speed whose output is clamped between limits, as in
the DTUWEC. Its reference switches between the minimum and the rated speed at their midpoint;
near the minimum speed the limits are [0, K Omega^2], near rated speed [K Omega^2, P_ref / (eta
Omega)], so between the two speeds the clamp holds the torque on the optimal K Omega^2 curve and
above rated power it holds constant power. Pitch: a PI controller on the rotor-speed error with
the gain schedule 1 / (1 + theta/KK1 + theta^2/KK2) on the filtered pitch, the integrator clamped
between the wind-speed-dependent minimum pitch and the maximum pitch (anti-windup), and a rate
limit on the demand.

Derating: the power set-point ``power_setpoint`` (fraction of rated, default 1) lowers the power
cap P_ref = P_sp P_rated. With the ``torque`` strategy the speed reference stays at rated and
the pitch sheds the surplus; with the ``speed`` strategy the speed reference drops along the
cubic power law through the rated point, Omega_ref = Omega_rated P_sp^(1/3) (clipped to the
minimum speed), so P_sp = 1 regulates to rated speed. (The optimal-torque curve K Omega^3 eta
reaches rated power at 8.93 rpm with the DTUWEC K, below rated speed: anchoring the law on it
would derate a turbine asked for full power.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from tlac_core.control import filters
from tlac_core.control.stage import Signals
from tlac_core.schema import ConfigError, Params, load_toml, param
from tlac_core.turbine.sensors import Channel
from tlac_core.turbine.steady import Schedule

__all__ = ["BaselineParams", "BaselineController", "load_controller", "DERATING_STRATEGIES", "schedule_for",
           "derated_speed"]

DERATING_STRATEGIES = ("torque", "speed")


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

    def _check(self) -> None:
        if self.min_speed >= self.rated_speed:
            raise ConfigError("min_speed_rpm", self.min_speed * 30 / math.pi,
                              f"< rated_speed_rpm ({self.rated_speed * 30 / math.pi:.4g} rpm)")
        if len(self.min_pitch) != len(self.min_pitch_wind) or len(self.min_pitch) < 1:
            raise ConfigError("min_pitch_deg", len(self.min_pitch), f"{len(self.min_pitch_wind)} values")
        if np.any(np.diff(self.min_pitch_wind) <= 0):
            raise ConfigError("min_pitch_wind", self.min_pitch_wind, "strictly increasing wind speeds")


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
    w = p.rated_speed * np.cbrt(np.maximum(np.asarray(power_setpoint, float), 0.0))
    return np.clip(w, p.min_speed, p.rated_speed)


def schedule_for(p: BaselineParams, efficiency: float, power_setpoint: float = 1.0,
                 strategy: str = "torque") -> Schedule:
    """The steady schedule this controller settles to at a constant power set-point."""
    if strategy not in DERATING_STRATEGIES:
        raise ConfigError("strategy", strategy, f"one of {DERATING_STRATEGIES}")
    power = power_setpoint * p.rated_power
    rated = p.rated_speed if strategy == "torque" else float(derated_speed(p, power_setpoint))
    return Schedule(p.min_speed, rated, power, p.optimal_gain, p.min_pitch_wind, p.min_pitch)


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
        omega_pos = np.maximum(omega, 1e-3)
        min_pitch = self._min_pitch(self.wind_filter.step(signals["hub_wind_speed"]))
        power_ref = p_sp * p.rated_power
        rated = p.rated_speed if self.strategy == "torque" else derated_speed(p, p_sp)

        # torque: PI on the speed error, clamped by the region's limits (anti-windup by clamping)
        q_opt = np.minimum(p.optimal_gain * omega * omega, p.max_generator_torque)
        q_cap = np.minimum(power_ref / (self.efficiency * omega_pos), p.max_generator_torque)
        near_min = omega < 0.5 * (p.min_speed + rated)
        lo = np.where(near_min, 0.0, np.minimum(q_opt, q_cap))
        hi = np.where(near_min, np.minimum(q_opt, q_cap), q_cap)
        err_q = omega - np.where(near_min, p.min_speed, rated)
        self.torque_int = np.clip(self.torque_int + p.torque_ki * err_q * dt, lo, hi)
        torque = self.torque_rate.step(np.clip(self.torque_int + p.torque_kp * err_q, lo, hi))

        # pitch: gain-scheduled PI on the speed error above the speed reference
        theta = self.pitch_filter.step(signals["pitch"])
        schedule = gain / (1.0 + theta / p.gain_kk1 + theta * theta / p.gain_kk2)
        err_p = omega - rated
        self.pitch_int = np.clip(self.pitch_int + p.pitch_ki * schedule * err_p * dt, min_pitch, p.max_pitch)
        demand = np.clip(self.pitch_int + p.pitch_kp * schedule * err_p, min_pitch, p.max_pitch)
        self._write(signals, self.pitch_rate.step(demand), torque, omega, min_pitch)
