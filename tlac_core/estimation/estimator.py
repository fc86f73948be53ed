"""The rotor-averaged wind-condition estimator as an engine stage (run every step, batched).

Per step: blade-equivalent wind speeds from the three blade-root out-of-plane moments (thrust
balance), the Coleman transform into U_eff, delta_v, delta_h at the equivalent radius, the
calibration (offsets, and a gain and phase on the shear pair), and a second U_eff from the
torque balance. The same functions run offline on stored runs (:func:`estimate_offline`).
"""

from __future__ import annotations

import numpy as np

from tlac_core.control import filters
from tlac_core.control.stage import Signals
from tlac_core.estimation.blade_wind import blade_wind_speed
from tlac_core.estimation.calibration import EstimatorConfig
from tlac_core.estimation.coleman import coleman
from tlac_core.estimation.tables import EstimatorTables
from tlac_core.estimation.torque_balance import torque_balance_wind_speed
from tlac_core.turbine.sensors import Channel

__all__ = ["WindEstimator", "estimate_offline", "ESTIMATE_CHANNELS"]

ESTIMATE_CHANNELS = {
    "est_u_eff": Channel("m/s", "estimated rotor-averaged wind speed (thrust balance, calibrated)"),
    "est_delta_v": Channel("1/s", "estimated vertical shear, positive when the wind grows upwards (calibrated)"),
    "est_delta_h": Channel("1/s", "estimated horizontal shear, positive when the wind grows to +y (calibrated)"),
    "est_u_eff_raw": Channel("m/s", "estimated rotor-averaged wind speed before calibration"),
    "est_delta_v_raw": Channel("1/s", "estimated vertical shear before calibration"),
    "est_delta_h_raw": Channel("1/s", "estimated horizontal shear before calibration"),
    "est_u_eff_torque": Channel("m/s", "rotor-effective wind speed from the torque balance"),
    "est_blade_wind_1": Channel("m/s", "blade-equivalent wind speed of blade 1"),
    "est_blade_wind_2": Channel("m/s", "blade-equivalent wind speed of blade 2"),
    "est_blade_wind_3": Channel("m/s", "blade-equivalent wind speed of blade 3"),
}


def _raw_estimates(tables: EstimatorTables, moop, pitch, omega, azimuth, wind_for_radius):
    """Thrust balance + Coleman transform: raw (U_eff, delta_v, delta_h) and U_b."""
    r_eq = tables.equivalent_radius(wind_for_radius)
    u_b = blade_wind_speed(tables, moop, pitch, omega, r_eq)
    u, dv, dh = coleman(u_b, azimuth, r_eq + tables.hub_radius)  # radius from the rotor centre
    return u, dv, dh, u_b


class WindEstimator:
    """Engine stage. Reads ``blade_root_moop_1..3``, ``pitch``, ``rotor_speed``, ``azimuth``,
    ``generator_torque`` (HSS) and, at reset, ``hub_wind_speed``; writes :data:`ESTIMATE_CHANNELS`."""

    outputs = ESTIMATE_CHANNELS

    def __init__(self, tables: EstimatorTables, config: EstimatorConfig):
        self.tables = tables
        self.config = config

    def reset(self, signals: Signals, dt: float) -> None:
        n = signals["rotor_speed"].shape[0]
        self.wind_filter = filters.LowPass1(self.config.wind_filter_time, dt, n)
        self.wind_filter.reset(signals["hub_wind_speed"])
        self.speed_filter = filters.lowpass2(self.config.acceleration_filter_frequency, 0.7, dt, n)
        self.speed_filter.reset(signals["rotor_speed"])
        self.last_speed = np.array(signals["rotor_speed"], float)
        self.dt = dt
        self.step(signals)

    def step(self, signals: Signals) -> None:
        moop = np.stack([signals[f"blade_root_moop_{i}"] for i in (1, 2, 3)], axis=-1)
        u_f = self.wind_filter.y
        u, dv, du_h, u_b = _raw_estimates(self.tables, moop, signals["pitch"], signals["rotor_speed"],
                                          signals["azimuth"], u_f)
        self.wind_filter.step(u)
        omega_f = self.speed_filter.step(signals["rotor_speed"])
        omega_dot = (omega_f - self.last_speed) / self.dt
        self.last_speed = omega_f
        signals["est_u_eff"], signals["est_delta_v"], signals["est_delta_h"] = self.config.apply(u_f, u, dv, du_h)
        signals["est_u_eff_raw"] = u
        signals["est_delta_v_raw"] = dv
        signals["est_delta_h_raw"] = du_h
        signals["est_u_eff_torque"] = torque_balance_wind_speed(
            self.tables, omega_f, omega_dot, signals["generator_torque"], signals["pitch"])
        for i in range(3):
            signals[f"est_blade_wind_{i + 1}"] = u_b[:, i]


def estimate_offline(tables: EstimatorTables, config: EstimatorConfig, channels: dict[str, np.ndarray],
                     dt: float) -> dict[str, np.ndarray]:
    """Run the estimator over stored channels (each (n, n_t) or (n_t,)) sampled every ``dt`` [s]
    (the filters see the stored rate, so results differ slightly from the online stage)."""
    names = ["blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3", "pitch", "rotor_speed",
             "azimuth", "generator_torque", "hub_wind_speed"]
    data = {k: np.atleast_2d(np.asarray(channels[k], float)) for k in names}
    n, n_t = data["pitch"].shape
    est = WindEstimator(tables, config)
    out = {k: np.empty((n, n_t)) for k in ESTIMATE_CHANNELS}
    for k in range(n_t):
        sig = {name: data[name][:, k] for name in names}
        est.reset(sig, dt) if k == 0 else est.step(sig)
        for name in out:
            out[name][:, k] = sig[name]
    return out
