"""The baseline against the real DTUWEC (extra ``dtuwec``) in closed loop with our plant.

Both loops run the same plant, inflow and initial state; the DTUWEC is DTU's compiled controller
with the constants of DTU's htc file, so any difference is a difference of the control law. Steady
winds 5-24 m/s: the settled rotor speed, pitch, electrical power and shaft torque demand. IEC NTM
and ETM turbulence at 12 and 14 m/s: means within 1 %, standard deviations within 10 %,
correlation of the time series above 0.95.

Skipped without the extra unless ``TLAC_REQUIRE_DTUWEC=1`` (test.sh sets it).
"""

import math

import numpy as np
import pytest

from tests.support import dtuwec_files, uniform_field
from tlac_core.config import BoxConfig, Case
from tlac_core.control import dtuwec
from tlac_core.control.baseline import BaselineController
from tlac_core.simulation.engine import simulate
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.setup import default_setup
from tlac_core.wind.field import WindField

pytestmark = pytest.mark.slow

SETUP = default_setup()
#: 8 m/s lies in the band where the build holds the minimum speed below its K (Omega_min / 0.95)^2 cap
STEADY = list(np.arange(5.0, 25.0))
CHANNELS = ("rotor_speed", "pitch", "power_electrical", "generator_torque_reference")


@pytest.fixture(scope="module")
def files():
    return dtuwec_files()


def _both(files, field, speeds, start_speeds, duration):
    model = SETUP.model()
    x0, q0 = initial_conditions(model, SETUP.controller, start_speeds)
    eta = SETUP.turbine.generator.efficiency
    out = {}
    for name, stage in (("baseline", BaselineController(SETUP.controller, eta)),
                        ("dtuwec", dtuwec.DtuwecController(files))):
        out[name] = simulate(model, field, [stage], SETUP.sim, duration, x0, q0)
    assert np.all(out["dtuwec"].channels["dtuwec_status"] == 0), "the DTUWEC left normal operation"
    return out["baseline"], out["dtuwec"]


def _settled(res, seconds=30.0):
    tail = res.time >= res.time[-1] - seconds
    return {k: res.channels[k][:, tail].astype(float).mean(1) for k in CHANNELS}


@pytest.fixture(scope="module")
def steady(files):
    """Each case starts from the operating point of a wind 0.5 m/s higher and settles for 150 s."""
    speeds = np.array(STEADY)
    base, ref = _both(files, uniform_field(speeds), speeds, speeds + 0.5, 150.0)
    return speeds, _settled(base), _settled(ref)


def test_steady_winds_5_to_24_match_the_dtuwec(steady):
    """Settled rotor speed, electrical power and shaft torque within 1 %, pitch within 1 % or
    0.05 deg (it is 0 from 7 to 11 m/s)."""
    speeds, base, ref = steady
    for name in ("rotor_speed", "power_electrical", "generator_torque_reference"):
        np.testing.assert_allclose(base[name], ref[name], rtol=0.01, err_msg=name)
    pitch_b, pitch_r = np.degrees(base["pitch"]), np.degrees(ref["pitch"])
    assert np.all(np.abs(pitch_b - pitch_r) <= np.maximum(0.01 * np.abs(pitch_r), 0.05)), (pitch_b, pitch_r)


@pytest.fixture(scope="module")
def turbulent(files, tmp_path_factory):
    """NTM and ETM, class IA, seed 1, at 12 and 14 m/s: 300 s, the first 60 s discarded."""
    cases = [Case(model=m, wind_speed=u, seed=1, duration=300.0, transient=60.0)
             for m in ("NTM", "ETM") for u in (12.0, 14.0)]
    box = BoxConfig(nx=4096)  # 4.9 km: covers 300 s at 14 m/s
    field = WindField.for_cases(cases, box, SETUP.site, SETUP.turbine.rotor.hub_height,
                                tmp_path_factory.mktemp("boxes"), SETUP.turbine.rotor_diameter)
    base, ref = _both(files, field, [c.wind_speed for c in cases], [c.wind_speed for c in cases], 300.0)
    return cases, base, ref


@pytest.mark.parametrize("name", CHANNELS)
def test_turbulent_statistics_and_time_series_match_the_dtuwec(turbulent, name):
    cases, base, ref = turbulent
    keep = base.time >= cases[0].transient
    for i, case in enumerate(cases):
        a = base.channels[name][i, keep].astype(float)
        b = ref.channels[name][i, keep].astype(float)
        label = f"{case.label} {name}"
        assert a.mean() == pytest.approx(b.mean(), rel=0.01), label
        assert a.std() == pytest.approx(b.std(), rel=0.10), label
        assert np.corrcoef(a, b)[0, 1] > 0.95, label
        assert math.isfinite(a.std()) and b.std() > 0, label
