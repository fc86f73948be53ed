"""Blade element momentum aerodynamics with dynamic inflow, a blade's elements at a time.

Per element: inflow angle from the local normal and tangential relative speeds (with the induced
velocities), angle of attack from twist and pitch, cl/cd from thickness-blended polars on a
uniform angle grid, Prandtl tip and hub loss, the quasi-steady induced velocities of the momentum
balance with Glauert's high-induction correction (Hansen, *Aerodynamics of Wind Turbines*,
ch. 10), and Øye's two-stage dynamic-inflow filter that relaxes the induced velocities towards
their quasi-steady values.

The element physics is written once, as numba-compiled functions over a blade's elements
(:func:`blade_loads`, in passes the processor can overlap), and called from the batched kernels
of :mod:`tlac_core.turbine.model` (time domain) and :mod:`tlac_core.turbine.steady` (operating
points and coefficient tables). numba is used because the hot loop evaluates 36 cases x 3 blades
x ~18 elements about 56,000 times per 700 s run; with numpy each evaluation costs ~0.4 ms of pure
call overhead, five times the arithmetic. Prandtl's factor comes from a table (error below 1e-11)
and the inflow angle from a polynomial (1e-14 rad): libm's exp, acos and atan2, a call each per
element, were half of an element's time.

Sign conventions: the normal direction is downwind (thrust-wise, out of the coned rotor plane);
the tangential direction is the direction of blade motion. ``p_n`` > 0 pushes the blade downwind,
``p_t`` > 0 drives the rotor. Induced velocities ``w_n`` (> 0 slows the normal flow) and ``w_t``
(> 0 adds to the tangential relative speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tlac_core._hermite import hermite
from tlac_core._jit import njit
from tlac_core.turbine.definition import TurbineDefinition

__all__ = [
    "BladeElements",
    "discretise_blade",
    "polar_lookup",
    "prandtl_loss",
    "loss_exponents",
    "loss_factor",
    "inflow_angle",
    "glauert_factor",
    "element_loads",
    "blade_loads",
    "LOAD_ROWS",
    "N_LOAD_ROWS",
    "OYE_K",
    "oye_time_constant",
]

#: Øye's weighting of the quasi-steady induction's rate in the first filter stage.
OYE_K = 0.6
#: Glauert's correction applies above this axial induction factor.
A_CRITICAL = 1.0 / 3.0

jit = njit(cache=True, fastmath=False, nogil=True, error_model="numpy")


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
def loss_exponents(n_blades, r, tip, hub, sin_phi):
    """The exponents g of Prandtl's tip and hub factors (2/pi) acos(exp(-g)) at radius ``r`` [m]:
    B (R - r) / (2 r sin phi) and B (r - r_hub) / (2 r_hub sin phi)."""
    s = max(abs(sin_phi), 1e-3)
    return 0.5 * n_blades * (tip - r) / (r * s), 0.5 * n_blades * (r - hub) / (max(hub, 1e-3) * s)


def _loss_table(n: int, u_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Prandtl's factor (2/pi) acos(exp(-u^2)) and its slope per grid step at u = 0, h, .. (n + 1) h
    (h = u_max / n): the cubic Hermite table of :func:`_prandtl_factor`. Computed with libm's
    scalar functions (math), which every machine evaluates alike (numpy's vector ones vary by CPU)."""
    h = u_max / n
    f, slope = [], []
    for i in range(n + 2):
        u = i * h
        f.append((2.0 / math.pi) * math.acos(math.exp(-u * u)))
        d = math.sqrt(2.0) if i == 0 else 2.0 * u * math.exp(-u * u) / math.sqrt(-math.expm1(-2.0 * u * u))
        slope.append((2.0 / math.pi) * d * h)  # at u = 0, the limit of the slope
    return np.array(f), np.array(slope)


#: Prandtl's factor on u = sqrt(g) up to g = 25, where it is 1 - 9e-12 (a cubic Hermite table:
#: its interpolation error is below 1e-11, tests/core/turbine/test_aero.py; the closed form costs
#: an exp and an acos, a third of an element's time)
_LOSS_N, _LOSS_U_MAX = 2048, 5.0
_LOSS_F, _LOSS_SLOPE = _loss_table(_LOSS_N, _LOSS_U_MAX)


