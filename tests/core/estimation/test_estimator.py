"""The wind-condition estimator: thrust-balance inversion, Coleman transform, calibration."""

import math

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from tlac_core.control.baseline import load_controller, schedule_for
from tlac_core.estimation.blade_wind import blade_moment, blade_wind_speed
from tlac_core.estimation.calibration import EstimatorConfig, fit_offsets, load_estimator_config
from tlac_core.estimation.coleman import coleman, inverse_coleman
from tlac_core.estimation.tables import estimator_tables
from tlac_core.estimation.torque_balance import torque_balance_wind_speed
from tlac_core.turbine.steady import coefficient_tables


@pytest.fixture(scope="module")
def tables(model, tmp_path_factory):
    cache = tmp_path_factory.mktemp("tables")
    est = estimator_tables(model, schedule_for(load_controller(), 0.94), cache)
    return est, coefficient_tables(model, cache_dir=cache)


def test_synthetic_round_trip(tables, model):
    """Impose U_eff, delta_v, delta_h; make blade moments with the thrust relation at the model's
    C_t; recover U_eff within 1 % and the shears within 2 % (of the imposed shear)."""
    est, coeff = tables
    cn = RegularGridInterpolator((coeff.pitch, coeff.tsr), coeff.ct / model.cos_cone)

    def ct_of(pitch, tsr):
        return cn(np.stack([pitch, tsr], axis=-1))

    rng = np.random.default_rng(7)
    n = 200
    u = rng.uniform(9.0, 15.0, n)
    dv = rng.uniform(-0.04, 0.06, n)
    dh = rng.uniform(-0.04, 0.04, n)
    az = rng.uniform(0, 2 * math.pi, n)
    pitch = np.radians(rng.uniform(0.0, 10.0, n))
    omega = rng.uniform(0.8, 1.0, n)
    r_eq = est.equivalent_radius(u)
    u_b = inverse_coleman(u, dv, dh, az, r_eq + est.hub_radius)
    moop = blade_moment(est, u_b, pitch, omega, r_eq, ct_of)
    u2, dv2, dh2 = coleman(blade_wind_speed(est, moop, pitch, omega, r_eq), az, r_eq + est.hub_radius)
    np.testing.assert_allclose(u2, u, rtol=0.01)
    assert np.max(np.abs(dv2 - dv)) <= 0.02 * np.max(np.abs(dv))
    assert np.max(np.abs(dh2 - dh)) <= 0.02 * np.max(np.abs(dh))


@pytest.mark.parametrize("azimuth", np.linspace(0, 2 * math.pi, 13))
def test_coleman_and_inverse_are_exact_inverses(azimuth):
    u_b = np.array([[10.3, 9.1, 11.7]])
    back = inverse_coleman(*coleman(u_b, np.array([azimuth]), 55.0), np.array([azimuth]), 55.0)
    np.testing.assert_allclose(back, u_b, rtol=1e-13)
    fwd = coleman(inverse_coleman(11.0, 0.03, -0.02, np.array([azimuth]), 55.0), np.array([azimuth]), 55.0)
    np.testing.assert_allclose([f[0] for f in fwd], [11.0, 0.03, -0.02], rtol=1e-12)


def test_pure_vertical_shear_shows_only_in_delta_v_with_its_sign():
    """Blades at psi, psi + 120, psi + 240 deg at z = R cos psi in u = U + delta_v z."""
    az = np.linspace(0, 2 * math.pi, 7)
    radius = 50.0
    psi = az[:, None] + np.array([0, 2, 4]) * math.pi / 3
    u_b = 10.0 + 0.05 * radius * np.cos(psi)
    u, dv, dh = coleman(u_b, az, radius)
    np.testing.assert_allclose(u, 10.0)
    np.testing.assert_allclose(dv, 0.05)
    np.testing.assert_allclose(dh, 0.0, atol=1e-15)
    # a wind growing to the left (+y; y = -r sin psi) is a positive horizontal shear
    u_b = 10.0 + 0.02 * (-radius * np.sin(psi))
    assert np.allclose(coleman(u_b, az, radius)[2], 0.02)


def test_torque_balance_inverts_the_steady_torque(tables, model, schedule):
    from tlac_core.turbine.steady import operating_points

    est, _ = tables
    op = operating_points(model, schedule, [8.0, 12.0, 16.0])
    u = torque_balance_wind_speed(est, op.rotor_speed, np.zeros(3), op.aero_torque / 50.0, op.pitch)
    np.testing.assert_allclose(u, op.wind_speed, rtol=0.01)


def test_calibration_offsets_are_mean_errors_and_switchable():
    ws = np.array([10.0, 10.0, 14.0])
    t = np.arange(100)
    act = {q: np.zeros((3, 100)) for q in ("u_eff", "delta_v", "delta_h")}
    est = {"u_eff": np.vstack([10.5 + 0 * t, 10.7 + 0 * t, 14.2 + 0 * t]),
           "delta_v": np.full((3, 100), 0.01), "delta_h": np.vstack([t * 0.0, t * 0.0 + 0.02, t * 0.0 - 0.01])}
    act["u_eff"] = np.vstack([10.0 + 0 * t, 10.0 + 0 * t, 14.0 + 0 * t])
    fit = fit_offsets(ws, est, act, t >= 20)
    np.testing.assert_allclose(fit["wind_speeds"], [10.6, 14.2])
    np.testing.assert_allclose(fit["u_eff"], [0.6, 0.2])
    np.testing.assert_allclose(fit["delta_h"], [0.01, -0.01])
    cfg = EstimatorConfig(wind_speeds=tuple(fit["wind_speeds"]), offset_u_eff=tuple(fit["u_eff"]),
                          offset_delta_v=tuple(fit["delta_v"]), offset_delta_h=tuple(fit["delta_h"]))
    assert cfg.offsets(np.array([12.4]))[0][0] == pytest.approx(0.4)
    assert np.all(cfg.replace(calibrate=False).offsets(np.array([12.4]))[0] == 0.0)


def test_packaged_calibration_loads_and_fits_the_default_setup():
    """The packaged table covers 4-25 m/s, reads the raw U_eff high (unmodelled loads) and was
    fitted for the default setup (else `tlac calibrate` must be rerun: see README)."""
    from tlac_core.simulation.setup import default_setup

    cfg = load_estimator_config()
    assert cfg.calibrate and len(cfg.wind_speeds) >= 22
    assert all(0.0 < o < 3.5 for o in cfg.offset_u_eff)
    setup = default_setup()
    assert cfg.setup_digest == setup.calibration_digest, "stale calibration: run `tlac calibrate`"
    setup.check_calibration()
