"""Steady aerodynamics of the DTU 10 MW model against the published headline figures."""

import dataclasses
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


# Bak et al. 2013, DTU Wind Energy Report-I-0092, table 3.5 (HAWCStab2 steady states of the DTU
# 10 MW), as published in DTUWindEnergy/PyWake py_wake/examples/data/dtu10mw/_dtu10mw.py:
# wind speed [m/s], aerodynamic power [kW] (PyWake multiplies it by 0.94 for the electric), C_T.
TABLE_3_5 = np.array([
    (4, 280.2, 0.923), (5, 799.1, 0.919), (6, 1532.7, 0.904), (7, 2506.1, 0.858), (8, 3730.7, 0.814),
    (9, 5311.8, 0.814), (10, 7286.5, 0.814), (11, 9698.3, 0.814), (12, 10639.1, 0.577), (13, 10648.5, 0.419),
    (14, 10639.3, 0.323), (15, 10683.7, 0.259), (16, 10642.0, 0.211), (17, 10640.0, 0.175), (18, 10639.9, 0.148),
    (19, 10652.8, 0.126), (20, 10646.2, 0.109), (21, 10644.0, 0.095), (22, 10641.2, 0.084), (23, 10639.5, 0.074),
    (24, 10643.6, 0.066), (25, 10635.7, 0.059)])


def test_operating_curve_against_the_published_table(model, schedule):
    """Aerodynamic power within 2.5 % and C_T within 3 % of Bak et al. 2013 table 3.5 at every
    wind speed 4-25 m/s; Cp = P / (0.5 rho A U^3) of the table at 8 m/s (0.476) within 0.005.

    The table's steady states track the optimal tip-speed ratio below rated (HAWCStab2), so the
    plant is compared at the same law: K = 0.5 rho pi R^5 Cp / lambda^3 from the published
    Cp max 0.476 at lambda 7.5, not the controller's shaft gain (the DTUWEC's K / 0.94 runs the
    rotor at a lower tip-speed ratio, as in the HAWC2 chain)."""
    u, p_kw, ct = TABLE_3_5.T
    radius = model.el.tip_radius
    k_published = 0.5 * 1.225 * math.pi * radius**5 * 0.476 / 7.5**3
    op = operating_points(model, dataclasses.replace(schedule, optimal_gain=k_published), u)
    np.testing.assert_allclose(op.power_aero, p_kw * 1e3, rtol=0.025)
    np.testing.assert_allclose(op.ct, ct, rtol=0.03)
    area = math.pi * radius**2
    cp_table = p_kw * 1e3 / (0.5 * 1.225 * area * u**3)
    assert cp_table[4] == pytest.approx(0.476, abs=5e-4)
    assert op.cp[4] == pytest.approx(cp_table[4], abs=0.005)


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


def test_equivalent_radius_is_a_load_centroid(curve, model):
    """R_eq = M_oop / integral F_oop dr: about 2/3 of the span near rated (a load growing roughly
    linearly with radius), moving inboard as pitching unloads the outer blade at high wind."""
    span = model.el.tip_radius - model.el.hub_radius
    near_rated = curve.wind_speed < 11.3
    assert np.all(np.abs(curve.r_eq[near_rated] / span - 2 / 3) < 0.05)
    high = curve.wind_speed >= 13.0
    assert np.all(np.diff(curve.r_eq[high]) < 0) and np.all(curve.r_eq > 0.25 * span)


def test_the_operating_curve_read_from_its_disk_cache_is_the_solved_one(model, schedule, tmp_path):
    """A fresh process (the per-process memo cleared) reads the curve the first one solved and
    wrote, bit for bit; another schedule is solved, not served from the file; an unreadable
    file is solved again and replaced."""
    from tlac_core.turbine import steady

    speeds = [7.0, 11.0, 15.0]
    solved = steady.solve_operating_points(model, schedule, speeds)
    steady._CURVES.clear()
    first = operating_points(model, schedule, speeds, tmp_path)
    files = list((tmp_path / "tables").glob("operating-*.npz"))
    assert len(files) == 1
    steady._CURVES.clear()
    calls = []
    original = steady.solve_operating_points
    try:
        steady.solve_operating_points = lambda *a: calls.append(a) or original(*a)
        again = operating_points(model, schedule, speeds, tmp_path)
        assert not calls  # from the file
        other = dataclasses.replace(schedule, rated_power=0.8 * schedule.rated_power)
        derated = operating_points(model, other, speeds, tmp_path)
        assert len(calls) == 1 and derated.power_electrical.max() < 0.81 * schedule.rated_power
        steady._CURVES.clear()
        files[0].write_bytes(b"not an npz")
        operating_points(model, schedule, speeds, tmp_path)
        assert len(calls) == 2
    finally:
        steady.solve_operating_points = original
        steady._CURVES.clear()
    for f in dataclasses.fields(solved):
        assert np.array_equal(getattr(first, f.name), getattr(solved, f.name))
        assert np.array_equal(getattr(again, f.name), getattr(solved, f.name))
