"""Rotor-effective wind speed from the torque balance (a second U_eff estimate).

Q_aero = J dOmega/dt + N Q_g (generator torque Q_g at the high-speed shaft, gearbox ratio N) and
Q_aero = C_q(beta, lambda) rho A R U^2 / 2 with lambda = Omega R / U, so
C_q / lambda^2 = 2 Q_aero / (rho A R^3 Omega^2), inverted with the C_q / lambda^2 table.
"""

from __future__ import annotations

import numpy as np

from tlac_core.estimation.tables import EstimatorTables

__all__ = ["torque_balance_wind_speed"]


def torque_balance_wind_speed(tables: EstimatorTables, omega: np.ndarray, omega_dot: np.ndarray,
                              generator_torque_hss: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """U_eff [m/s] (n,) from rotor speed [rad/s], its rate [rad/s^2], the generator torque at the
    high-speed shaft [N m] and the collective pitch [rad]."""
    om = np.maximum(omega, 0.05)
    q_aero = tables.inertia * omega_dot + tables.gearbox_ratio * generator_torque_hss
    r = tables.tip_radius
    g = 2.0 * q_aero / (tables.rho * tables.area * r**3 * om * om)
    return om * r / tables.torque(pitch, g)
