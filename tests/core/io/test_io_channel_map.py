"""Channel maps: unit and sign conversions by hand, the presets on real channel tables, and the
errors for a missing, ambiguous or mis-united channel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from io_helpers import FIXTURES, hawc2io
from openfast_io.FAST_output_reader import FASTOutputFile

from tlac_core.io import TimeSeries, apply_map, load_channel_map, parse_sel, read_result
from tlac_core.io.channel_map import parse_channel_map, to_si
from tlac_core.schema import ConfigError


def _ts(names, units, descs=None, n=4):
    data = np.arange(n * len(names), dtype=float).reshape(n, len(names)) + 1.0
    return TimeSeries(np.arange(n, dtype=float), list(names), list(units), list(descs or [""] * len(names)), data,
                      "test")


@pytest.mark.parametrize(("unit", "si", "factor"), [
    ("kN-m", "N m", 1e3), ("kN·m", "N m", 1e3), ("kNm", "N m", 1e3), ("MN-m", "N m", 1e6),
    ("rpm", "rad/s", math.pi / 30),
    ("deg", "rad", math.pi / 180), ("kW", "W", 1e3), ("deg/s", "rad/s", math.pi / 180), ("m/s", "m/s", 1.0),
])
def test_units(unit, si, factor):
    assert to_si(unit)[0] == si and to_si(unit)[1] == pytest.approx(factor, rel=1e-15)


def test_sign_combine_wrap_by_hand():
    m = parse_channel_map("""
[channels.tower_base_fa]
source = "M"
unit = "kNm"
sign = -1
[channels.pitch]
source = ["P1", "P2"]
combine = "mean"
unit = "deg"
[channels.azimuth]
source = "Az"
unit = "deg"
wrap = true
""", "hand")
    ts = _ts(["M", "P1", "P2", "Az"], ["kNm", "deg", "deg", "deg"])
    ts.data[:, 3] = [-90.0, 0.0, 360.0, 450.0]
    arrays, units, prov = apply_map(ts, m)
    np.testing.assert_allclose(arrays["tower_base_fa"], -1e3 * ts.data[:, 0])
    np.testing.assert_allclose(arrays["pitch"], np.radians((ts.data[:, 1] + ts.data[:, 2]) / 2))
    np.testing.assert_allclose(arrays["azimuth"], [1.5 * math.pi, 0.0, 0.0, 0.5 * math.pi], atol=1e-12)
    assert units["tower_base_fa"][0] == "N m" and prov["pitch"]["columns"] == [2, 3]


def test_missing_channel_is_named():
    with pytest.raises(ConfigError, match=r"openfast: blade_root_moop_1.*RootMyc1"):
        apply_map(read_result(FIXTURES / "AOC_WSt.outb").series, load_channel_map("openfast"))


def test_ambiguous_channel_is_named():
    m = parse_channel_map('[channels.tower_base_fa]\nsource = "Mx coo: tower"\nunit = "kNm"\n', "amb")
    h = parse_sel(hawc2io("hawc2bin_chantest_3.sel").read_text(encoding="latin-1"))
    ts = _ts(h["names"], h["units"], h["descriptions"])
    with pytest.raises(ConfigError, match=r"amb: tower_base_fa.*Mx coo: tower.*columns 23, 26"):
        apply_map(ts, m)


def test_unit_mismatch_is_refused():
    m = parse_channel_map('[channels.rotor_speed]\nsource = "W"\nunit = "rpm"\n', "u")
    with pytest.raises(ConfigError, match="rotor_speed"):
        apply_map(_ts(["W"], ["kN"]), m)


@pytest.mark.parametrize(("text", "field"), [
    ('[channels.rotor_speed]\nsource = "W"\nunit = "furlong"\n', "unit"),
    ('[channels.rotor_speed]\nsource = "W"\nunit = "kNm"\n', "unit"),   # not tlac's rad/s
    ('[channels.rotor_speed]\nsource = "W"\nunit = "rpm"\nsign = 2\n', "sign"),
    ('[channels.rotor_speed]\nunit = "rpm"\n', "source"),
    ('[channels.rotor_speed]\nsource = "W"\nunit = "rpm"\nscale = 3\n', "scale"),
    ('[channels.Bad-Name]\nsource = "W"\nunit = "rpm"\n', "Bad-Name"),
    ("not toml [", "m"),
])
def test_bad_map_names_the_field(text, field):
    with pytest.raises(ConfigError, match=field):
        parse_channel_map(text, "m")


def test_dtu10mw_preset_on_the_dtu10mw_channel_table():
    """Every entry of the DTU 10 MW preset finds exactly one channel of a HAWC2 12.4 DTU 10 MW .sel."""
    h = parse_sel(hawc2io("hawc2bin_chantest_3.sel").read_text(encoding="latin-1"))
    ts = _ts(h["names"], h["units"], h["descriptions"])
    m = load_channel_map("dtu10mw-hawc2")
    _, _, prov = apply_map(ts, m)
    assert len(prov) == len(m.entries)
    cols = {k: v["columns"][0] for k, v in prov.items()}
    # hand-read from the .sel: 32-40 blade-root Mx/My/Mz, 23 tower base Mx, 2-8 bearings, 169/171 DLL 2
    assert cols["blade_root_moop_1"] == 32 and cols["blade_root_mip_3"] == 39 and cols["tower_base_fa"] == 23
    assert (cols["azimuth"], cols["rotor_speed"], cols["pitch_1"], cols["pitch_3"]) == (2, 3, 4, 8)
    assert (cols["power_electrical"], cols["generator_torque"]) == (169, 171)


def test_openfast_preset_physics_on_test2():
    """On the NREL 5 MW run: the three in-plane root moments carry the rotor torque (RotTorq, an
    independent ElastoDyn output), the out-of-plane ones are thrust-wise positive, the tower base
    moment is positive and about thrust x hub height; units in SI."""
    path = FIXTURES / "Test2.outb"
    arrays, _, _ = apply_map(read_result(path).series, load_channel_map("openfast"))
    o = FASTOutputFile(str(path))
    col = {n: o.data[:, i] for i, n in enumerate(o.info["attribute_names"])}
    mip = sum(arrays[f"blade_root_mip_{i}"] for i in (1, 2, 3))
    assert mip.mean() == pytest.approx(1e3 * col["RotTorq"].mean(), rel=0.05)
    assert min(arrays[f"blade_root_moop_{i}"].mean() for i in (1, 2, 3)) > 0
    thrust_moment = 1e3 * col["RotThrust"].mean() * 90.0  # NREL 5 MW hub height 90 m
    assert arrays["tower_base_fa"].mean() == pytest.approx(thrust_moment, rel=0.3)
    np.testing.assert_allclose(arrays["rotor_speed"], col["RotSpeed"] * math.pi / 30, rtol=1e-12)
    np.testing.assert_allclose(arrays["power_electrical"], 1e3 * col["GenPwr"], rtol=1e-12)
    assert np.all((arrays["azimuth"] >= 0) & (arrays["azimuth"] < 2 * math.pi))


def test_description_regex_sees_single_blanks():
    """HAWC2 pads descriptions with runs of blanks; a map's regex is matched with single blanks."""
    m = parse_channel_map('[channels.tower_base_fa]\nsource = "Mx"\nunit = "kNm"\ndescription = "nodenr: 1 coo"\n', "d")
    ts = _ts(["Mx", "Mx"], ["kNm", "kNm"], ["MomentMx Mbdy:tower nodenr:   1 coo: tower", "nodenr:  20 coo: tower"])
    assert apply_map(ts, m)[2]["tower_base_fa"]["columns"] == [1]
