"""Blade element momentum aerodynamics with dynamic inflow, one blade element at a time.

Per element: inflow angle from the local normal and tangential relative speeds (with the induced
velocities), angle of attack from twist and pitch, cl/cd from thickness-blended polars on a
uniform angle grid, Prandtl tip and hub loss, the quasi-steady induced velocities of the momentum
balance with Glauert's high-induction correction (Hansen, *Aerodynamics of Wind Turbines*,
ch. 10), and Øye's two-stage dynamic-inflow filter that relaxes the induced velocities towards
their quasi-steady values.

The element physics is written once, as numba-compiled scalar functions, and called from the
batched kernels of :mod:`tlac_core.turbine.model` (time domain) and :mod:`tlac_core.turbine.steady`
(operating points and coefficient tables). numba is used because the hot loop evaluates
36 cases x 3 blades x ~18 elements about 56,000 times per 700 s run; with numpy each evaluation
costs ~0.4 ms of pure call overhead, five times the arithmetic.

Sign conventions: the normal direction is downwind (thrust-wise, out of the coned rotor plane);
the tangential direction is the direction of blade motion. ``p_n`` > 0 pushes the blade downwind,
``p_t`` > 0 drives the rotor. Induced velocities ``w_n`` (> 0 slows the normal flow) and ``w_t``
(> 0 adds to the tangential relative speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from tlac_core.turbine.definition import TurbineDefinition

__all__ = [
    "BladeElements",
    "discretise_blade",
    "polar_lookup",
    "prandtl_loss",
    "glauert_factor",
    "element_loads",
    "OYE_K",
    "oye_time_constant",
]

#: Øye's weighting of the quasi-steady induction's rate in the first filter stage.
OYE_K = 0.6
#: Glauert's correction applies above this axial induction factor.
A_CRITICAL = 1.0 / 3.0

jit = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")


@dataclass(frozen=True, eq=False)
class BladeElements:
    """A blade cut into elements, with polars blended onto each element (arrays (n_el,))."""

    r: np.ndarray  #: element mid-point distance from the rotor centre along the blade [m]
    dr: np.ndarray  #: element length [m]
    chord: np.ndarray  #: [m]
    twist: np.ndarray  #: aerodynamic twist, adds to the angle of attack [rad]
    thickness: np.ndarray  #: relative thickness [-]
    mass: np.ndarray  #: structural mass per length [kg/m]
    mode: np.ndarray  #: first flap mode shape (downwind displacement per unit tip displacement) [-]
    cl_table: np.ndarray  #: lift coefficient on the uniform angle grid, (n_el, n_aoa)
    cd_table: np.ndarray  #: drag coefficient on the uniform angle grid, (n_el, n_aoa)
    aoa_step: float  #: angle step of the tables [rad]; the grid runs from -pi to pi
    hub_radius: float  #: [m]
    tip_radius: float  #: [m]
    n_blades: int

    @property
    def n(self) -> int:
        return self.r.size


def _element_edges(hub: float, tip: float, n: int) -> np.ndarray:
    """Element boundaries, denser towards the tip (half-cosine) where the loads vary most."""
    u = np.linspace(0.0, 1.0, n + 1)
    return hub + (tip - hub) * np.sin(0.5 * np.pi * u)


def _blend_polars(turbine: TurbineDefinition, thickness: np.ndarray, grid: np.ndarray) -> tuple:
    """cl, cd of every element on ``grid``, linear in relative thickness between airfoils."""
    foils = sorted(turbine.airfoils, key=lambda a: a.relative_thickness)
    tc = np.array([a.relative_thickness for a in foils])
    cl = np.array([np.interp(grid, a.aoa, a.cl) for a in foils])
    cd = np.array([np.interp(grid, a.aoa, a.cd) for a in foils])
    if len(foils) == 1:
        return np.repeat(cl, thickness.size, 0), np.repeat(cd, thickness.size, 0)
    j = np.clip(np.searchsorted(tc, thickness) - 1, 0, len(tc) - 2)
    w = np.clip((thickness - tc[j]) / (tc[j + 1] - tc[j]), 0.0, 1.0)[:, None]
    return (1 - w) * cl[j] + w * cl[j + 1], (1 - w) * cd[j] + w * cd[j + 1]


def discretise_blade(turbine: TurbineDefinition, n_elements: int = 18, aoa_step_deg: float = 0.5) -> BladeElements:
    """Cut the blade of ``turbine`` into ``n_elements`` elements and blend their polars.

    Station data are interpolated linearly to element mid-points. The polar grid step
    ``aoa_step_deg`` [deg] reproduces the source polars exactly when their angles lie on it.
    """
    if not 4 <= n_elements <= 200:
        raise ValueError(f"n_elements: got {n_elements}; allowed: 4..200")
    b = turbine.blade
    hub, tip = turbine.rotor.hub_radius, turbine.tip_radius
    edges = _element_edges(max(hub, b.radius[0]), tip, n_elements)
    r = 0.5 * (edges[1:] + edges[:-1])

    def interp(values):
        return np.interp(r, b.radius, values)

    thickness = interp(b.relative_thickness)
    step = math.radians(aoa_step_deg)
    grid = -math.pi + step * np.arange(round(2 * math.pi / step) + 1)
    cl, cd = _blend_polars(turbine, thickness, grid)
    return BladeElements(
        r=r, dr=np.diff(edges), chord=interp(b.chord), twist=interp(b.twist), thickness=thickness,
        mass=interp(b.mass_per_length), mode=interp(b.flap_mode_shape),
        cl_table=np.ascontiguousarray(cl), cd_table=np.ascontiguousarray(cd),
        aoa_step=step, hub_radius=hub, tip_radius=tip, n_blades=turbine.rotor.number_of_blades,
    )


@jit
def polar_lookup(cl_row, cd_row, aoa, step):
    """(cl, cd) of one element at angle of attack ``aoa`` [rad], linear on the uniform grid."""
    a = aoa + math.pi
    while a < 0.0:  # wrap into [0, 2 pi); angles stay within a turn or two of the grid
        a += 2.0 * math.pi
    while a >= 2.0 * math.pi:
        a -= 2.0 * math.pi
    pos = a / step
    i = int(pos)
    if i > cl_row.size - 2:
        i = cl_row.size - 2
    frac = pos - i
    return (cl_row[i] + frac * (cl_row[i + 1] - cl_row[i]), cd_row[i] + frac * (cd_row[i + 1] - cd_row[i]))


@jit
def prandtl_loss(n_blades, r, tip, hub, sin_phi):
    """Prandtl's tip-loss x hub-loss factor F in (0, 1] at radius ``r`` [m]."""
    s = max(abs(sin_phi), 1e-3)
    f = 1.0
    for g in (0.5 * n_blades * (tip - r) / (r * s), 0.5 * n_blades * (r - hub) / (max(hub, 1e-3) * s)):
        if g < 25.0:  # beyond, exp(-g) < 1.4e-11 and the factor is 1 to double precision
            f *= (2.0 / math.pi) * math.acos(math.exp(-g))
    return max(f, 1e-3)


