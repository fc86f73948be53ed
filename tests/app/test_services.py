"""app.services against the small case set in a temporary store: parameters and their errors,
TOML in and out, the replay preview (equal to tlac_core called directly, memoised per detector
statistics), the closed-loop run into the store and everything read back from it."""

from __future__ import annotations

import base64
import dataclasses

import numpy as np
import pytest

from app import services
from app.services import BaselineMissing, Services, check_params, default_values, values_of
from tlac_core.analysis.replay import replay
from tlac_core.analysis.thresholds import compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError, field_specs
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.evaluation import held_out_cases
from tlac_core.workflow.reports import tlac_report
from tlac_core.workflow.runs import load_runs
from tlac_core.workflow.tlac import auto_cutoff, prepare_tlac


@pytest.fixture(scope="module")
def svc(env):
    return Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)


# ----------------------------------------------------------------------------- parameters
def test_every_tlac_parameter_has_a_control_with_its_metadata():
    fields = {f.name: f for f in services.param_fields()}
    specs = field_specs(TlacParams)
    assert set(fields) == set(specs)
    assert (fields["p_lim"].lo, fields["p_lim"].hi, fields["p_lim"].kind) == (0.3, 1.0, "float")
    assert fields["t_bs"].unit == "s" and fields["t_bs"].range_text == "5–600 s"
    assert fields["cutoff"].optional and fields["cutoff"].unit == "Hz"
    assert fields["strategy"].choices == specs["strategy"].choices
    assert fields["long_buffer"].kind == "bool"
    for name, f in fields.items():
        assert f.help == specs[name].help and f.default == getattr(TlacParams(), name)


def test_valid_values_give_params_and_the_auto_cutoff_is_none():
    check = check_params({**default_values(), "quantile": 0.9, "cutoff": None})
    assert check.ok and check.errors == {}
    assert check.params == TlacParams(quantile=0.9)
    assert values_of(check.params)["cutoff"] is None


def test_every_bad_field_gets_the_config_error_text():
    check = check_params({**default_values(), "p_lim": 1.5, "t_bs": None, "u_lb": 20.0})
    assert not check.ok and check.params is None
    assert check.errors["p_lim"] == f"p_lim: 1.5 is not accepted; allowed: {field_specs(TlacParams)['p_lim'].allowed()}"
    assert "<= 1" in check.errors["p_lim"]
    assert check.errors["t_bs"].startswith("t_bs: empty or not a number; allowed: a number >= 5 s")
    assert check.errors["u_lb"].startswith("u_lb: 20 is not accepted; allowed: < u_ub")  # the cross-field rule


def test_unknown_parameter_is_rejected():
    assert "unknown" in check_params({"quantile": 0.8, "bogus": 1}).errors["bogus"]


def test_params_toml_round_trip_and_tlac_table():
    p = TlacParams(quantile=0.95, p_lim=0.7, cutoff=0.09, statistics="std")
    text = services.params_toml(p, "0123456789ab", "thresholds held-out")
    assert "# setup 0123456789ab (thresholds held-out)" in text
    assert services.params_from_toml(text) == p
    assert services.params_from_toml("[tlac]\nquantile = 0.9\n") == TlacParams(quantile=0.9)


@pytest.mark.parametrize("text, field", [
    ("quantile = 2.0\n", "quantile"),
    ("bogus = 1\n", "bogus"),
    ("__import__('os').system('true')\n", "file"),  # not TOML: never executed, a parse error
    ("p_lim = 'import os'\n", "p_lim"),
])
def test_bad_toml_is_refused_with_the_field(text, field):
    with pytest.raises(ConfigError) as err:
        services.params_from_toml(text)
    assert err.value.field == field


def _data_url(raw: bytes) -> str:
    return "data:application/octet-stream;base64," + base64.b64encode(raw).decode()


def test_upload_decoding_limits_size_and_kind():
    assert services.decode_upload(_data_url(b"quantile = 0.9\n"), 1024) == "quantile = 0.9\n"
    with pytest.raises(ConfigError, match="at most 100 bytes"):
        services.decode_upload(_data_url(b"#" * 101), 100)
    with pytest.raises(ConfigError, match="UTF-8"):
        services.decode_upload(_data_url(b"\xff\xfe\x00"), 100)
    with pytest.raises(ConfigError, match="base64"):
        services.decode_upload("data:text/plain;base64,@@@", 100)
    with pytest.raises(ConfigError):
        services.decode_upload(None, 100)


