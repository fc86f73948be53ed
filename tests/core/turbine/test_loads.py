"""Load channels against hand statics: forces summed as 3D vectors on the turbine geometry.

The geometry here is built independently of the model's kernels, from DESIGN.md section 3 and
the turbine definition: blade 1 up at azimuth 0, a blade point at y = -r sin psi, z = r cos psi;
the cone tilts the blade upwind (-x) about its root, the tilt rotates the rotor about the ground
y axis (rotor end up); the rotor centre is the overhang upwind of the tower axis along the shaft,
at hub height; the main bearing sits downwind of it along the shaft. Element forces p_n (along
the flap normal), p_t (along the blade's motion) come from the model's element output; weights
are the elements' masses, the hub (rotor mass minus blades) and the nacelle. Each test puts the
structure in static equilibrium first (accelerations zero), so no inertia enters.
"""

import math

import numpy as np
import pytest

from tests.support import L, uniform_inflow
from tlac_core.turbine.model import TurbineModel
from tlac_core.turbine.steady import converged_state, operating_points

G = 9.80665  # standard gravity [m/s^2]


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


class Geometry:
    """Hand-built frames and positions of the turbine in ground axes (origin at the tower base)."""

    def __init__(self, turbine):
        rot = turbine.rotor
        self.rot = rot
        self.cone, self.tilt = rot.cone, rot.tilt
        self.shaft = _rot_y(self.tilt) @ np.array([1.0, 0, 0])  # downwind along the shaft
        # rotor centre at hub height, the overhang upwind of the tower axis along the shaft
        self.centre = np.array([-rot.overhang * math.cos(self.tilt), 0.0, rot.hub_height])
        self.bearing = self.centre + rot.main_bearing_distance * self.shaft
        self.shaft_z = _rot_y(self.tilt) @ np.array([0, 0, 1.0])

    def blade(self, psi):
        """(e_b, e_n, e_t): blade axis, flap normal (downwind), direction of motion."""
        # blade 1 up; psi turns it clockwise seen from upwind, i.e. about +x by +psi
        r = _rot_y(self.tilt) @ _rot_x(psi)
        c, s = math.cos(self.cone), math.sin(self.cone)
        return r @ np.array([-s, 0, c]), r @ np.array([c, 0, s]), r @ np.array([0, -1.0, 0])


def _static_equilibrium(model, x, inflow, torque=None):
    """The tower and flap displacements at which the model's accelerations vanish (velocities
    zero; the accelerations are linear in the displacements, so Newton converges at once). The
    generator torque balances the aerodynamic torque so the rotor does not accelerate."""
    x = x.copy()
    cols = [L.TOWER_Q, 4, 5, 6]

    def acc(z):
        q = model.derivatives(z, z[:, L.PITCH], np.zeros(1), inflow).aero_torque if torque is None else torque
        ev = model.derivatives(z, z[:, L.PITCH], q, inflow)
        return np.concatenate([ev.acc_tower, ev.acc_flap[0]]), q

    for _ in range(2):
        a0, _ = acc(x)
        jac = np.empty((4, 4))
        for k, c in enumerate(cols):
            xp = x.copy()
            xp[0, c] += 1e-2
            jac[:, k] = (acc(xp)[0] - a0) / 1e-2
        x[0, cols] -= np.linalg.solve(jac, a0)
    return x, acc(x)[1]


def _evaluate(model, x, inflow, torque):
    elem = np.empty((1, 3, model.n_elements, 4))
    ev = model.derivatives(x, x[:, L.PITCH], torque, inflow, element_out=elem)
    assert np.max(np.abs(ev.acc_flap)) < 1e-9 and abs(ev.acc_tower[0]) < 1e-9 and abs(ev.omega_dot[0]) < 1e-9
    return model.channels(x, ev, torque, x[:, L.PITCH]), elem[0]


