"""Time-domain behaviour of the reduced-order model (plain RK4 on model.derivatives)."""

import math

import numpy as np
import pytest

from tests.support import L, rk4_hold, uniform_inflow
from tlac_core.turbine.model import TurbineModel
from tlac_core.turbine.steady import converged_state, equilibrium, operating_points


def _frequency_and_damping(signal, dt):
    """Natural frequency [Hz] and damping ratio from successive positive peaks (log decrement)
    of a decay about zero."""
    s = signal
    peaks = [i for i in range(1, len(s) - 1) if s[i] > s[i - 1] and s[i] >= s[i + 1] and s[i] > 0]
    periods = np.diff(peaks) * dt
    dec = np.log(s[peaks[:-1]] / s[peaks[1:]])
    f_d = 1.0 / periods.mean()
    zeta = dec.mean() / math.sqrt(4 * math.pi**2 + dec.mean() ** 2)
    return f_d / math.sqrt(1 - zeta**2), zeta


@pytest.fixture(scope="module")
def still_air_model(turbine):
    """The model in (almost) still air and vacuum: structural dynamics alone."""
    return TurbineModel(turbine, air_density=1e-9)


def test_free_decay_tower_and_flap_frequencies_and_damping(still_air_model, turbine):
    m, sc = still_air_model, still_air_model.sc
    x = np.zeros((2, m.layout.size))
    x[:, L.PITCH] = math.radians(90.0)
    still = uniform_inflow(m, np.zeros(2))
    # static equilibrium under gravity: stiffness x deflection = mass matrix x acceleration at rest
    ev = m.derivatives(x, x[:, L.PITCH], np.zeros(2), still)
    nx = m.flap_downwind(ev.azimuth)
    x[:, L.FLAP_Q] = (sc.flap_mass * ev.acc_flap + sc.flap_coupling * nx * ev.acc_tower[:, None]) / sc.flap_stiffness
    r_t = sc.tower_mass * ev.acc_tower + sc.flap_coupling * np.sum(nx * ev.acc_flap, 1)
    x[:, L.TOWER_Q] = r_t / sc.tower_stiffness
    static = x.copy()
    x[0, L.TOWER_Q] += 0.2  # tower released from 0.2 m
    x[1, L.FLAP_Q] += [0.5, -0.25, -0.25]  # an asymmetric blade pattern: (almost) no force on the tower
    dt = 0.02
    hist = rk4_hold(m, x, still, x[:, L.PITCH], np.zeros(2), dt, 3000) - static
    f_t, z_t = _frequency_and_damping(hist[:, 0, L.TOWER_Q], dt)
    f_f, z_f = _frequency_and_damping(hist[:, 1, L.FLAP_Q.start], dt)
    assert abs(f_t - 0.25) <= 0.03
    assert abs(f_f - 0.62) <= 0.06
    assert z_t == pytest.approx(turbine.tower.damping_ratio, abs=0.001)
    assert z_f == pytest.approx(turbine.blade.flap_damping_ratio, abs=0.001)


@pytest.mark.parametrize("wind_speed", [8.0, 14.0])
def test_time_domain_settles_to_the_steady_solution(model, schedule, wind_speed):
    """Pitch, speed and torque of the steady solution held: power and thrust within 1 %."""
    op = operating_points(model, schedule, [wind_speed])
    x = converged_state(model, wind_speed, op.rotor_speed, op.pitch)
    x[:, L.INDUCTION:] = 0.0  # start from no induction: the dynamic inflow has to get there
    inflow = uniform_inflow(model, [wind_speed])
    dt = 0.05
    hist = rk4_hold(model, x, inflow, op.pitch, op.aero_torque, dt, 3600, freeze=(L.OMEGA,))  # 8 tau_1 at 8 m/s
    rev = int(round(2 * math.pi / op.rotor_speed[0] / dt))
    power, thrust = [], []
    for xs in hist[-rev:]:
        ev = model.derivatives(xs, op.pitch, op.aero_torque, inflow)
        ch = model.channels(xs, ev, op.aero_torque, op.pitch)
        power.append(ch["power_aero"][0])
        thrust.append(ch["thrust"][0])
    assert np.mean(power) == pytest.approx(op.power_aero[0], rel=0.01)
    assert np.mean(thrust) == pytest.approx(op.thrust[0], rel=0.01)


