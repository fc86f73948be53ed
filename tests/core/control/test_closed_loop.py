"""The baseline controller in closed loop with the model (engine), in deterministic winds.

Slow-ish (a few seconds): 120-200 s of simulated time for a handful of cases at 20 Hz.
"""

import math

import numpy as np
import pytest

from tests.support import uniform_field
from tlac_core.config import SimulationConfig
from tlac_core.control.baseline import BaselineController, derated_speed, load_controller, schedule_for
from tlac_core.simulation.engine import simulate
from tlac_core.simulation.initial import initial_conditions
from tlac_core.turbine.sensors import Channel
from tlac_core.turbine.steady import operating_points

SIM = SimulationConfig()


class ConstantSetpoint:
    """A test stage that asks for a fixed power set-point."""

    outputs = {"power_setpoint": Channel("-", "power set-point")}

    def __init__(self, value):
        self.value = value

    def reset(self, signals, dt):
        signals["power_setpoint"] = np.full(signals["rotor_speed"].shape, self.value)

    def step(self, signals):
        signals["power_setpoint"] = np.full(signals["rotor_speed"].shape, self.value)


@pytest.fixture(scope="module")
def params():
    return load_controller()


def _run(model, params, speeds, duration, start_speeds=None, stages=(), strategy="torque", **field_kw):
    field = uniform_field(speeds, **field_kw)
    x0, q0 = initial_conditions(model, params, start_speeds if start_speeds is not None else speeds, strategy)
    ctrl = BaselineController(params, model.turbine.generator.efficiency, strategy)
    return simulate(model, field, [*stages, ctrl], SIM, duration, x0, q0)


def _tail(res, name, seconds=20.0):
    return res.channels[name][:, res.time >= res.time[-1] - seconds].astype(float)


def test_settles_to_the_steady_operating_point(model, params):
    """Started from the operating point of a wind 1 m/s higher, the loop settles at 6, 10, 14 and
    20 m/s to the steady solver's point: power within 1 %, speed within 1 %, pitch within 0.5 deg."""
    speeds = np.array([6.0, 10.0, 14.0, 20.0])
    res = _run(model, params, speeds, 150.0, start_speeds=speeds + 1.0)
    op = operating_points(model, schedule_for(params, 0.94), speeds)
    np.testing.assert_allclose(_tail(res, "power_electrical").mean(1), op.power_electrical, rtol=0.01)
    np.testing.assert_allclose(_tail(res, "rotor_speed").mean(1), op.rotor_speed, rtol=0.01)
    np.testing.assert_allclose(np.degrees(_tail(res, "pitch").mean(1)), np.degrees(op.pitch), atol=0.5)


def test_wind_step_above_rated(model, params):
    """A 2 m/s step from 14 m/s at t = 20 s: overshoot below 10 %, settled within 30 s, no limit cycle."""
    res = _run(model, params, [14.0], 120.0, step_at=20.0, step=2.0)
    omega = res.channels["rotor_speed"][0].astype(float)
    rated = params.rated_speed
    assert omega.max() < 1.10 * rated
    after = res.time >= 20.0 + 30.0
    assert np.all(np.abs(omega[after] / rated - 1) < 0.01)
    last = omega[res.time >= 90.0]
    assert last.std() < 1e-3 * rated  # no sustained oscillation


def test_derating_torque_and_speed_strategies(model, params):
    """P_sp = 0.8 at 14 m/s: 8 MW +- 2 % with less thrust than at P_sp = 1; the speed strategy
    lowers the rotor speed along the cubic law through the rated point, 9.6 rpm x 0.8^(1/3)."""
    full = _run(model, params, [14.0], 100.0)
    torque = _run(model, params, [14.0], 100.0, stages=[ConstantSetpoint(0.8)])
    speed = _run(model, params, [14.0], 100.0, stages=[ConstantSetpoint(0.8)], strategy="speed")
    for res in (torque, speed):
        assert _tail(res, "power_electrical").mean() == pytest.approx(8e6, rel=0.02)
        assert _tail(res, "thrust").mean() < _tail(full, "thrust").mean()
    assert _tail(torque, "rotor_speed").mean() == pytest.approx(params.rated_speed, rel=0.01)
    expected = 9.6 * math.pi / 30 * 0.8 ** (1 / 3)  # published rated speed 9.6 rpm (DTUWEC constant 3)
    assert _tail(speed, "rotor_speed").mean() == pytest.approx(expected, rel=0.01)
    assert _tail(speed, "thrust").mean() < _tail(torque, "thrust").mean()


