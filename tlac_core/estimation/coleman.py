"""Coleman (multi-blade) transform between blade-equivalent wind speeds and the rotor average.

DESIGN.md section 3: U_b,i = U_eff - delta_h R sin(psi_i) + delta_v R cos(psi_i), psi_i = phi +
2 pi (i - 1) / 3, and its inverse [U_eff, delta_v, delta_h] = Q [U_b,1, U_b,2, U_b,3] with
Q = 2 / (3 R) [[R/2, R/2, R/2], [cos psi_i], [-sin psi_i]]. Blade 1 up at phi = 0, azimuth
increasing clockwise seen from upwind; y positive to the left, z up. ``radius`` is the radius at
which the blade-equivalent speed acts, measured from the rotor centre.
"""

from __future__ import annotations

import numpy as np

__all__ = ["coleman", "inverse_coleman", "blade_azimuths"]

_OFFSETS = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


def blade_azimuths(azimuth: np.ndarray) -> np.ndarray:
    """psi_i (n, 3) [rad] of the three blades for rotor azimuth (n,)."""
    return np.asarray(azimuth)[..., None] + _OFFSETS


def coleman(u_b: np.ndarray, azimuth: np.ndarray, radius) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(U_eff [m/s], delta_v [1/s], delta_h [1/s]) from U_b (..., 3) [m/s]."""
    psi = blade_azimuths(azimuth)
    scale = 2.0 / (3.0 * np.asarray(radius))
    u_eff = np.mean(u_b, axis=-1)
    delta_v = scale * np.sum(np.cos(psi) * u_b, axis=-1)
    delta_h = -scale * np.sum(np.sin(psi) * u_b, axis=-1)
    return u_eff, delta_v, delta_h


def inverse_coleman(u_eff, delta_v, delta_h, azimuth, radius) -> np.ndarray:
    """U_b (..., 3) [m/s] of the linear inflow (U_eff, delta_v, delta_h) at ``radius`` [m]."""
    psi = blade_azimuths(azimuth)
    r = np.asarray(radius)[..., None]
    return (np.asarray(u_eff)[..., None] - np.asarray(delta_h)[..., None] * r * np.sin(psi)
            + np.asarray(delta_v)[..., None] * r * np.cos(psi))
