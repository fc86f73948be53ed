"""Estimator calibration: the gain-and-phase model, its fit, and the stale-calibration guard."""

import dataclasses
import math

import numpy as np
import pytest

from tlac_core.estimation.calibration import EstimatorConfig, fit_shear_calibration
from tlac_core.schema import ConfigError
from tlac_core.simulation.setup import default_setup
from tlac_core.workflow.estimator_calibration import check_rows, fit_calibration


def test_apply_rotates_and_scales_the_shear_pair_by_hand():
    """g = 2, phi = +90 deg: a raw (delta_v, delta_h) = (0.01, 0) after offsets (0.002, -0.001)
    from raw (0.012, -0.001) becomes (0, 0.02); U_eff loses its offset; halfway between two nodes
    the gain and phase are the means (g 1.5, phi 45 deg)."""
    cfg = EstimatorConfig(wind_speeds=(10.0, 12.0), offset_u_eff=(0.5, 0.7), offset_delta_v=(0.002, 0.002),
                          offset_delta_h=(-0.001, -0.001), shear_gain=(2.0, 1.0), shear_phase=(math.pi / 2, 0.0))
    u, dv, dh = cfg.apply(np.array([10.0]), np.array([10.5]), np.array([0.012]), np.array([-0.001]))
    np.testing.assert_allclose([u[0], dv[0], dh[0]], [10.0, 0.0, 0.02], atol=1e-15)
    u, dv, dh = cfg.apply(np.array([11.0]), np.array([11.6]), np.array([0.012]), np.array([-0.001]))
    c = 1.5 / math.sqrt(2)  # 1.5 (cos 45, sin 45)
    np.testing.assert_allclose([u[0], dv[0], dh[0]], [11.0, 0.01 * c, 0.01 * c], atol=1e-15)
    off = cfg.replace(calibrate=False).apply(np.array([10.0]), np.array([10.5]), np.array([0.012]), np.array([0.0]))
    np.testing.assert_allclose([o[0] for o in off], [10.5, 0.012, 0.0])


def test_shear_fit_recovers_gain_phase_and_flags_asymmetry():
    """Raw = a s with a = 0.8 exp(-i 15 deg) (a lagged, weak response): the fit returns the inverse,
    g = 1.25 and phi = +15 deg, asymmetry 0; an added anti-similar part b conj(s), |b|/|a| = 0.1,
    is reported as asymmetry 0.1."""
    a = 0.8 * np.exp(-1j * math.radians(15.0))
    s = np.array([0.03, 0.03j, 0.03 + 0.03j])
    raw = a * s
    fit = fit_shear_calibration(np.c_[raw.real, raw.imag], np.c_[s.real, s.imag])
    assert fit["gain"] == pytest.approx(1.25, rel=1e-12)
    assert math.degrees(fit["phase"]) == pytest.approx(15.0, abs=1e-10)
    assert fit["asymmetry"] == pytest.approx(0.0, abs=1e-12)
    raw = a * s + 0.1 * abs(a) * np.conj(s)
    assert fit_shear_calibration(np.c_[raw.real, raw.imag], np.c_[s.real, s.imag])["asymmetry"] == pytest.approx(0.1)
    with pytest.raises(ConfigError, match="shear"):
        fit_shear_calibration(np.zeros((1, 2)), np.zeros((1, 2)))


def _synthetic_rows(speeds, gain_of, phase_of, shear=0.03):
    """Steady-case rows of a fake estimator: raw U = U + 0.5 + 0.05 U, raw shear = offset + response
    exp(-i phase) / gain; a shear lowers the raw U by 2 m/s per 1/s of resultant (as the real one
    does), so sheared cases are looked up off the nodes."""
    rows = []
    for u in speeds:
        for v, h in ((0, 0), (shear, 0), (0, shear), (shear, shear)):
            s = v + 1j * h
            raw_u = u + 0.5 + 0.05 * u - 2.0 * abs(s)
            r = (0.001 * u - 0.01) + 1j * (0.0005 * u) + s * np.exp(-1j * phase_of(raw_u)) / gain_of(raw_u)
            rows.append({"wind_speed": u, "vertical_shear": v, "horizontal_shear": h, "u_eff": u, "delta_v": v,
                         "delta_h": h, "est_u_eff_raw": raw_u, "est_delta_v_raw": r.real, "est_delta_h_raw": r.imag})
    return rows


