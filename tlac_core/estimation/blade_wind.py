"""Blade-equivalent wind speed from each blade's root out-of-plane moment (thrust balance).

M_oop,i = C_n(beta, lambda_i) rho U_b,i^2 A R_eq / (2 N_b), lambda_i = Omega R / U_b,i, solved with
the inverse table of :mod:`tlac_core.estimation.tables`: g = 2 N_b M / (rho A R_eq Omega^2 R^2)
= C_n / lambda^2, lambda = table(beta, g), U_b = Omega R / lambda. Batched (n, 3).
"""

from __future__ import annotations

import numpy as np

from tlac_core.estimation.tables import EstimatorTables

__all__ = ["blade_wind_speed", "blade_moment"]

_MIN_OMEGA = 0.05  # rad/s: below it the thrust balance carries no information (standstill)


def blade_wind_speed(tables: EstimatorTables, moop: np.ndarray, pitch: np.ndarray, omega: np.ndarray,
                     r_eq: np.ndarray) -> np.ndarray:
    """U_b,i [m/s] (n, 3) from blade-root out-of-plane moments ``moop`` [N m] (n, 3), collective
    pitch [rad] (n,), rotor speed [rad/s] (n,) and equivalent radius [m] (n,)."""
    om = np.maximum(omega, _MIN_OMEGA)[:, None]
    tip_speed = om * tables.tip_radius
    g = (2.0 * tables.n_blades) * moop / (tables.rho * tables.area * r_eq[:, None] * tip_speed * tip_speed)
    tsr = tables.thrust(np.broadcast_to(pitch[:, None], g.shape), g)
    return tip_speed / tsr


def blade_moment(tables: EstimatorTables, u_b: np.ndarray, pitch: np.ndarray, omega: np.ndarray,
                 r_eq: np.ndarray, ct_of) -> np.ndarray:
    """The forward thrust balance: M_oop [N m] for blade wind speeds ``u_b`` (n, 3) with
    ``ct_of(pitch, tsr)`` giving C_n (for round-trip checks)."""
    tsr = omega[:, None] * tables.tip_radius / u_b
    cn = ct_of(np.broadcast_to(pitch[:, None], u_b.shape), tsr)
    return cn * tables.rho * u_b**2 * tables.area * r_eq[:, None] / (2.0 * tables.n_blades)
