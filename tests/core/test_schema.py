"""Parameter declaration, validation and TOML round trips (tlac_core.schema, tlac_core.config)."""

import math
import pickle

import pytest

from tlac_core.config import BoxConfig, Case, SimulationConfig, SiteConfig
from tlac_core.schema import ConfigError, canonical_json, dump_toml, field_specs, load_toml


def test_case_toml_round_trip_uses_degrees_at_the_edge():
    case = Case(model="ETM", wind_speed=14.0, seed=3, direction=math.radians(-8.0))
    text = dump_toml(case)
    assert "direction_deg = -8.0" in text
    assert load_toml(Case, text) == case


@pytest.mark.parametrize(
    "text, field, fragment",
    [
        ('model = "XTM"', "model", "'NTM', 'ETM'"),
        ("wind_speed = 0", "wind_speed", ">= 3 m/s"),
        ("wind_speed = -2.5", "wind_speed", "<= 25 m/s"),
        ("wind_speed = nan", "wind_speed", "finite"),
        ("wind_speed = inf", "wind_speed", "finite"),
        ('wind_speed = "12"', "wind_speed", "a number"),
        ("seed = 1.5", "seed", "an integer"),
        ("seed = true", "seed", "an integer"),
        ("direction_deg = 45", "direction_deg", "<= 30 deg"),
        ('turbulence_class = "D"', "turbulence_class", "'A+', 'A', 'B', 'C'"),
        ("colour = 1", "colour", "known keys"),
        ("duration = 864000", "duration", "<= 3600 s"),
        ("transient = 300\nduration = 200", "transient", "< duration"),
    ],
)
def test_bad_case_values_name_the_field_and_the_range(text, field, fragment):
    with pytest.raises(ConfigError) as err:
        load_toml(Case, text)
    assert err.value.field == field
    assert fragment in str(err.value)


def test_integer_floats_are_accepted_for_integer_fields_and_ints_for_floats():
    case = load_toml(Case, "seed = 4.0\nwind_speed = 10")
    assert case.seed == 4 and isinstance(case.seed, int)
    assert case.wind_speed == 10.0 and isinstance(case.wind_speed, float)


def test_constructor_validates_too():
    with pytest.raises(ConfigError, match="wind_speed"):
        Case(wind_speed=float("nan"))
    with pytest.raises(ConfigError, match="output_dt"):
        SimulationConfig(dt=0.05, output_dt=0.075)


def test_box_cover_rule_and_power_of_two_helper():
    assert BoxConfig.covering(14.0, 700.0) == BoxConfig()  # dx follows each case: dx = U T / nx
    assert BoxConfig().for_case(14.0, 700.0).length_x == pytest.approx(9800.0)
    box = BoxConfig.covering(14.0, 700.0, dx=1.2)
    assert box.nx == 8192 and box.length_x == pytest.approx(9830.4)
    box.check_covers(14.0, 700.0, 178.3)
    with pytest.raises(ConfigError) as err:
        box.check_covers(14.0, 800.0, 178.3)
    assert err.value.field == "duration" and "box.nx" in str(err.value)
    with pytest.raises(ConfigError, match="ny"):
        BoxConfig(ny=16).check_covers(10.0, 100.0, 178.3)
    with pytest.raises(ConfigError, match="ny_domain"):  # a periodic image closer than the rotor
        BoxConfig(ny_domain=48).check_covers(10.0, 100.0, 178.3)
    with pytest.raises(ConfigError, match="GB"):
        BoxConfig(nx=2**17, ny=512, nz=512)


def test_canonical_json_is_order_independent_and_si():
    a = canonical_json(Case(direction=math.radians(8)))
    b = canonical_json(load_toml(Case, "direction_deg = 8.0"))
    assert a == b and '"direction":0.13962634015954' in a


def test_every_field_states_unit_and_help():
    for cls in (BoxConfig, Case, SimulationConfig, SiteConfig):
        for spec in field_specs(cls).values():
            assert spec.help and spec.unit


def test_config_errors_cross_a_process_boundary_whole():
    """A pool's worker raises them in the parent: pickled, the error keeps its type, message and
    fields (a subclass with other arguments too)."""
    from tlac_core.io.timeseries import ReadError

    for err in (ConfigError("batch_size", 0, ">= 1"), ReadError("run.out", "channel count", 7, "1..5")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err)
        assert (back.field, back.value, back.allowed) == (err.field, err.value, err.allowed)
