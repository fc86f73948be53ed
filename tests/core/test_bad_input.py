"""Bad input anywhere gives a ConfigError naming the field before work starts; property-based
tests (hypothesis) over the validators and the TOML loader find no other exception."""

import math
import subprocess
import sys

import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from tlac_core.config import BoxConfig, Case, SimulationConfig, SiteConfig
from tlac_core.control.baseline import BaselineParams
from tlac_core.control.tlac import TlacParams
from tlac_core.estimation.calibration import EstimatorConfig
from tlac_core.schema import ConfigError, field_specs, from_dict, load_toml
from tlac_core.simulation.cases import MAX_CASES, CaseSet

PARAM_CLASSES = [Case, BoxConfig, SimulationConfig, SiteConfig, TlacParams, CaseSet, EstimatorConfig]

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=30),
    st.lists(st.floats(allow_nan=True), max_size=5), st.dictionaries(st.text(max_size=5), st.integers(), max_size=3),
)


@pytest.mark.parametrize("cls", PARAM_CLASSES, ids=lambda c: c.__name__)
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_validators_raise_only_config_errors(cls, data):
    keys = [s.key for s in field_specs(cls).values()] + ["unknown_key"]
    mapping = data.draw(st.dictionaries(st.sampled_from(keys), scalars, max_size=4))
    try:
        obj = from_dict(cls, mapping)
    except ConfigError as err:
        assert err.field and err.allowed
    else:
        assert isinstance(obj, cls)


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=200))
def test_toml_loader_on_arbitrary_text(text):
    try:
        load_toml(TlacParams, text)
    except ConfigError:
        pass


@settings(max_examples=100, deadline=None)
@given(value=st.floats(allow_nan=True, allow_infinity=True))
def test_numbers_out_of_range_or_not_finite_name_the_field(value):
    text = tomli_w.dumps({"p_lim": value}) if math.isfinite(value) else f"p_lim = {value}"
    try:
        p = load_toml(TlacParams, text)
    except ConfigError as err:
        assert err.field == "p_lim" and ("0.3" in err.allowed)
    else:
        assert 0.3 <= p.p_lim <= 1.0


def test_absurd_sizes_are_refused_before_work():
    with pytest.raises(ConfigError) as err:
        CaseSet(wind_speeds=tuple(float(u) for u in range(4, 25)), seeds=tuple(range(1, 48001)),
                directions=(0.0,))  # about a million cases
    assert err.value.field == "cases" and str(MAX_CASES) in str(err.value)
    with pytest.raises(ConfigError, match="duration"):
        Case(duration=10 * 86400.0)
    with pytest.raises(ConfigError, match="nx"):
        BoxConfig(nx=2**17, ny=512, nz=512)


def test_baseline_params_cross_checks():
    from tlac_core.control.baseline import load_controller

    p = load_controller()
    with pytest.raises(ConfigError, match="min_speed_rpm"):
        p.replace(min_speed=2.0)
    assert isinstance(p, BaselineParams)


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "import sys; from tlac_core.cli import main; sys.exit(main())", *args],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args, field", [
    (["simulate", "--set", "nope.toml"], "set"),
    (["simulate", "--executor", "mpi"], "--executor"),
    (["simulate", "--workers", "0"], "--workers"),
    (["simulate", "--controller", "pid"], "--controller"),
    (["steady", "--wind-speeds", "nan"], "--wind-speeds"),
    (["steady", "--wind-speeds", "1:100:0"], "--wind-speeds"),
    (["report", "tlac", "--params", "missing.toml"], "--params"),
    (["sweep", "--grid", "missing.toml"], "grid"),
])
def test_cli_bad_input_exit_code_2_without_traceback(args, field, tmp_path):
    res = _cli(*args, *(["--cache-dir", str(tmp_path)] if args[0] in ("simulate", "report", "sweep") else []))
    assert res.returncode == 2, res.stderr
    assert field in res.stderr and "Traceback" not in res.stderr


def test_cli_bad_toml_file(tmp_path):
    bad = tmp_path / "set.toml"
    bad.write_text("[cases]\nwind_speeds = [10.0, -3.0]\n")
    res = _cli("simulate", "--set", str(bad), "--cache-dir", str(tmp_path))
    assert res.returncode == 2 and "cases.wind_speeds[1]" in res.stderr and "Traceback" not in res.stderr
    params = tmp_path / "p.toml"
    params.write_text("quantile = 'high'\n")
    res = _cli("report", "tlac", "--params", str(params), "--cache-dir", str(tmp_path))
    assert res.returncode == 2 and "quantile" in res.stderr