@jit
def glauert_factor(a):
    """Glauert's factor f_g on the induced velocity: 1 up to a = 1/3, then a_c/a (2 - a_c/a)."""
    if a <= A_CRITICAL:
        return 1.0
    x = A_CRITICAL / a
    return x * (2.0 - x)


@jit
def oye_time_constant(a, u0, tip):
    """Øye's first time constant tau1 = 1.1 / (1 - 1.3 a) R / U0 [s] (a clipped to 0..0.5)."""
    a = min(max(a, 0.0), 0.5)
    return 1.1 / (1.0 - 1.3 * a) * tip / max(u0, 1.0)


@jit
def element_loads(v_n, v_t, v_inplane, w_n, w_t, pitch, twist, chord, r, cl_row, cd_row, step,
                  n_blades, tip, hub, rho):
    """Forces and quasi-steady induction of one element.

    ``v_n``, ``v_t``: free relative speeds normal (downwind) and tangential (towards the blade)
    [m/s]; ``v_inplane``: magnitude of the free wind's in-plane part [m/s]; ``w_n``, ``w_t``:
    current induced velocities [m/s]; ``pitch``, ``twist`` [rad]; ``chord``, ``r`` [m].
    Returns (p_n, p_t [N/m], w_n_qs, w_t_qs [m/s], phi, aoa [rad]) with
    W_qs = B L (cos phi, sin phi) / (4 pi rho r F |V0 + f_g n (n.W)|).
    """
    un = v_n - w_n
    ut = v_t + w_t
    speed2 = un * un + ut * ut
    speed = math.sqrt(speed2)
    inv = 1.0 / max(speed, 1e-6)
    cos_phi, sin_phi = ut * inv, un * inv
    phi = math.atan2(un, ut)
    aoa = phi - twist - pitch
    cl, cd = polar_lookup(cl_row, cd_row, aoa, step)
    q = 0.5 * rho * speed2 * chord
    lift, drag = q * cl, q * cd
    p_n = lift * cos_phi + drag * sin_phi
    p_t = lift * sin_phi - drag * cos_phi
    f = prandtl_loss(n_blades, r, tip, hub, sin_phi)
    vn_safe = v_n if abs(v_n) >= 0.1 else 0.1
    fg = glauert_factor(max(w_n / vn_safe, 1e-9))
    vn_eff = v_n - fg * w_n
    denom = max(math.sqrt(v_inplane * v_inplane + vn_eff * vn_eff), 0.1)
    scale = n_blades * lift / (4.0 * math.pi * rho * r * f * denom)
    return p_n, p_t, scale * cos_phi, scale * sin_phi, phi, aoa