@jit
def _prandtl_factor(g):
    """(2/pi) acos(exp(-g)) for 0 <= g <= 25, from the table (smooth in u = sqrt(g), which takes
    the square-root rise of the factor at g = 0)."""
    pos = math.sqrt(max(g, 0.0)) * (_LOSS_N / _LOSS_U_MAX)
    i = int(pos)
    return hermite(_LOSS_F[i], _LOSS_SLOPE[i], _LOSS_F[i + 1], _LOSS_SLOPE[i + 1], pos - i)


@jit
def loss_factor(g_tip, g_hub):
    """Prandtl's tip-loss x hub-loss factor F in (0, 1] of the exponents of :func:`loss_exponents`."""
    f = 1.0
    if g_tip < 25.0:  # beyond, exp(-g) < 1.4e-11: the factor is within 9e-12 of 1
        f *= _prandtl_factor(g_tip)
    if g_hub < 25.0:
        f *= _prandtl_factor(g_hub)
    return max(f, 1e-3)


@jit
def prandtl_loss(n_blades, r, tip, hub, sin_phi):
    """Prandtl's tip-loss x hub-loss factor F in (0, 1] at radius ``r`` [m]."""
    g_tip, g_hub = loss_exponents(n_blades, r, tip, hub, sin_phi)
    return loss_factor(g_tip, g_hub)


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


#: Chebyshev coefficients of atan(sqrt(t)) / sqrt(t) on t in [0, 1] (interpolated at 17 points
#: from math.atan; written out so that every machine evaluates the same polynomial)
_ATAN_CHEB = np.array([
    0.8813735870195429, -0.10589292454670585, 0.011135842059405435, -0.0013811950036003847,
    0.00018574297327832916, -2.6215196112678904e-05, 3.82103659391142e-06, -5.699186164974548e-07,
    8.648877754776821e-08, -1.3303383827154827e-08, 2.0685044118812e-09, -3.2448616382392335e-10,
    5.127781341597758e-11, -8.154525002609201e-12, 1.3015233696313468e-12, -2.0899452065986465e-13,
    3.051251844373616e-14])


@jit
def inflow_angle(un, ut):
    """atan2(un, ut) [rad] within 1e-14 (tests/core/turbine/test_aero.py): a polynomial the
    compiler vectorises over the elements, where libm's atan2 is a call per element (a fifth of an
    element's time). The ratio of the smaller to the larger magnitude a in [0, 1] gives
    atan(a) = a p(a^2), then the octant."""
    ay, ax = abs(un), abs(ut)
    hi, lo = max(ay, ax), min(ay, ax)
    a = lo / hi if hi > 0.0 else 0.0
    u = 2.0 * a * a - 1.0
    b1 = 0.0
    b2 = 0.0
    for k in range(_ATAN_CHEB.size - 1, 0, -1):  # Clenshaw
        b1, b2 = 2.0 * u * b1 - b2 + _ATAN_CHEB[k], b1
    r = a * (u * b1 - b2 + _ATAN_CHEB[0])
    if ay > ax:
        r = 0.5 * math.pi - r
    if ut < 0.0:
        r = math.pi - r
    return math.copysign(r, un)


#: rows of :func:`blade_loads`' output: the results, then the passes' scratch rows
LOAD_ROWS = ("p_n", "p_t", "w_n_qs", "w_t_qs", "phi", "aoa")
_COS, _SIN, _SPEED2, _LIFT, _LOSS, _G_HUB = range(6, 12)
N_LOAD_ROWS = 12


