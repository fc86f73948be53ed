"""One blade element against an independent blade-element-momentum solution.

The reference solves the classical steady balance for the axial and tangential induction factors
(a, a') with scipy, from the textbook equations (Hansen, *Aerodynamics of Wind Turbines*, 2nd ed.,
ch. 6 and 10), not from the code's helpers:

- inflow angle phi = atan2(V (1 - a), Omega r (1 + a')), angle of attack phi - twist - pitch,
  cl from the airfoil's own polar (numpy interpolation of the definition's points);
- Prandtl's tip and hub loss F = (2/pi) acos(exp(-B (R - r) / (2 r sin phi)))
  x (2/pi) acos(exp(-B (r - r_hub) / (2 r_hub sin phi)));
- momentum with Glauert's high-induction correction in Spera's form, C_T = 4 a F (1 - a) up to
  a_c = 1/3 and 4 F (a_c^2 + (1 - 2 a_c) a) above; the annulus balance uses the lift alone (the
  induced velocity of the unsteady BEM, Hansen ch. 10):
  B L cos phi = 4 pi rho r F V V_m a, B L sin phi = 4 pi rho r F V_m a' Omega r, with the momentum
  speed V_m = sqrt(V_inplane^2 + (V C_T / (4 a F))^2).

At the reference solution the element must return induced velocities equal to a V and
a' Omega r (its quasi-steady induction is the fixed point) and the forces of that flow.
"""

import math

import numpy as np
import pytest
from scipy.optimize import root

from tlac_core.turbine import aero

RHO, B = 1.225, 3
TIP, HUB = 89.166, 2.8
A_C = 1.0 / 3.0


def _polar(turbine, thickness):
    foil = next(a for a in turbine.airfoils if abs(a.relative_thickness - thickness) < 1e-6)
    return np.asarray(foil.aoa), np.asarray(foil.cl), np.asarray(foil.cd)


def _prandtl(r, sin_phi):
    f_tip = 0.5 * B * (TIP - r) / (r * sin_phi)
    f_hub = 0.5 * B * (r - HUB) / (HUB * sin_phi)
    return (2 / math.pi) ** 2 * math.acos(math.exp(-f_tip)) * math.acos(math.exp(-f_hub))


def _thrust_coefficient(a, f):
    return 4 * a * f * (1 - a) if a <= A_C else 4 * f * (A_C**2 + (1 - 2 * A_C) * a)


def _reference(polar, v, omega, r, chord, twist, pitch, v_inplane=0.0):
    aoa_pts, cl_pts, cd_pts = polar

    def flow(a, ap):
        un, ut = v * (1 - a), omega * r * (1 + ap)
        phi = math.atan2(un, ut)
        alpha = phi - twist - pitch
        cl, cd = np.interp(alpha, aoa_pts, cl_pts), np.interp(alpha, aoa_pts, cd_pts)
        w2 = un * un + ut * ut
        return phi, alpha, 0.5 * RHO * w2 * chord * cl, 0.5 * RHO * w2 * chord * cd

    def residual(z):
        a, ap = z
        phi, _, lift, _ = flow(a, ap)
        f = _prandtl(r, math.sin(phi))
        v_m = math.hypot(v_inplane, v * _thrust_coefficient(a, f) / (4 * a * f))
        scale = 4 * math.pi * RHO * r * f * v_m
        return [B * lift * math.cos(phi) - scale * a * v, B * lift * math.sin(phi) - scale * ap * omega * r]

    sol = root(residual, [0.3, 0.005], method="hybr", options={"xtol": 1e-13})
    assert sol.success, sol.message
    a, ap = sol.x
    phi, alpha, lift, drag = flow(a, ap)
    return {"a": a, "ap": ap, "phi": phi, "aoa": alpha, "F": _prandtl(r, math.sin(phi)),
            "p_n": lift * math.cos(phi) + drag * math.sin(phi), "p_t": lift * math.sin(phi) - drag * math.cos(phi)}


# name: (wind [m/s], rotor speed [rad/s], radius [m], chord [m], twist [deg], pitch [deg],
#        in-plane wind [m/s], what the case exercises)
CASES = {
    "mid_span": (8.0, 0.673, 55.3, 4.27, 1.87, 1.0, 0.0, lambda s: 0.25 < s["a"] < A_C and s["F"] > 0.99),
    "high_induction": (7.0, 1.005, 75.6, 1.5, -1.63, 0.0, 0.0, lambda s: 0.4 < s["a"] < 0.5),
    "tip_loss": (8.0, 0.673, 88.6, 1.0, -3.4, 0.0, 0.0, lambda s: s["F"] < 0.4 and s["a"] > A_C),
    "hub_loss": (8.0, 1.005, 3.6, 2.0, 30.0, 0.0, 0.0, lambda s: s["F"] < 0.7 and s["a"] > 0.05),
    "yawed": (8.0, 0.673, 55.3, 4.27, 1.87, 0.0, 1.5, lambda s: 0.25 < s["a"] < A_C),
}


