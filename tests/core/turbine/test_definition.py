"""Turbine definition files: the packaged DTU 10 MW and bad files."""

import re

import pytest

from tlac_core.schema import ConfigError, dump_toml
from tlac_core.turbine.definition import default_turbine_path, load_turbine


def test_packaged_dtu10mw_headline_figures(turbine):
    assert turbine.rotor_diameter == pytest.approx(178.3, abs=0.1)
    assert turbine.rotor.hub_height == pytest.approx(119.0)
    assert turbine.drivetrain.gearbox_ratio == 50
    assert turbine.generator.efficiency == 0.94
    assert turbine.tower.frequency == pytest.approx(0.25, abs=0.03)
    assert turbine.blade.flap_frequency == pytest.approx(0.62, abs=0.06)
    assert len(turbine.airfoils) == 6


def test_another_file_of_the_same_format_loads(tmp_path, turbine):
    path = tmp_path / "copy.toml"
    path.write_text(dump_toml(turbine))
    again = load_turbine(path)
    assert again == turbine and again.digest == turbine.digest


def _edited(tmp_path, pattern, replacement, count=1):
    text = default_turbine_path().read_text()
    new, n = re.subn(pattern, replacement, text, count=count, flags=re.M)
    assert n, pattern
    path = tmp_path / "bad.toml"
    path.write_text(new)
    return path


@pytest.mark.parametrize(
    "pattern, replacement, field",
    [
        (r"^tower_top_height = .*\n", "", "rotor.tower_top_height"),
        (r"^\[tower\]\n(.*\n)*?(?=\[)", "", "tower"),
        (r"^chord = \[\s*5\.38", "chord = [ -5.38", "blade.chord[0]"),
        (r"^radius = \[\s*2\.8,\s*4\.8", "radius = [ 2.8, 2.0", "blade.radius"),
        (r"aoa_deg = \[\s*-180\.0", "aoa_deg = [ -170.0", "airfoils[0].aoa_deg"),
        (r"^efficiency = 0\.94", "efficiency = 1.5", "generator.efficiency"),
        (r"^nacelle_cog_height = 2\.449", "nacelle_cog_height = 99.0", "tower_structure.nacelle_cog_height"),
        (r"^    115\.63,\n\]", "    110.0,\n]", "tower_structure.height"),
        (r"^bending_stiffness = \[\n    1767360000000\.0", "bending_stiffness = [\n    -1.0",
         "tower_structure.bending_stiffness[0]"),
        (r"^flap_stiffness = \[\n", "flap_stiffness = [\n    1.0,\n", "blade_structure.flap_stiffness"),
        (r"^colour = ", "", None),
    ],
)
def test_bad_files_name_the_field(tmp_path, pattern, replacement, field):
    if field is None:  # an unknown key
        path = _edited(tmp_path, r"^\[rotor\]\n", "[rotor]\ncolour = 1\n")
        field = "rotor.colour"
    else:
        path = _edited(tmp_path, pattern, replacement)
    with pytest.raises(ConfigError) as err:
        load_turbine(path)
    assert err.value.field.startswith(field), str(err.value)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="turbine"):
        load_turbine(tmp_path / "nope.toml")
