"""Deterministic inflows (tlac_core.wind.deterministic): IEC 61400-1 ed. 3 EOG and EWS against
hand computations for the DTU 10 MW (D = 178.3 m, z_hub = 119 m, class IA, V_hub = 12 m/s), the
steady linear-shear field and its actual rotor average, and the Case / CaseSet rules."""

import math

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case, SiteConfig
from tlac_core.schema import ConfigError, to_dict
from tlac_core.simulation.cases import CaseSet
from tlac_core.wind import WindField, rotor_average
from tlac_core.wind import deterministic as det

D, ZH = 178.3, 119.0
# sigma_1 (NTM, I_ref 0.16) = 0.16 (0.75 * 12 + 5.6) = 0.16 * 14.6 = 2.336 m/s; Lambda_1 = 42 m (z_hub > 60 m)
# D / Lambda_1 = 178.3 / 42 = 4.245238; 1 + 0.1 * 4.245238 = 1.4245238
# EOG: 3.3 * 2.336 / 1.4245238 = 7.7088 / 1.4245238 = 5.41149 m/s; 1.35 (56 - 12) = 59.4 m/s -> V_gust = 5.41149
V_GUST_12 = 5.41149
# EWS: (D / Lambda_1)^(1/4) = 4.245238^0.25 = 1.435408; 0.2 * 6.4 * 2.336 = 2.99008; * 1.435408 = 4.29198
# A = (2.5 + 4.29198) / 178.3 = 6.79198 / 178.3 = 0.0380930 1/s
EWS_A_12 = 0.0380930


def test_extreme_wind_speeds_class_i():
    """V_e50 = 1.4 V_ref = 70 m/s, V_e1 = 0.8 V_e50 = 56 m/s for class I (V_ref 50 m/s)."""
    assert det.extreme_wind_speeds("I") == pytest.approx((70.0, 56.0))
    assert det.extreme_wind_speeds("III") == pytest.approx((52.5, 42.0))


def test_eog_amplitude_and_shape_by_hand():
    assert det.eog_gust_amplitude(12.0, D, ZH, "A", "I") == pytest.approx(V_GUST_12, abs=1e-4)
    # class C: sigma_1 = 0.12 * 14.6 = 1.752; 3.3 * 1.752 / 1.4245238 = 4.05862
    assert det.eog_gust_amplitude(12.0, D, ZH, "C", "I") == pytest.approx(4.05862, abs=1e-4)
    # the dip at t = T/6 (sin = 1, 1 - cos(pi/3) = 0.5): -0.37 * 0.5 V_gust; the peak at T/2
    # (sin(3 pi / 2) = -1, 1 - cos(pi) = 2): +0.74 V_gust; zero at 0, T and outside
    t = np.array([-1.0, 0.0, 10.5 / 6, 10.5 / 2, 10.5, 11.0])
    g = det.eog_offset(t, V_GUST_12)
    np.testing.assert_allclose(g, [0.0, 0.0, -0.185 * V_GUST_12, 0.74 * V_GUST_12, 0.0, 0.0], atol=1e-12)


def test_ews_amplitude_and_shape_by_hand():
    assert det.ews_amplitude(12.0, D, ZH, "A") == pytest.approx(EWS_A_12, abs=1e-6)
    s = det.ews_shear(np.array([0.0, 3.0, 6.0, 12.0, 12.5]), EWS_A_12)
    # 1 - cos(2 pi 3 / 12) = 1; 1 - cos(pi) = 2
    np.testing.assert_allclose(s, [0.0, EWS_A_12, 2 * EWS_A_12, 0.0, 0.0], atol=1e-12)


BOX = BoxConfig(nx=16, ny=32, nz=32, dx=1.2, dy=6.0, dz=6.0)


def field_of(cases):
    return WindField.for_cases(cases, BOX, SiteConfig(), ZH, cache_dir=None, rotor_diameter=D)


def test_steady_linear_shear_field_and_its_rotor_average():
    """u = U + delta_h y + delta_v z exactly at any point (no turbulence, uniform profile), v = w
    = 0; the actual rotor average returns U, delta_v, delta_h exactly; with yaw theta the
    rotor-axis component is cos(theta) times that, the lateral one sin(theta) times."""
    cases = [Case(model="steady", wind_speed=12.0, vertical_shear=0.03, horizontal_shear=-0.02, duration=60,
                  transient=10),
             Case(model="steady", wind_speed=8.0, vertical_shear=0.0, horizontal_shear=0.01,
                  direction=math.radians(8.0), duration=60, transient=10)]
    f = field_of(cases)
    y = np.array([[-80.0, 0.0, 40.0, 10.0]] * 2)
    z = np.array([[60.0, 0.0, -70.0, 20.0]] * 2)
    u, v, w = f.sample(np.array([3.0, 17.0]), np.zeros_like(y), y, z)
    np.testing.assert_allclose(u[0], 12.0 - 0.02 * y[0] + 0.03 * z[0], atol=1e-9)
    c8, s8 = math.cos(math.radians(8.0)), math.sin(math.radians(8.0))
    # rotor-frame y = y_w cos(theta) at x = 0 (y_w = y cos(theta) - x sin(theta))
    np.testing.assert_allclose(u[1], c8 * (8.0 + 0.01 * y[1] * c8), atol=1e-9)
    np.testing.assert_allclose(v[1], s8 * (8.0 + 0.01 * y[1] * c8), atol=1e-9)
    np.testing.assert_allclose(w, 0.0, atol=0)
    avg = rotor_average(f, np.array([0.0, 5.0, 30.0]), 89.15)
    np.testing.assert_allclose(avg.u_eff[0], 12.0, atol=1e-9)
    np.testing.assert_allclose(avg.delta_v[0], 0.03, atol=1e-9)
    np.testing.assert_allclose(avg.delta_h[0], -0.02, atol=1e-9)
    np.testing.assert_allclose(avg.delta_h[1], 0.01 * c8, atol=1e-9)