def _calibrated_rows(rows, cfg):
    out = []
    for r in rows:
        u, dv, dh = cfg.apply(np.array([r["est_u_eff_raw"]]), np.array([r["est_u_eff_raw"]]),
                              np.array([r["est_delta_v_raw"]]), np.array([r["est_delta_h_raw"]]))
        out.append(dict(r, est_u_eff=u[0], est_delta_v=dv[0], est_delta_h=dh[0], est_resultant=math.hypot(dv[0],
                                                                                                         dh[0])))
    return out


def test_fit_calibration_meets_the_tolerances_on_a_known_estimator():
    """A fake estimator whose gain (1 -> 0.3) and phase (8 -> 17 deg) vary with the lookup speed
    and whose shears move the lookup speed: the fitted table, applied back, reads gain 1 within
    1 %, cross-coupling below 1 % and no-shear resultant below 1e-6 1/s (check_rows passes) at
    the fitting speeds; fitted with offsets only (gain 1, phase 0) it fails."""
    speeds = np.arange(6.0, 24.1, 1.0)

    def gain_of(w):
        return 1.0 + 0.7 * (w - 6.8) / 19.4

    def phase_of(w):
        return math.radians(8.0 + 9.0 * (w - 6.8) / 19.4)

    rows = _synthetic_rows(speeds, gain_of, phase_of)
    cfg, table = fit_calibration(rows, EstimatorConfig(), "abc")
    assert cfg.setup_digest == "abc" and cfg.calibrate
    np.testing.assert_allclose(cfg.wind_speeds, speeds * 1.05 + 0.5)
    checked = check_rows(_calibrated_rows(rows, cfg), 0.03)
    assert all(r["ok"] for r in checked)
    assert max(abs(r["gain_delta_v"] - 1) for r in checked) < 0.01
    assert max(r["cross_coupling"] for r in checked) < 0.01
    assert max(r["no_shear_resultant"] for r in checked) < 1e-6
    offsets_only = cfg.replace(shear_gain=(), shear_phase=())
    assert not any(r["ok"] for r in check_rows(_calibrated_rows(rows, offsets_only), 0.03))


def test_a_stale_calibration_stops_the_run():
    """The packaged table records the default setup's calibration digest; with another setup
    (here 12 blade elements) building the stages fails naming the digest and `tlac calibrate`;
    switching the calibration off, or refitting (recording the new digest), lets it run. The
    digest ignores the calibration itself, the box and the derating strategy."""
    from tlac_core.config import BoxConfig

    base = default_setup()
    other = dataclasses.replace(base, n_elements=12)
    assert other.calibration_digest != base.calibration_digest
    with pytest.raises(ConfigError, match="tlac calibrate") as err:
        other.check_calibration()
    assert err.value.field == "estimator.setup_digest"
    dataclasses.replace(other, estimator=other.estimator.replace(calibrate=False)).check_calibration()
    dataclasses.replace(other, estimator=other.estimator.replace(setup_digest=other.calibration_digest)
                        ).check_calibration()
    same = dataclasses.replace(base, box=BoxConfig(nx=2048), strategy="speed",
                               estimator=base.estimator.replace(offset_u_eff=(0.0,) * len(base.estimator.wind_speeds)))
    assert same.calibration_digest == base.calibration_digest
    no_digest = dataclasses.replace(base, estimator=base.estimator.replace(setup_digest=None))
    with pytest.raises(ConfigError, match="setup_digest"):
        no_digest.stages(no_digest.model(), [])
