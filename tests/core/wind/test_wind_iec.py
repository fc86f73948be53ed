"""IEC 61400-1 formulas (tlac_core.wind.iec) against hand-computed values."""

import math

import numpy as np
import pytest

from tlac_core.config import Case
from tlac_core.schema import ConfigError
from tlac_core.wind import iec


@pytest.mark.parametrize(
    "speed, ntm, etm",
    [
        # NTM: 0.16 (0.75 V + 5.6); ETM: 2 * 0.16 * (0.072 (10/2 + 3)(V/2 - 4) + 10), V_ave = 10 m/s
        (10.0, 0.16 * (7.5 + 5.6), 0.32 * (0.072 * 8 * 1 + 10)),
        (12.0, 0.16 * (9.0 + 5.6), 0.32 * (0.072 * 8 * 2 + 10)),
        (14.0, 0.16 * (10.5 + 5.6), 0.32 * (0.072 * 8 * 3 + 10)),
    ],
)
def test_sigma_1_class_a_turbine_class_i(speed, ntm, etm):
    """NTM and ETM sigma_1 for class A / class I at 10, 12, 14 m/s (turbulence.md table 1.3)."""
    assert iec.sigma_1("NTM", speed, "A", "I") == pytest.approx(ntm, rel=1e-12)
    assert iec.sigma_1("ETM", speed, "A", "I") == pytest.approx(etm, rel=1e-12)
    assert iec.case_sigma(Case(model="ETM", wind_speed=speed)) == pytest.approx(etm, rel=1e-12)


def test_sigma_1_table_values():
    """The four-decimal table of turbulence.md 1.3 (independent figures)."""
    got = [round(iec.sigma_1(m, v), 4) for m in ("NTM", "ETM") for v in (10, 12, 14)]
    assert got == [2.096, 2.336, 2.576, 3.3843, 3.5686, 3.753]
    assert iec.etm_sigma(10.0) == pytest.approx(3.38432, abs=1e-12)


def test_class_constants_and_etm_depends_on_turbine_class():
    """I_ref by category, V_ref by class, V_ave = 0.2 V_ref enters the ETM only."""
    assert [iec.reference_intensity(c) for c in ("A+", "A", "B", "C")] == [0.18, 0.16, 0.14, 0.12]
    assert [iec.reference_wind_speed(c) for c in ("I", "II", "III")] == [50.0, 42.5, 37.5]
    assert iec.average_wind_speed("II") == pytest.approx(8.5)
    # class III: V_ave = 7.5 -> 2 * 0.14 * (0.072 (3.75 + 3)(6 - 4) + 10)
    assert iec.etm_sigma(12.0, "B", "III") == pytest.approx(0.28 * (0.072 * 6.75 * 2 + 10))
    assert iec.ntm_sigma(12.0, "C") == iec.sigma_1("NTM", 12.0, "C", "III")
    assert np.allclose(iec.ntm_sigma(np.array([10.0, 14.0])), [2.096, 2.576])


def test_length_scales_and_profile():
    """Lambda_1 = 0.7 z up to 60 m, else 42 m; L = 0.8 Lambda_1; NWP power law with alpha 0.2."""
    assert iec.turbulence_scale_parameter(50.0) == pytest.approx(35.0)
    assert iec.turbulence_scale_parameter(60.0) == pytest.approx(42.0)
    assert iec.turbulence_scale_parameter(119.0) == 42.0
    assert iec.mann_length_scale(119.0) == pytest.approx(33.6)
    assert iec.mann_length_scale(40.0) == pytest.approx(0.8 * 28.0)
    # tips of the DTU 10 MW: 208.15 m and 29.85 m (turbulence.md 1.6: 1.118 and 0.758)
    assert iec.profile_factor(208.15, 119.0) == pytest.approx(1.118, abs=5e-4)
    assert iec.wind_profile(29.85, 119.0, 10.0) == pytest.approx(7.58, abs=5e-3)
    assert iec.wind_profile(119.0, 119.0, 12.0, 0.14) == 12.0
    assert iec.profile_factor(-5.0, 119.0) == 0.0


@pytest.mark.parametrize(
    "call, field, fragment",
    [
        (lambda: iec.sigma_1("XTM", 10.0), "model", "'NTM', 'ETM'"),
        (lambda: iec.sigma_1("NTM", 10.0, "D"), "turbulence_class", "'A+', 'A', 'B', 'C'"),
        (lambda: iec.sigma_1("ETM", 10.0, "A", "IV"), "turbine_class", "'I', 'II', 'III'"),
        (lambda: iec.sigma_1("NTM", 10.0, "A", "IV"), "turbine_class", "'I', 'II', 'III'"),
        (lambda: iec.sigma_1("NTM", 0.0), "wind_speed", "> 0 m/s"),
        (lambda: iec.etm_sigma(-3.0), "wind_speed", "> 0 m/s"),
        (lambda: iec.ntm_sigma(math.nan), "wind_speed", "finite"),
        (lambda: iec.turbulence_scale_parameter(0.0), "hub_height", "> 0 m"),
        (lambda: iec.profile_factor(100.0, 119.0, -0.1), "shear_exponent", ">= 0"),
    ],
)
def test_bad_input_names_the_field(call, field, fragment):
    """Unknown class/model and non-positive speeds raise ConfigError naming field and allowed values."""
    with pytest.raises(ConfigError) as err:
        call()
    assert err.value.field == field
    assert fragment in str(err.value)