def test_eog_and_ews_in_the_field_and_rotor_average():
    """At the hub the EOG case reads U + g(t - t0); the EWS vertical+ case reads at height z the
    normal profile U (1 + z/z_hub)^0.2 plus z A (1 - cos(2 pi (t - t0)/T)), and the horizontal-
    case -y A (1 - cos); the rotor average's delta_v of EWS vertical follows A (1 - cos) on top of
    the profile's own fitted shear."""
    t0 = 20.0
    cases = [Case(model="EOG", wind_speed=12.0, duration=60, transient=10, event_start=t0),
             Case(model="EWS", wind_speed=12.0, duration=60, transient=10, event_start=t0),
             Case(model="EWS", wind_speed=12.0, duration=60, transient=10, event_start=t0,
                  ews_shear="horizontal-")]
    f = field_of(cases)
    times = np.array([t0 + 10.5 / 2, t0 + 6.0, t0 + 6.0])
    y = np.array([[0.0, 0.0, 50.0]] * 3)
    z = np.array([[0.0, 60.0, 0.0]] * 3)
    u, _, _ = f.sample(times, np.zeros_like(y), y, z)
    assert u[0, 0] == pytest.approx(12.0 + 0.74 * V_GUST_12, abs=1e-3)
    assert u[1, 1] == pytest.approx(12.0 * (1 + 60.0 / ZH) ** 0.2 + 60.0 * 2 * EWS_A_12, abs=1e-4)
    assert u[2, 2] == pytest.approx(12.0 - 50.0 * 2 * EWS_A_12, abs=1e-4)
    assert u[1, 0] == pytest.approx(12.0, abs=1e-9)  # hub: the shear adds nothing there
    ts = np.array([0.0, t0, t0 + 3.0, t0 + 6.0, t0 + 12.0, 50.0])
    avg = rotor_average(f, ts, 89.15)
    base = avg.delta_v[1, 0]  # the normal profile's own shear: about its slope at the hub, alpha U / z_hub
    assert base == pytest.approx(0.2 * 12.0 / ZH, rel=0.15)
    np.testing.assert_allclose(avg.delta_v[1] - base, [0, 0, EWS_A_12, 2 * EWS_A_12, 0, 0], rtol=0, atol=2e-7)
    np.testing.assert_allclose(avg.delta_h[2], [0, 0, -EWS_A_12, -2 * EWS_A_12, 0, 0], rtol=0, atol=2e-7)
    g = det.eog_offset(ts - t0, V_GUST_12)
    np.testing.assert_allclose(avg.u_eff[0] - avg.u_eff[0, 0], g, atol=2e-4)


def test_case_rules_and_keys():
    """Deterministic fields are rejected for turbulent models; defaults are resolved to explicit
    values (steady: no shear, uniform; EOG/EWS: start at the end of the transient); an NTM case's
    key fields are those it had before deterministic inflows existed."""
    with pytest.raises(ConfigError, match="vertical_shear"):
        Case(model="NTM", vertical_shear=0.01)
    with pytest.raises(ConfigError, match="ews_shear"):
        Case(model="EOG", ews_shear="vertical+")
    with pytest.raises(ConfigError, match="event_start"):
        Case(model="EWS", duration=100, transient=10, event_start=95.0)
    with pytest.raises(ConfigError, match="vertical_shear"):
        Case(model="steady", vertical_shear=0.5)
    c = Case(model="steady", duration=60, transient=10)
    assert (c.vertical_shear, c.horizontal_shear, c.shear_exponent) == (0.0, 0.0, 0.0)
    assert Case(model="EWS", duration=60, transient=10).event_start == 10.0
    assert set(to_dict(Case(), edge=False)) == {"model", "wind_speed", "seed", "direction", "turbulence_class",
                                                 "turbine_class", "duration", "transient"}
    assert Case(model="EOG").dlc == "2.3" and Case(model="EWS").dlc == "1.5"


def test_case_set_with_deterministic_models():
    """Steady cases: every speed x direction x vertical x horizontal shear, seed 0; EWS: every
    speed x direction x variant; turbulent models keep their seeds; size matches."""
    cs = CaseSet(models=("NTM", "steady", "EWS", "EOG"), wind_speeds=(8.0, 12.0), seeds=(1, 2, 3),
                 directions=(0.0,), vertical_shear_per_s=(0.0, 0.03), horizontal_shear_per_s=(0.0, -0.01, 0.02),
                 ews_shears=("vertical+", "horizontal-"), duration=60, transient=10)
    cases = cs.cases()
    by = {m: [c for c in cases if c.model == m] for m in ("NTM", "steady", "EWS", "EOG")}
    assert [len(by[m]) for m in by] == [6, 12, 4, 2]
    assert cs.size == len(cases) == 24
    assert {c.seed for c in by["steady"] + by["EWS"] + by["EOG"]} == {0}
    assert {(c.vertical_shear, c.horizontal_shear) for c in by["steady"] if c.wind_speed == 8.0} == {
        (v, h) for v in (0.0, 0.03) for h in (0.0, -0.01, 0.02)}
    assert len({c.label for c in cases}) == len(cases)
    with pytest.raises(ConfigError, match="event_start"):
        CaseSet(models=("EOG",), duration=30, transient=10, event_start=25.0)