# ----------------------------------------------------------------------------- baseline and preview
def test_baseline_status_of_the_built_and_of_an_empty_store(svc, env, tmp_path):
    # the first-use build: the 8 cases of the set and the 4 of its held-out threshold set
    assert svc.baseline_status() == (0, 12)
    assert svc.baseline_ready()
    empty = Services(tmp_path / "empty", str(env.set_file), threshold_set=str(env.thr_file))
    assert empty.baseline_status() == (12, 12) and not empty.baseline_ready()
    with pytest.raises(BaselineMissing) as err:
        empty.baseline()
    assert (err.value.missing, err.value.total) == (8, 8)
    with pytest.raises(BaselineMissing) as err:
        empty.threshold_baseline()
    assert (err.value.missing, err.value.total) == (4, 4)


def test_the_default_threshold_set_is_tlac_cores_and_a_shared_seed_is_refused(env, tmp_path):
    default = Services(tmp_path / "s", str(env.set_file))
    assert default.threshold_cases == held_out_cases(env.case_set.cases())
    assert set(default.threshold_seeds()).isdisjoint(default.seeds())
    assert default.threshold_seeds("in-sample") == default.seeds() == [1, 2]
    with pytest.raises(ConfigError, match="threshold_cases"):
        Services(tmp_path / "s", str(env.set_file), threshold_set=str(env.set_file))


def test_the_threshold_note_lists_both_seed_lists_and_labels_in_sample(svc):
    held = svc.threshold_note()
    assert "held out" in held and "seeds 101" in held and "evaluated on seeds 1, 2" in held
    inside = svc.threshold_note("in-sample")
    assert "in-sample" in inside and "optimistic" in inside and "101" not in inside
    with pytest.raises(ConfigError, match="thresholds"):
        svc.threshold_note("heldout")


@pytest.mark.parametrize("mode", ["held-out", "in-sample"])
def test_preview_equals_tlac_core_called_directly(svc, env, mode):
    """Held out: cut-off and thresholds from the threshold set's runs, replayed on the evaluated
    set's (as run_tlac does); in-sample: both from the evaluated runs."""
    p = env.params
    pv = svc.preview(p, mode)
    base = load_runs(Store(env.cache), default_setup(), env.case_set.cases())
    source = base if mode == "in-sample" else load_runs(Store(env.cache), default_setup(), env.threshold_set.cases())
    f_c = auto_cutoff(source)
    thr = compute_thresholds(source, p, f_c)
    direct = replay(base, p, thr.table, f_c, default_setup().turbine.generator.rated_power)
    assert pv.cutoff == pytest.approx(f_c) and pv.cutoff_auto and pv.threshold_mode == mode
    assert pv.thresholds.table == thr.table
    np.testing.assert_array_equal(pv.replay.power_setpoint, direct.power_setpoint)
    assert pv.replay.by_dlc == direct.by_dlc
    s = pv.summary
    assert s["derated_etm"] == direct.by_dlc["etm"]["derated_fraction"]
    assert s["energy_ntm_pct"] == direct.by_dlc["ntm"]["energy_cost_pct"]


def test_a_q_move_reuses_the_detector_statistics_and_raises_the_thresholds(svc, env):
    lo, hi = svc.preview(env.params), svc.preview(dataclasses.replace(env.params, quantile=0.95))
    assert hi.replay.statistics is lo.replay.statistics  # memoised per (cut-off, T_BS, T_BL)
    assert np.all(np.array(hi.thresholds.table.mean) >= np.array(lo.thresholds.table.mean))
    assert np.all(np.array(hi.thresholds.table.std) >= np.array(lo.thresholds.table.std))
    for dlc in ("ntm", "etm"):  # higher thresholds never derate more often
        assert hi.replay.by_dlc[dlc]["derated_fraction"] <= lo.replay.by_dlc[dlc]["derated_fraction"] + 1e-12
    other = svc.preview(dataclasses.replace(env.params, t_bs=40.0))
    assert other.replay.statistics is not lo.replay.statistics