@pytest.mark.parametrize("name", list(CASES))
def test_element_induction_and_forces_match_a_reference_bem_solution(turbine, name):
    """The element's quasi-steady induced velocities at the reference solution reproduce it
    (to 1e-6 relative), and so do its inflow angle, angle of attack and forces, on the 24.1 %
    FFA-W3-241 polar of the definition, in the regimes named by the case."""
    v, omega, r, chord, twist_deg, pitch_deg, v_ip, regime = CASES[name]
    twist, pitch = math.radians(twist_deg), math.radians(pitch_deg)
    polar = _polar(turbine, 0.241)
    ref = _reference(polar, v, omega, r, chord, twist, pitch, v_ip)
    assert regime(ref), ref
    step = math.radians(0.5)
    grid = -math.pi + step * np.arange(round(2 * math.pi / step) + 1)
    cl_row, cd_row = np.interp(grid, polar[0], polar[1]), np.interp(grid, polar[0], polar[2])
    w_n, w_t = ref["a"] * v, ref["ap"] * omega * r
    p_n, p_t, wqs_n, wqs_t, phi, aoa = aero.element_loads(
        v, omega * r, v_ip, w_n, w_t, pitch, twist, chord, r, cl_row, cd_row, step, B, TIP, HUB, RHO)
    assert phi == pytest.approx(ref["phi"], rel=1e-9)
    assert aoa == pytest.approx(ref["aoa"], rel=1e-9)
    assert wqs_n == pytest.approx(w_n, rel=1e-6)
    assert wqs_t == pytest.approx(w_t, rel=1e-6)
    assert p_n == pytest.approx(ref["p_n"], rel=1e-6)
    assert p_t == pytest.approx(ref["p_t"], rel=1e-6)


def test_prandtl_factor_limits():
    """F is about 1 mid-span, falls to 0 at the tip and hub (floored at 1e-3), and the hub factor
    alone is (2/pi) acos(exp(-1)) = 0.7602 where B (r - r_hub) / (2 r_hub sin phi) = 1."""
    assert aero.prandtl_loss(3, 45.0, TIP, HUB, 0.1) == pytest.approx(1.0, abs=1e-6)
    assert aero.prandtl_loss(3, TIP, TIP, HUB, 0.2) == pytest.approx(1e-3)
    r = HUB + 2 * HUB * 0.5 / 3  # f_hub = 1 at sin phi = 0.5
    assert aero.prandtl_loss(3, r, TIP, HUB, 0.5) == pytest.approx(0.7602, abs=1e-4)


def test_prandtl_factor_table_matches_the_closed_form():
    """The tabulated factor is (2/pi) acos(exp(-g)) to 2e-11 over the tabulated range, dense near
    g = 0 where it rises like sqrt(g), and at the grid's end; beyond g = 25 it is 1."""
    g = np.concatenate([np.linspace(0.0, 25.0, 200_001)[:-1], np.geomspace(1e-14, 1e-2, 2_000),
                        [np.nextafter(25.0, 0.0)]])
    exact = np.maximum((2.0 / np.pi) * np.arccos(np.exp(-g)), 1e-3)
    table = np.array([aero.loss_factor(x, 99.0) for x in g])
    assert np.max(np.abs(table - exact)) < 2e-11
    assert aero.loss_factor(30.0, 40.0) == 1.0
    # the product of tip and hub factors, through the exponents of the element's geometry
    r, s = 20.0, 0.3
    g_tip, g_hub = 1.5 * (TIP - r) / (r * s), 1.5 * (r - HUB) / (HUB * s)
    assert g_tip < 25.0
    expected = (2.0 / np.pi) * np.arccos(np.exp(-g_tip)) * (1.0 if g_hub >= 25.0 else
                                                             (2.0 / np.pi) * np.arccos(np.exp(-g_hub)))
    assert aero.prandtl_loss(3, r, TIP, HUB, s) == pytest.approx(expected, abs=2e-11)


def test_inflow_angle_is_atan2():
    """The polynomial inflow angle equals libm's atan2 within 1e-14 rad in every octant, at the
    octants' edges (|un| = |ut|, zeros, signed zeros) and for tiny and huge magnitudes."""
    rng = np.random.default_rng(7)
    angles = np.concatenate([rng.uniform(-np.pi, np.pi, 200_000), np.arange(-8, 9) * np.pi / 4])
    radii = np.concatenate([rng.lognormal(0.0, 3.0, angles.size - 17), np.ones(17)])
    un, ut = radii * np.sin(angles), radii * np.cos(angles)
    err = max(abs(aero.inflow_angle(a, b) - math.atan2(a, b)) for a, b in zip(un, ut, strict=True))
    assert err < 1e-14
    for a, b in [(0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 0.0),
                 (3.0, 3.0), (-3.0, -3.0), (1e-300, 1e300), (1e300, -1e-300)]:
        assert aero.inflow_angle(a, b) == pytest.approx(math.atan2(a, b), abs=1e-14), (a, b)