def test_torque_limits_near_the_minimum_speed_and_derated_below_rated(model, params):
    """The DTUWEC's limits in closed loop. At 8 m/s the aerodynamic torque at the minimum speed lies
    between K Omega_min^2 (5.46e6 N m at the shaft) and the cap K (Omega_min / 0.95)^2 (6.05e6 N m),
    so the torque PI holds the minimum speed, 0.628 rad/s (as the DTUWEC build does; K Omega^2
    limits would let the rotor run up to 6.16 rpm). At 11 m/s with P_sp = 0.8 and the torque
    strategy, where the optimal curve K Omega^3 eta would give 9.6 MW near 0.9 rad/s, the power is
    8 MW +- 2 %."""
    res = _run(model, params, [8.0, 11.0], 100.0, stages=[ConstantSetpoint(np.array([1.0, 0.8]))])
    omega = _tail(res, "rotor_speed").mean(1)
    torque = _tail(res, "generator_torque_reference").mean(1)
    k = 13013100 / 0.94  # DTUWEC constant 11 over the servo efficiency
    assert k * 0.628**2 < torque[0] < k * (0.628 / 0.95) ** 2  # DTUWEC constants 2 and 35
    assert omega[0] == pytest.approx(0.628, rel=1e-3)
    assert _tail(res, "power_electrical").mean(1)[1] == pytest.approx(8e6, rel=0.02)


def test_speed_strategy_reference_formula(params):
    """The speed strategy's reference: rated speed (9.6 rpm, DTU 10 MW) at P_sp = 1 and above,
    9.6 x P_sp^(1/3) rpm below, never under the minimum speed (6 rpm at P_sp <= (6/9.6)^3)."""
    rpm = 30 / math.pi
    ref = derated_speed(params, np.array([1.0, 1.2, 0.8, 0.5, 0.2, 0.0])) * rpm
    np.testing.assert_allclose(ref, [9.6, 9.6, 9.6 * 0.8 ** (1 / 3), 9.6 * 0.5 ** (1 / 3), 6.0, 6.0], rtol=2e-3)
    for strategy in ("torque", "speed"):
        assert schedule_for(params, 0.94, 1.0, strategy).rated_speed * rpm == pytest.approx(9.6, rel=2e-3)


def test_speed_strategy_at_full_setpoint_is_the_normal_controller(model, params):
    """At P_sp = 1 the speed strategy regulates to rated speed: at 14 m/s (above rated) 9.6 rpm
    and 10 MW as the torque strategy, and at 9 m/s (below rated) the same optimal-torque point."""
    speeds = [9.0, 14.0]
    torque = _run(model, params, speeds, 60.0, stages=[ConstantSetpoint(1.0)])
    speed = _run(model, params, speeds, 60.0, stages=[ConstantSetpoint(1.0)], strategy="speed")
    omega = _tail(speed, "rotor_speed").mean(1)
    assert omega[1] * 30 / math.pi == pytest.approx(9.6, rel=5e-3)
    assert _tail(speed, "power_electrical").mean(1)[1] == pytest.approx(10e6, rel=0.01)
    np.testing.assert_allclose(omega, _tail(torque, "rotor_speed").mean(1), rtol=1e-3)
    np.testing.assert_allclose(_tail(speed, "pitch").mean(1), _tail(torque, "pitch").mean(1), atol=1e-3)