def test_a_fixed_cutoff_is_used_as_given(svc, env):
    pv = svc.preview(dataclasses.replace(env.params, cutoff=0.05))
    assert pv.cutoff == 0.05 and not pv.cutoff_auto


# ----------------------------------------------------------------------------- closed loop
@pytest.fixture(scope="module")
def ran(svc, env):
    """The closed-loop run of env.params (once for this module), with its progress reports."""
    assert svc.closed_loop(env.params) is None
    assert svc.closed_loop_status(env.params) == (8, 8)
    reports = []
    result = svc.run_closed_loop(env.params, lambda done, total: reports.append((done, total)))
    return result, reports


def test_run_stores_the_closed_loop_under_the_setup_of_prepare_tlac(svc, env, ran):
    result, reports = ran
    thr_base = load_runs(Store(env.cache), default_setup(), env.threshold_set.cases())
    expected = prepare_tlac(env.params, default_setup(), thr_base).setup  # held-out: the default
    assert result["setup"] == expected.digest and result["computed"] == 8 and result["thresholds"] == "held-out"
    done = [d for d, _ in reports]
    assert done == sorted(done) and reports[-1] == (8, 8)
    assert svc.closed_loop_status(env.params) == (0, 8)
    cl = svc.closed_loop(env.params)
    assert cl.setup_digest == expected.digest
    psp = np.asarray(cl.tlac["power_setpoint"])
    assert psp.max() <= 1.0 + 1e-12 and psp.min() >= env.params.p_lim - 1e-9
    direct = load_runs(Store(env.cache), expected, env.case_set.cases())
    np.testing.assert_array_equal(cl.tlac["power_setpoint"], direct["power_setpoint"])


def test_a_new_process_finds_the_run_in_the_store(env, ran):
    fresh = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=0)
    assert fresh.closed_loop_status(env.params) == (0, 8)
    assert fresh.closed_loop(env.params) is not None
    assert fresh.closed_loop(dataclasses.replace(env.params, p_lim=0.6)) is None


def test_exceedance_and_energy_before_and_after_the_run(svc, env, ran):
    other = dataclasses.replace(env.params, p_lim=0.5)
    before = svc.exceedance(other)
    assert before.tlac is None and before.compare is None and set(before.baseline) >= {"tower_base_fa"}
    assert svc.energy(other) is None
    after = svc.exceedance(env.params, (0.1, 0.01))
    assert set(after.compare["probability"]) == {0.1, 0.01}
    assert set(after.compare["channel"]) == set(after.baseline)
    row = after.compare.iloc[0]
    assert row["change"] == pytest.approx(row["tlac"] - row["baseline"])
    energy = svc.energy(env.params)
    assert set(energy.loss.by_dlc["model"]) == {"NTM", "ETM"}
    assert list(energy.aep.table["wind_speed"]) == [12.0, 14.0]
    if not energy.events.empty:
        assert (energy.events["duration"] > 0).all()


def test_history_lists_the_run_with_its_parameters_and_report(svc, env, ran):
    table = svc.history()
    assert len(table) == 1
    row = table.iloc[0]
    assert row["setup"] == ran[0]["setup"]
    assert (row["t_bs"], row["t_bl"], row["p_lim"]) == (30.0, 120.0, 0.8)
    cl = svc.closed_loop(env.params)
    rep = tlac_report(cl.baseline, cl.tlac)
    assert row["energy_loss_aep_pct"] == pytest.approx(rep["energy_loss_pct"]["aep"])
    assert row["tower_fa_reduction_pct"] == pytest.approx(-rep["load_change_pct"]["tower_fa"]["p0.01"])
    assert bool(row["pareto"])  # alone on the plot, nothing dominates it
    assert svc.params_of_setup(row["setup"]) == env.params
    assert row["thresholds"] == "held-out" == svc.mode_of_setup(row["setup"])


def test_warm_up_fills_the_memos(env):
    fresh = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=0)
    fresh.warm_up()
    assert fresh._preview.peek(("held-out", services.params_key(TlacParams()))) is not None
    assert fresh._one.peek("coherence") is not None