def _hand_loads(model, geo, x, elem, omega=0.0):
    """Root moments per blade, shaft moments at the main bearing and the tower-bottom fore-aft
    moment summed by hand from the element forces, the weights and (spinning) the centrifugal
    forces of the deflected blades."""
    el, rot = model.el, geo.rot
    out = {"moop": [], "mip": []}
    m_bearing = np.zeros(3)
    m_base = np.zeros(3)
    weight = np.array([0.0, 0.0, -G])
    for b in range(3):
        psi = x[0, L.AZIMUTH] + 2 * math.pi * b / 3
        e_b, e_n, e_t = geo.blade(psi)
        radial = e_b * math.cos(geo.cone) + e_n * math.sin(geo.cone)  # in the rotor plane, outward
        root = geo.centre + el.hub_radius * e_b
        m_root = np.zeros(3)
        for e in range(el.n):
            p = geo.centre + el.r[e] * e_b
            mass = el.mass[e] * el.dr[e]
            force = (elem[b, e, 0] * e_n + elem[b, e, 1] * e_t) * el.dr[e] + mass * weight
            m_base += np.cross(p, force)  # the rotor loads act on the undeformed geometry
            m_bearing += np.cross(p - geo.bearing, force)
            # centrifugal force of the deflected element (it also moves the root moment's arm)
            dq = x[0, 4 + b] * el.mode[e] * e_n
            f_cf = mass * omega**2 * ((p + dq - geo.centre) @ radial) * radial
            m_root += np.cross(p - root, force) + np.cross(p + dq - root, f_cf)
        out["moop"].append(m_root @ np.cross(e_b, e_n))
        out["mip"].append(m_root @ np.cross(e_b, e_t))
    hub = rot.rotor_mass - 3 * float(np.sum(el.mass * el.dr))
    m_base += np.cross(geo.centre, hub * weight)
    m_bearing += np.cross(geo.centre - geo.bearing, hub * weight)
    m_base += np.cross([rot.nacelle_cog_downwind, 0.0, 0.0], rot.nacelle_mass * weight)
    # P-delta: the rotor and nacelle weights ride on the displaced tower top
    out["tower_base_fa"] = m_base[1] + (rot.rotor_mass + rot.nacelle_mass) * G * x[0, L.TOWER_Q]
    out["shaft_tilt"] = m_bearing[1]
    out["shaft_yaw"] = m_bearing @ geo.shaft_z
    out["shaft_resultant"] = math.hypot(out["shaft_tilt"], out["shaft_yaw"])
    return out


@pytest.fixture(scope="module")
def geo(turbine):
    return Geometry(turbine)


@pytest.fixture(scope="module")
def vacuum_model(turbine):
    return TurbineModel(turbine, air_density=1e-9)


@pytest.mark.parametrize("azimuth_deg", [0.0, 37.0])
def test_parked_rotor_in_uniform_wind_against_hand_sums(model, geo, azimuth_deg):
    """A parked rotor (0 rpm, pitch 0, brake torque holding it) in a uniform 20 m/s wind: every
    blade-root moment, the shaft tilt, yaw and resultant at the main bearing and the
    tower-bottom fore-aft moment equal the hand sums of element forces and weights."""
    x = np.zeros((1, model.layout.size))
    x[0, L.AZIMUTH] = math.radians(azimuth_deg)
    inflow = uniform_inflow(model, [20.0])
    x, brake = _static_equilibrium(model, x, inflow)
    ch, elem = _evaluate(model, x, inflow, brake)
    hand = _hand_loads(model, geo, x, elem)
    assert np.abs(elem[..., 0]).max() > 500.0  # the wind does load the parked blades (N/m)
    scale = max(abs(v) for v in hand["moop"] + hand["mip"])
    for i in range(3):
        assert ch[f"blade_root_moop_{i + 1}"][0] == pytest.approx(hand["moop"][i], abs=1e-6 * scale)
        assert ch[f"blade_root_mip_{i + 1}"][0] == pytest.approx(hand["mip"][i], abs=1e-6 * scale)
    for name in ("shaft_tilt", "shaft_yaw", "shaft_resultant", "tower_base_fa"):
        assert ch[name][0] == pytest.approx(hand[name], abs=1e-6 * scale), name


