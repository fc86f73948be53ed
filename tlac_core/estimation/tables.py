"""Inverse aerodynamic tables for wind-speed estimation, built from our own BEM tables.

Thrust balance of one blade: M_oop = C_n(beta, lambda) rho U^2 A R_eq / (2 N_b) with the blade
normal-force coefficient C_n = C_t / cos(cone) (C_t is along the shaft) and lambda = Omega R / U.
Writing U = Omega R / lambda gives C_n / lambda^2 = 2 N_b M_oop / (rho A R_eq Omega^2 R^2): for a
known pitch the left side decreases monotonically with lambda in the operating range, so a table
of lambda over (pitch, C_n / lambda^2) inverts the relation with one interpolation per sample
(no root finding). The torque balance Q = C_q rho U^2 A R / 2 inverts the same way in
C_q / lambda^2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tlac_core._jit import njit
from tlac_core.turbine.steady import CoefficientTables

__all__ = ["InverseTable", "inverse_table", "interp_uniform_2d", "EstimatorTables", "estimator_tables"]


@dataclass(frozen=True, eq=False)
class InverseTable:
    """lambda(pitch, g) on a uniform grid: ``tsr[i, j]`` at ``pitch0 + i dpitch`` and ``g0 + j dg``."""

    tsr: np.ndarray  #: (n_pitch, n_g)
    pitch0: float  #: [rad]
    dpitch: float  #: [rad]
    g0: float
    dg: float

    def __call__(self, pitch: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Tip-speed ratio for pitch [rad] and g = C / lambda^2 (clamped to the table)."""
        return interp_uniform_2d(self.tsr, (pitch - self.pitch0) / self.dpitch, (g - self.g0) / self.dg)


def interp_uniform_2d(table: np.ndarray, fi: np.ndarray, fj: np.ndarray) -> np.ndarray:
    """Bilinear interpolation at fractional indices (fi, fj), clamped to the table edges."""
    fi, fj = np.broadcast_arrays(np.asarray(fi, float), np.asarray(fj, float))
    out = np.empty(fi.shape)
    _bilinear(table, np.ascontiguousarray(fi).ravel(), np.ascontiguousarray(fj).ravel(), out.reshape(-1))
    return out


@njit(cache=True, nogil=True)
def _bilinear(table, fi, fj, out):
    # compiled: called every step of the simulation for every blade (numpy spent ~40 us per
    # call on the fancy indexing of a few hundred points)
    ni, nj = table.shape
    for k in range(fi.size):
        x = min(max(fi[k], 0.0), ni - 1.000001)
        y = min(max(fj[k], 0.0), nj - 1.000001)
        i, j = int(x), int(y)
        a, b = x - i, y - j
        out[k] = ((1 - a) * ((1 - b) * table[i, j] + b * table[i, j + 1])
                  + a * ((1 - b) * table[i + 1, j] + b * table[i + 1, j + 1]))


def inverse_table(tables: CoefficientTables, coefficient: np.ndarray, tsr_range=(2.0, 16.0),
                  n_g: int = 400) -> InverseTable:
    """Invert ``coefficient`` (n_pitch, n_tsr) / lambda^2 per pitch row over ``tsr_range``.

    Each row is made monotone (running minimum from low lambda) so the inverse is single-valued;
    outside a row's range the extreme tip-speed ratios are returned.
    """
    keep = (tables.tsr >= tsr_range[0]) & (tables.tsr <= tsr_range[1])
    tsr = tables.tsr[keep]
    g = coefficient[:, keep] / tsr[None, :] ** 2
    g = np.minimum.accumulate(g, axis=1)  # decreasing in lambda
    g_lo, g_hi = float(np.min(g)), float(np.max(g))
    grid = np.linspace(g_lo, g_hi, n_g)
    out = np.empty((g.shape[0], n_g))
    for i, row in enumerate(g):
        # np.interp needs increasing x: reverse; flat stretches keep the smallest lambda
        x, idx = np.unique(row[::-1], return_index=True)
        out[i] = np.interp(grid, x, tsr[::-1][idx])
    pitch = tables.pitch
    dp = float(pitch[1] - pitch[0])
    if not np.allclose(np.diff(pitch), dp):
        raise ValueError("the coefficient tables need a uniform pitch grid")
    return InverseTable(out, float(pitch[0]), dp, g_lo, (g_hi - g_lo) / (n_g - 1))



@dataclass(frozen=True, eq=False)
class EstimatorTables:
    """Everything the estimator knows about the turbine (from the model's steady state)."""

    thrust: InverseTable  #: lambda(pitch, C_n / lambda^2), C_n = C_t / cos(cone)
    torque: InverseTable  #: lambda(pitch, C_q / lambda^2)
    r_eq_wind: np.ndarray  #: wind speeds of the R_eq curve [m/s]
    r_eq: np.ndarray  #: equivalent radius from the blade root [m]
    tip_radius: float  #: R [m]
    hub_radius: float  #: [m]
    rho: float  #: air density [kg/m^3]
    n_blades: int
    inertia: float  #: rotor + generator inertia at the low-speed shaft [kg m^2]
    gearbox_ratio: float

    @property
    def area(self) -> float:
        return float(np.pi * self.tip_radius**2)

    def equivalent_radius(self, wind_speed) -> np.ndarray:
        """R_eq from the blade root [m] at (estimated) wind speeds [m/s], held beyond the curve."""
        return np.interp(wind_speed, self.r_eq_wind, self.r_eq)


def estimator_tables(model, schedule, cache_dir=None) -> EstimatorTables:
    """Tables of ``model`` (a TurbineModel): inverse thrust and torque tables from its BEM
    coefficient tables, and R_eq(U) along its steady operating curve under ``schedule``."""
    from tlac_core.turbine.steady import coefficient_tables, operating_points

    tables = coefficient_tables(model, cache_dir=cache_dir)
    op = operating_points(model, schedule, np.arange(4.0, 25.01, 1.0), cache_dir)
    t = model.turbine
    return EstimatorTables(
        thrust=inverse_table(tables, tables.ct / model.cos_cone),
        torque=inverse_table(tables, tables.cq, tsr_range=(3.5, 16.0)),
        r_eq_wind=op.wind_speed, r_eq=op.r_eq, tip_radius=model.el.tip_radius, hub_radius=model.el.hub_radius,
        rho=model.rho, n_blades=t.rotor.number_of_blades, inertia=model.sc.inertia,
        gearbox_ratio=t.drivetrain.gearbox_ratio,
    )
