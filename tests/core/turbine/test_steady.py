"""Steady aerodynamics of the DTU 10 MW model against the published headline figures."""

import math

import numpy as np
import pytest

from tlac_core.turbine.steady import coefficient_tables, operating_points


def test_cp_maximum_near_zero_pitch(model):
    """Cp max between 0.46 and 0.49 at a tip-speed ratio between 7.0 and 8.2 (DTU 10 MW: 0.476 at 7.5)."""
    tables = coefficient_tables(model, pitch=np.radians([-1.0, 0.0, 1.0]), tsr=np.arange(6.0, 9.51, 0.25))
    cp, pitch, tsr = tables.max_cp()
    assert 0.46 <= cp <= 0.49
    assert 7.0 <= tsr <= 8.2
    assert abs(math.degrees(pitch)) <= 1.0
    # the coefficients obey their definitions: Cp = Cq * lambda
    np.testing.assert_allclose(tables.cp, tables.cq * tables.tsr[None, :], rtol=1e-12)


@pytest.fixture(scope="module")
def curve(model, schedule):
    return operating_points(model, schedule, np.concatenate([np.arange(10.5, 12.01, 0.1), np.arange(13.0, 25.1, 1.0)]))


def test_rated_power_first_reached_between_11_and_11_8(curve):
    rated = curve.wind_speed[np.argmax(curve.power_electrical >= 0.999 * 10e6)]
    assert 11.0 <= rated <= 11.8


def test_constant_power_and_monotonic_pitch_above_rated(curve):
    above = curve.wind_speed >= 11.999
    np.testing.assert_allclose(curve.power_electrical[above], 10e6, rtol=0.005)
    assert np.all(np.diff(curve.pitch[above]) > 0)
    np.testing.assert_allclose(curve.rotor_speed[above] * 30 / math.pi, 9.6, rtol=1e-3)


def test_thrust_peaks_near_rated(curve):
    peak = curve.wind_speed[np.argmax(curve.thrust)]
    assert 10.8 <= peak <= 11.8
    assert curve.thrust[curve.wind_speed == 25.0][0] < 0.5 * curve.thrust.max()


def test_below_rated_follows_the_optimal_torque_law(model, schedule):
    op = operating_points(model, schedule, [9.0])
    k_omega2 = schedule.optimal_gain * op.rotor_speed**2
    np.testing.assert_allclose(op.aero_torque, k_omega2, rtol=1e-4)
    np.testing.assert_allclose(op.power_electrical, 0.94 * op.power_aero, rtol=1e-12)


def test_equivalent_radius_is_a_load_centroid(curve, model):
    """R_eq = M_oop / integral F_oop dr: about 2/3 of the span near rated (a load growing roughly
    linearly with radius), moving inboard as pitching unloads the outer blade at high wind."""
    span = model.el.tip_radius - model.el.hub_radius
    near_rated = curve.wind_speed < 11.3
    assert np.all(np.abs(curve.r_eq[near_rated] / span - 2 / 3) < 0.05)
    high = curve.wind_speed >= 13.0
    assert np.all(np.diff(curve.r_eq[high]) < 0) and np.all(curve.r_eq > 0.25 * span)