@jit
def blade_loads(v_n, v_t, v_inplane, w_n, w_t, pitch, twist, chord, r, cl, cd, step, n_blades, tip, hub, rho,
                out):
    """Forces and quasi-steady induction of a blade's elements (arrays (n_el,); ``cl``, ``cd``
    the element polar tables (n_el, n_aoa)) into ``out`` (N_LOAD_ROWS, n_el), rows LOAD_ROWS.

    ``v_n``, ``v_t``: free relative speeds normal (downwind) and tangential (towards the blade)
    [m/s]; ``v_inplane``: magnitude of the free wind's in-plane part [m/s]; ``w_n``, ``w_t``:
    current induced velocities [m/s]; ``pitch`` (scalar), ``twist`` [rad]; ``chord``, ``r`` [m].
    Gives p_n, p_t [N/m], w_n_qs, w_t_qs [m/s], phi, aoa [rad] with
    W_qs = B L (cos phi, sin phi) / (4 pi rho r F |V0 + f_g n (n.W)|).

    The element chain is long and serial (square roots, the inflow angle, the polar, the loss,
    divisions); it runs as one pass per link over the elements, so that the processor overlaps
    the elements and the arithmetic passes vectorise. Each element's arithmetic is the same in
    the same order as one element at a time: the results are too.
    """
    n_el = v_n.shape[0]
    for e in range(n_el):
        un = v_n[e] - w_n[e]
        ut = v_t[e] + w_t[e]
        speed2 = un * un + ut * ut
        inv = 1.0 / max(math.sqrt(speed2), 1e-6)
        out[_COS, e] = ut * inv
        out[_SIN, e] = un * inv
        out[_SPEED2, e] = speed2
        out[_LIFT, e] = un  # scratch until the lift pass
        out[_LOSS, e] = ut
    for e in range(n_el):
        phi = inflow_angle(out[_LIFT, e], out[_LOSS, e])
        out[4, e] = phi
        out[5, e] = phi - twist[e] - pitch
    for e in range(n_el):
        cl_e, cd_e = polar_lookup(cl[e], cd[e], out[5, e], step)
        q = 0.5 * rho * out[_SPEED2, e] * chord[e]
        lift, drag = q * cl_e, q * cd_e
        cos_phi, sin_phi = out[_COS, e], out[_SIN, e]
        out[0, e] = lift * cos_phi + drag * sin_phi
        out[1, e] = lift * sin_phi - drag * cos_phi
        out[_LIFT, e] = lift
    for e in range(n_el):
        out[_LOSS, e], out[_G_HUB, e] = loss_exponents(n_blades, r[e], tip, hub, out[_SIN, e])
    for e in range(n_el):
        out[_LOSS, e] = loss_factor(out[_LOSS, e], out[_G_HUB, e])
    for e in range(n_el):
        vn = v_n[e]
        vn_safe = vn if abs(vn) >= 0.1 else 0.1
        fg = glauert_factor(max(w_n[e] / vn_safe, 1e-9))
        vn_eff = vn - fg * w_n[e]
        denom = max(math.sqrt(v_inplane[e] * v_inplane[e] + vn_eff * vn_eff), 0.1)
        scale = n_blades * out[_LIFT, e] / (4.0 * math.pi * rho * r[e] * out[_LOSS, e] * denom)
        out[2, e] = scale * out[_COS, e]
        out[3, e] = scale * out[_SIN, e]


@jit
def element_loads(v_n, v_t, v_inplane, w_n, w_t, pitch, twist, chord, r, cl_row, cd_row, step,
                  n_blades, tip, hub, rho):
    """:func:`blade_loads` of one element (scalars, its polar rows ``cl_row``, ``cd_row``):
    returns (p_n, p_t [N/m], w_n_qs, w_t_qs [m/s], phi, aoa [rad])."""
    out = np.empty((N_LOAD_ROWS, 1))
    blade_loads(np.array([v_n]), np.array([v_t]), np.array([v_inplane]), np.array([w_n]), np.array([w_t]), pitch,
                np.array([twist]), np.array([chord]), np.array([r]), cl_row.reshape((1, cl_row.size)),
                cd_row.reshape((1, cd_row.size)), step, n_blades, tip, hub, rho, out)
    return out[0, 0], out[1, 0], out[2, 0], out[3, 0], out[4, 0], out[5, 0]