@pytest.mark.parametrize("azimuth_deg", [0.0, 90.0, 180.0])
def test_gravity_and_centrifugal_root_moments_at_azimuths(vacuum_model, turbine, geo, azimuth_deg):
    """In vacuum at rated speed (1.005 rad/s, held at one azimuth), blade 1's root moments are
    its weight and centrifugal force alone. By hand, with the first moment S = int m (r - r_h) dr:
    out-of-plane gravity g S sin(tilt - cone) blade up (tip leans downwind: bends it downwind),
    g S cos(cone) sin(tilt) horizontal, g S sin(tilt + cone) hanging (pushes the upwind-coned
    tip back downwind), all positive; the cone's centrifugal moment
    Omega^2 cos(cone) sin(cone) int m r (r - r_h) dr > 0 (straightens the blade downwind);
    in-plane gravity 0 blade up and down and +g S cos(tilt) at 90 deg, where blade 1 is on the
    right seen from upwind and falls in its direction of motion (driving)."""
    m, omega = vacuum_model, 1.005
    x = np.zeros((1, m.layout.size))
    x[0, L.AZIMUTH], x[0, L.OMEGA] = math.radians(azimuth_deg), omega
    still = uniform_inflow(m, [0.0])
    x, _ = _static_equilibrium(m, x, still, torque=np.zeros(1))
    ch, elem = _evaluate(m, x, still, np.zeros(1))
    el, tilt, cone = m.el, turbine.rotor.tilt, turbine.rotor.cone
    s1 = float(np.sum(el.mass * (el.r - el.hub_radius) * el.dr))
    gravity_oop = {0.0: math.sin(tilt - cone), 90.0: math.cos(cone) * math.sin(tilt),
                   180.0: math.sin(tilt + cone)}[azimuth_deg] * G * s1
    gravity_ip = {0.0: 0.0, 90.0: G * s1 * math.cos(tilt), 180.0: 0.0}[azimuth_deg]
    inertia = float(np.sum(el.mass * el.r * (el.r - el.hub_radius) * el.dr))
    centrifugal = omega**2 * math.cos(cone) * math.sin(cone) * inertia
    # centrifugal relief of the deflected blade, by hand from the element sum (about 1 %)
    relief = omega**2 * math.cos(cone) ** 2 * x[0, 4] * float(np.sum(el.mass * el.mode * el.r * el.dr))
    assert gravity_oop > 0 and centrifugal > 0
    moop, mip = ch["blade_root_moop_1"][0], ch["blade_root_mip_1"][0]
    assert moop == pytest.approx(gravity_oop + centrifugal - relief, rel=2e-3)
    assert mip == pytest.approx(gravity_ip, abs=1e-6 * G * s1)
    # and all three blades, shaft and tower against the full vector sums
    hand = _hand_loads(m, geo, x, elem, omega)
    for i in range(3):
        assert ch[f"blade_root_moop_{i + 1}"][0] == pytest.approx(hand["moop"][i], rel=2e-3)
        assert ch[f"blade_root_mip_{i + 1}"][0] == pytest.approx(hand["mip"][i], abs=1e-6 * G * s1)
    assert ch["tower_base_fa"][0] == pytest.approx(hand["tower_base_fa"], abs=1e-6 * G * s1)