def test_each_element_sees_its_own_inflow_linear_shear(model):
    """A linear vertical shear loads the upward blade more than the lower ones (M_oop > 0
    downwind), and a horizontal shear the blade on the left (+y) side more. The rotor is held at
    one azimuth (spinning aerodynamically) until the blades and the induction have settled."""
    u0, shear, omega = 10.0, 0.04, 0.85
    zero = np.zeros(1)

    def moop(dz_shear, dy_shear, azimuth):
        x = converged_state(model, u0, omega, 0.0, azimuth=azimuth)
        px, py, pz = model.element_positions(x)
        inflow = (u0 + dz_shear * pz + dy_shear * py, np.zeros_like(pz), np.zeros_like(pz))
        x = rk4_hold(model, x, inflow, zero, zero, 0.05, 600, freeze=(L.AZIMUTH, L.OMEGA))[-1]
        ev = model.derivatives(x, zero, zero, inflow)
        ch = model.channels(x, ev, zero, zero)
        return np.array([ch[f"blade_root_moop_{i}"][0] for i in (1, 2, 3)])

    dv = moop(shear, 0.0, 0.0) - moop(0.0, 0.0, 0.0)  # blade 1 up, blades 2 and 3 below
    assert dv[0] > 0 and dv[1] < 0 and dv[2] < 0
    dh = moop(0.0, shear, math.pi / 2) - moop(0.0, 0.0, math.pi / 2)  # blade 1 at y = -r, blades 2, 3 at +r/2
    assert dh[0] < 0 and dh[1] > 0 and dh[2] > 0
    # nearly linear in the local wind: the change scales with the blade's lateral position
    assert dh[0] == pytest.approx(-2.0 * dh[2], rel=0.15)
    assert dh[1] == pytest.approx(dh[2], rel=0.05)


def test_equilibrium_is_azimuth_independent_without_tilt_effects(model):
    """Totals of a three-bladed rotor barely depend on azimuth (checks the blade frames)."""
    a = equilibrium(model, 10.0, 0.85, 0.0)
    x0 = converged_state(model, 10.0, 0.85, 0.0, azimuth=0.3)
    ev = model.derivatives(x0, np.zeros(1), np.zeros(1), uniform_inflow(model, [10.0]))
    assert ev.aero_torque[0] == pytest.approx(a.aero_torque[0], rel=2e-3)


def test_energy_balance_of_a_spinning_up_rotor(model, turbine):
    """Released 15 % below its 9 m/s operating speed against a constant generator torque, the
    rotor spins up: the aerodynamic energy (power_aero integrated) minus the generator's
    (torque x speed integrated) equals the gain of kinetic energy 1/2 J (Omega_1^2 - Omega_0^2),
    J = rotor + generator inertia of the definition, within 0.5 %."""
    wind, omega0, dt, steps = 9.0, 0.75 * 0.85, 0.05, 400
    x = converged_state(model, wind, omega0, 0.0)
    inflow = uniform_inflow(model, [wind])
    torque = np.array([0.6 * model.derivatives(x, np.zeros(1), np.zeros(1), inflow).aero_torque[0]])
    hist = rk4_hold(model, x, inflow, np.zeros(1), torque, dt, steps)
    p_aero, omega = [], hist[:, 0, L.OMEGA]
    for xs in hist:
        ev = model.derivatives(xs, np.zeros(1), torque, inflow)
        p_aero.append(model.channels(xs, ev, torque, np.zeros(1))["power_aero"][0])
    net = np.trapezoid(np.array(p_aero) - torque[0] * omega, dx=dt)
    inertia = turbine.drivetrain.rotor_inertia + turbine.drivetrain.generator_inertia
    gain = 0.5 * inertia * (omega[-1] ** 2 - omega[0] ** 2)
    assert omega[-1] > 1.05 * omega[0]  # it did spin up
    assert net == pytest.approx(gain, rel=5e-3)