@pytest.mark.parametrize("wind_speed", [8.0, 11.4, 16.0])
def test_tower_base_moment_of_an_operating_point(model, schedule, geo, turbine, wind_speed):
    """At a steady operating point (structure at rest in equilibrium), the tower-bottom moment is
    the steady solver's thrust along the shaft times its lever arm about the base
    (hub height x cos(tilt) - overhang x cos(tilt) sin(tilt)), plus the overhang moment of the
    rotor and nacelle weights (nacelle 2.687 m downwind, hub and coned blades upwind) and the
    P-delta moment of the displaced top mass: within 0.6 %, the rotor's aerodynamic tilt moment
    about its centre (once-per-revolution loads from the in-plane wind of the tilted rotor), left
    out of this formula, is measured at 0.07-0.43 %. With the element forces summed by hand the
    match is exact."""
    op = operating_points(model, schedule, [wind_speed])
    rot, el = turbine.rotor, model.el
    values = []
    for azimuth in (0.0, math.pi / 3):
        x = converged_state(model, wind_speed, op.rotor_speed, op.pitch, azimuth=azimuth)
        inflow = uniform_inflow(model, [wind_speed])
        x, q = _static_equilibrium(model, x, inflow)
        ch, elem = _evaluate(model, x, inflow, q)
        hand = _hand_loads(model, geo, x, elem, op.rotor_speed[0])
        assert ch["tower_base_fa"][0] == pytest.approx(hand["tower_base_fa"], rel=1e-9)
        values.append((ch["tower_base_fa"][0], x[0, L.TOWER_Q]))
    moment, q_t = np.mean(values, axis=0)
    arm = geo.centre[2] * math.cos(rot.tilt) + geo.centre[0] * math.sin(rot.tilt)  # (p x e_shaft)_y
    blades_x = sum(geo.blade(2 * math.pi * b / 3)[0][0] for b in range(3)) * float(np.sum(el.mass * el.r * el.dr))
    weights = G * (rot.nacelle_mass * rot.nacelle_cog_downwind + rot.rotor_mass * geo.centre[0] + blades_x)
    expected = op.thrust[0] * arm + weights + (rot.rotor_mass + rot.nacelle_mass) * G * q_t
    assert weights < 0  # the overhanging rotor outweighs the nacelle behind the tower
    assert moment == pytest.approx(expected, rel=6e-3)
    assert moment > 0.8 * op.thrust[0] * rot.hub_height  # thrust dominates in operation


@pytest.mark.slow
def test_shaft_moments_under_imposed_shear_have_design_signs(model):
    """A rotor spinning at 8 rpm in 10 m/s with an imposed linear shear u = U + delta_h y +
    delta_v z (y left, z up; DESIGN.md section 3), the wind given at the moving element positions:
    delta_v > 0 loads the upper half more, pushing it downwind: shaft tilt (about +y) > 0;
    delta_h > 0 loads the left (+y) half more: shaft yaw (about +z) < 0. The once-per-revolution
    lag of the blade loads turns the moment vector by less than 30 deg, and the rotor's symmetry
    makes the responses to the two shears equal in size (within 5 %), revolution-averaged and
    relative to the same rotor without shear."""
    u0, shear, omega = 10.0, 0.03, 8.0 * math.pi / 30
    cases = [(0.0, 0.0), (shear, 0.0), (0.0, shear)]  # (delta_v, delta_h)
    dv = np.array([c[0] for c in cases])[:, None, None]
    dh = np.array([c[1] for c in cases])[:, None, None]
    x = converged_state(model, np.full(3, u0), omega, 0.0)
    torque = model.derivatives(x, np.zeros(3), np.zeros(3), uniform_inflow(model, np.full(3, u0))).aero_torque

    def inflow(z):
        _, py, pz = model.element_positions(z)
        return u0 + dh * py + dv * pz, np.zeros_like(pz), np.zeros_like(pz)

    dt, n_rev = 0.05, int(round(2 * math.pi / omega / 0.05))
    z = x.copy()
    tilt, yaw = [], []
    for k in range(6 * n_rev):  # 45 s: three Øye time constants, then one revolution averaged
        def f(s):
            d = model.derivatives(s, np.zeros(3), torque, inflow(s)).dx
            d[:, L.OMEGA] = 0.0
            return d
        k1 = f(z)
        k2 = f(z + 0.5 * dt * k1)
        k3 = f(z + 0.5 * dt * k2)
        k4 = f(z + dt * k3)
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if k >= 5 * n_rev:
            ev = model.derivatives(z, np.zeros(3), torque, inflow(z))
            ch = model.channels(z, ev, torque, np.zeros(3))
            tilt.append(ch["shaft_tilt"])
            yaw.append(ch["shaft_yaw"])
    tilt, yaw = np.mean(tilt, axis=0), np.mean(yaw, axis=0)
    d_tilt, d_yaw = tilt[1:] - tilt[0], yaw[1:] - yaw[0]
    assert d_tilt[0] > 0 and abs(d_yaw[0]) < math.tan(math.radians(30)) * d_tilt[0]
    assert d_yaw[1] < 0 and abs(d_tilt[1]) < math.tan(math.radians(30)) * -d_yaw[1]
    assert math.hypot(d_tilt[0], d_yaw[0]) == pytest.approx(math.hypot(d_tilt[1], d_yaw[1]), rel=0.05)
