"""Held-out threshold sets, the ceiling's setup, presets, and the keys and numbers of the TLAC report."""

import io
import json
import math
from contextlib import redirect_stdout

import numpy as np
import pandas as pd
import pytest

from tlac_core.analysis.runs import CASE_COLUMNS, RunData
from tlac_core.cli._output import print_json
from tlac_core.cli.report import print_text
from tlac_core.control.tlac import PRESETS, TlacParams, combine_setpoints, preset, preset_of
from tlac_core.schema import ConfigError
from tlac_core.simulation.cases import CaseSet, reference_set, resolve_case_set, study_set, threshold_set
from tlac_core.simulation.setup import default_setup
from tlac_core.workflow.evaluation import case_set_of, ceiling_setup, check_disjoint, held_out_cases
from tlac_core.workflow.reports import report_row, tlac_report


def test_threshold_sets_are_disjoint_from_the_evaluation_and_cover_the_band():
    for ev in (reference_set(), study_set(), CaseSet(seeds=(101, 102, 103, 104, 105, 106, 107, 108, 109))):
        thr = threshold_set(ev)
        assert not set(thr.seeds) & set(ev.seeds)
        assert len(thr.seeds) == 6
        assert {8.0, 16.0} <= set(thr.wind_speeds) and set(ev.wind_speeds) <= set(thr.wind_speeds)
        assert (thr.models, thr.turbulence_classes, thr.directions, thr.duration, thr.transient) == (
            ev.models, ev.turbulence_classes, ev.directions, ev.duration, ev.transient)
    assert threshold_set().wind_speeds == (8.0, 10.0, 12.0, 14.0, 16.0)
    assert threshold_set().size == 60 and study_set().size == 72
    assert resolve_case_set("study").seeds == tuple(range(1, 13))
    assert resolve_case_set("threshold").seeds == (101, 102, 103, 104, 105, 106)
    # derived from a list of cases as run_tlac does it: the same set
    cases = reference_set().cases()
    assert case_set_of(cases).cases() == cases
    assert held_out_cases(cases) == threshold_set(reference_set()).cases()
    check_disjoint(held_out_cases(cases), cases)
    with pytest.raises(ConfigError, match="disjoint"):
        check_disjoint(CaseSet(seeds=(5, 6, 7)).cases(), cases)


def test_the_ceiling_derates_fully_whenever_in_the_band():
    params = preset("paper")
    setup = ceiling_setup(params, default_setup(), cutoff=0.08)
    p = setup.tlac
    assert (p.p_lim, p.u_lb, p.u_ub, p.strategy, p.long_buffer, p.cutoff) == (0.8, 8.0, 16.0, "torque", False, 0.08)
    # same ceiling (same store key) for every q, delta_UB, T_BS of one p_lim and band
    other = ceiling_setup(TlacParams(quantile=0.95, ub_factor=3.0, t_bs=30.0), default_setup(), cutoff=0.08)
    assert other.digest == setup.digest
    thr = setup.thresholds
    u = np.array([7.9, 8.0, 12.0, 16.0, 16.1])
    x = np.full(u.size, 1e-6)  # the faintest shear
    psp = combine_setpoints(p, x, x, thr.at("mean", u), thr.at("std", u), u, np.ones(u.size, bool))
    np.testing.assert_array_equal(psp, [1.0, 0.8, 0.8, 0.8, 1.0])


def test_presets():
    assert set(PRESETS) == {"paper", "default"}
    paper = preset("paper")
    assert (paper.quantile, paper.p_lim, paper.ub_factor, paper.t_bs, paper.long_buffer) == (0.8, 0.8, 1.05, 60.0,
                                                                                            False)
    assert preset("default") == TlacParams() and preset_of(paper) == "paper" and preset_of(TlacParams(q := 0.9)) is None
    assert q == 0.9
    with pytest.raises(ConfigError, match="preset"):
        preset("fast")


def test_params_file_overrides_the_preset(tmp_path):
    from tlac_core.cli._tlac import load_params

    f = tmp_path / "p.toml"
    f.write_text("[tlac]\np_lim = 0.7\n")
    p = load_params(str(f), "paper")
    assert (p.p_lim, p.ub_factor, p.long_buffer) == (0.7, 1.05, False)
    assert load_params(None, "paper") == preset("paper")


DT = 0.1
TIME = np.round(np.arange(7001) * DT, 10)


def _runs(rng_seed: int, scale: float = 1.0, power: float = 1.0) -> RunData:
    """Synthetic NTM/ETM runs at 10 and 12 m/s, 4 seeds; loads multiplied by ``scale`` and power by
    ``power`` (the same turbulence otherwise)."""
    rng = np.random.default_rng(rng_seed)
    rows, n = [], 16
    for model in ("NTM", "ETM"):
        for v in (10.0, 12.0):
            for s in (1, 2, 3, 4):
                rows.append(dict(model=model, dlc="1.2" if model == "NTM" else "1.3", wind_speed=v, seed=s,
                                 direction_deg=0.0, turbulence_class="A", transient=100.0, label=f"{model}{v}{s}"))
    t = TIME[None, :]
    f = rng.uniform(0.1, 0.4, (n, 1))
    ch = {}
    for k, name in enumerate(("tower_base_fa", "blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3",
                              "shaft_resultant", "shaft_tilt", "shaft_yaw")):
        ch[name] = scale * (5e7 + 1e7 * np.sin(2 * np.pi * f * t + k) * (1 + 0.5 * np.sin(0.013 * t + k))
                            + 3e6 * np.repeat(rng.standard_normal((n, 701)), 10, axis=1)[:, :TIME.size])
    ch["azimuth"] = np.mod(2 * np.pi * 0.15 * t, 2 * np.pi) * np.ones((n, 1))
    ch["power_electrical"] = power * 8e6 * np.ones((n, TIME.size))
    ch["power_setpoint"] = np.ones((n, TIME.size))
    units = {k: ("N m", "") for k in ch} | {"azimuth": ("rad", ""), "power_electrical": ("W", ""),
                                            "power_setpoint": ("-", "")}
    return RunData(TIME, ch, pd.DataFrame(rows, columns=list(CASE_COLUMNS)), units)


def _flat_ok(nested, leaf):
    return all(set(v) == {"p0.1", "p0.01"} and all(leaf(x) for x in v.values()) for v in nested.values())


def test_report_keys_nesting_and_numbers():
    base, tlac, ceil = _runs(1), _runs(1, scale=0.9, power=0.95), _runs(1, scale=0.8, power=0.85)
    rep = tlac_report(base, tlac, ceiling=ceil, threshold_mode="held-out", threshold_seeds=(101, 102),
                      evaluation_seeds=(1, 2, 3, 4), n_boot=20)
    old = {"load_change_pct", "energy_loss_pct", "derated_fraction", "replay_s"}
    new = {"threshold_seeds", "evaluation_seeds", "ci90_pct", "per_dlc", "ceiling_pct", "del_change_pct", "fit"}
    assert old | new <= set(rep)
    loads = {"tower_fa", "blade_flap", "shaft"}
    assert set(rep["load_change_pct"]) == loads and _flat_ok(rep["load_change_pct"], lambda x: isinstance(x, float))
    assert _flat_ok(rep["ci90_pct"], lambda x: isinstance(x, list) and len(x) == 2)
    assert set(rep["per_dlc"]) == {"ntm", "etm"} and all(set(v) == loads for v in rep["per_dlc"].values())
    assert _flat_ok(rep["ceiling_pct"], lambda x: isinstance(x, float))
    assert set(rep["del_change_pct"]) == loads and set(rep["fit"]) == loads
    assert set(rep["fit"].values()) <= {"gumbel", "gev"}
    assert rep["threshold_seeds"] == [101, 102] and rep["evaluation_seeds"] == [1, 2, 3, 4]
    # every load scaled by 0.9 (ceiling 0.8), same turbulence: the fits are location-scale
    # equivariant, so every change is -10 % (ceiling -20 %, half of it), every interval degenerate
    for key, want in (("load_change_pct", -10.0), ("ceiling_pct", -20.0)):
        for by in rep[key].values():
            assert all(v == pytest.approx(want, abs=1e-3) for v in by.values())
    for dlc in rep["per_dlc"].values():
        assert all(v == pytest.approx(-10.0, abs=1e-3) for by in dlc.values() for v in by.values())
    assert all(lo == pytest.approx(-10, abs=1e-3) and hi == pytest.approx(-10, abs=1e-3)
               for by in rep["ci90_pct"].values() for lo, hi in by.values())
    assert all(rep["significant"][k][p] for k in loads for p in ("p0.1", "p0.01"))
    assert all(v == pytest.approx(0.5, abs=1e-4) for by in rep["ceiling_fraction"].values() for v in by.values())
    assert all(v == pytest.approx(-10.0, abs=1e-6) for v in rep["del_change_pct"].values())  # DEL linear in load
    assert rep["energy_loss_pct"]["ntm"] == pytest.approx(5.0) and rep["energy_loss_pct"]["aep"] == pytest.approx(5.0)
    assert rep["ceiling_energy_loss_pct"]["etm"] == pytest.approx(15.0)
    assert rep["aep_coverage"]["bins_m_s"] == [[9.0, 11.0], [11.0, 13.0]] and "Rayleigh" in rep["aep_coverage"][
        "distribution"]
    assert rep["blocks"] == {"pooled": 96, "ntm": 48, "etm": 48}
    assert any(w.startswith("ntm: p = 0.01") for w in rep["warnings"])  # 2/48 > 0.01
    assert not any(w.startswith("pooled: p = 0.1") for w in rep["warnings"])
    buf = io.StringIO()
    with redirect_stdout(buf):
        print_json(rep)
    assert json.loads(buf.getvalue())["ci90_pct"]["tower_fa"]["p0.01"][0] == pytest.approx(-10, abs=1e-3)
    row = report_row(rep)
    assert row["tower_fa_p0.01_ci_low"] == pytest.approx(-10, abs=1e-3) and row["del_shaft_pct"] == pytest.approx(-10)
    assert row["tower_fa_p0.01_of_ceiling"] == pytest.approx(0.5, abs=1e-4) and row["thresholds"] == "held-out"
    assert not math.isnan(row["tower_fa_reduction_pct"])


def test_in_sample_thresholds_are_labelled():
    base = _runs(2)
    rep = tlac_report(base, _runs(2, scale=0.95), threshold_mode="in-sample", threshold_seeds=(1, 2, 3, 4),
                      evaluation_seeds=(1, 2, 3, 4), n_boot=0)
    rep["preset"] = "default"
    buf = io.StringIO()
    with redirect_stdout(buf):
        print_text(rep, 16, 0.08, "abc")
    text = buf.getvalue()
    assert "IN-SAMPLE" in text and "held-out" not in text.splitlines()[1]
    rep["threshold_mode"] = "held-out"
    with redirect_stdout(buf := io.StringIO()):
        print_text(rep, 16, 0.08, "abc")
    assert "IN-SAMPLE" not in buf.getvalue() and "thresholds held-out" in buf.getvalue()


def test_threshold_runs_get_a_box_long_enough_for_16_m_per_s():
    from tlac_core.config import BoxConfig
    from tlac_core.workflow.evaluation import setup_covering

    setup = default_setup()  # dx follows each case: every box covers its own case
    assert setup_covering(setup, held_out_cases(reference_set().cases())) is setup
    fixed = default_setup(box=BoxConfig(nx=8192, dx=1.2))
    assert setup_covering(fixed, reference_set().cases()) is fixed  # 14 m/s x 700 s fits 9.8 km
    longer = setup_covering(fixed, held_out_cases(reference_set().cases()))
    assert longer.box.length_x >= 16.0 * 700.0 and longer.box.nx == 16384
    assert longer.box.replace(nx=fixed.box.nx) == fixed.box and longer.turbine == fixed.turbine
    assert longer.controller == fixed.controller and longer.estimator == fixed.estimator


def test_no_fraction_of_a_ceiling_that_does_not_lower_the_load():
    # the ceiling is the baseline's turbulence with other noise: its change has an interval
    # around 0, so TLAC's change as a fraction of it would be noise divided by noise
    rep = tlac_report(_runs(2), _runs(2, scale=0.9), n_boot=40, distribution="gumbel", ceiling=_runs(3))
    for load, by in rep["ceiling_ci90_pct"].items():
        for p, (lo, hi) in by.items():
            if lo <= 0.0 <= hi:
                assert rep["ceiling_fraction"][load][p] is None
    assert any(lo <= 0.0 <= hi for by in rep["ceiling_ci90_pct"].values() for lo, hi in by.values())


def test_report_intervals_bracket_the_change_when_the_turbulence_differs():
    # baseline and TLAC with different noise: intervals of finite width around each change
    rep = tlac_report(_runs(2), _runs(3, scale=0.95), n_boot=40, distribution="gumbel")
    for key, ci_key in (("load_change_pct", "ci90_pct"),):
        for load, by in rep[key].items():
            for p, v in by.items():
                lo, hi = rep[ci_key][load][p]
                assert lo < v < hi and hi - lo > 0.1, (load, p, lo, v, hi)
    assert set(rep["fit"].values()) == {"gumbel"}
    assert all(lo < hi for lo, hi in rep["del_ci90_pct"].values())


def test_sweep_grid_sits_on_the_preset(tmp_path):
    from tlac_core.workflow.sweep import load_grid

    f = tmp_path / "grid.toml"
    f.write_text("[base]\np_lim = 0.7\n[grid]\nquantile = [0.8, 0.9]\n")
    grid = load_grid(f, preset("paper"))
    assert [p.quantile for p in grid] == [0.8, 0.9]
    assert all((p.p_lim, p.ub_factor, p.long_buffer) == (0.7, 1.05, False) for p in grid)
    assert all(p.ub_factor == 1.5 for p in load_grid(f))  # without a preset: the defaults


def test_a_sweep_resolves_the_automatic_cut_off_once_and_keeps_explicit_ones(monkeypatch):
    """The automatic cut-off depends on the threshold runs alone: a sweep resolves it once for all
    the sets that ask for it, and a set with a cut-off of its own keeps it (the first set's too)."""
    from types import SimpleNamespace

    import tlac_core.analysis.replay as replay_module
    from tlac_core.simulation import runner
    from tlac_core.workflow import runs as runs_module
    from tlac_core.workflow import sweep as sweep_module

    auto = []

    def prepare(params, setup, runs, cutoff=None, statistics=None):
        if not (params.cutoff or cutoff):
            auto.append(params)  # here the real one computes the coherence of the threshold runs
        f = params.cutoff or cutoff or 0.111
        return SimpleNamespace(cutoff=f, setup=SimpleNamespace(digest=f"set-{f}", thresholds=None),
                               thresholds=SimpleNamespace(statistics=None))

    class Runs:  # compared by identity, as RunData
        def __init__(self, name):
            self.name = name

    thr_runs, base_runs = Runs("threshold"), Runs("baseline")
    filtered = []  # the low-pass of (runs, cut-off): once per cut-off and run set

    def run_tlac(store, params, cases, setup, **kw):
        return SimpleNamespace(prepared=prepare(params, setup, None), threshold_runs=thr_runs, baseline=base_runs,
                               replay=SimpleNamespace(elapsed_s=0.0), threshold_mode="held-out",
                               threshold_seeds=(), evaluation_seeds=())

    for name, stub in (("run_tlac", run_tlac), ("prepare_tlac", prepare), ("tlac_report", lambda *a, **k: {}),
                       ("report_row", lambda rep: {}), ("tradeoff_table", lambda rows: pd.DataFrame(rows)),
                       ("filtered_estimates", lambda runs, f: filtered.append((runs.name, f))),
                       ("detector_statistics", lambda *a, **k: None)):
        monkeypatch.setattr(sweep_module, name, stub)
    monkeypatch.setattr(replay_module, "replay", lambda *a, **k: SimpleNamespace(elapsed_s=0.0))
    monkeypatch.setattr(runner, "run_case_sets", lambda *a, **k: None)
    monkeypatch.setattr(runs_module, "load_runs", lambda *a, **k: None)
    for cutoffs, expected, n_auto, n_filtered in (((None, 0.2, None, None), [0.111, 0.2, 0.111, 0.111], 1, 4),
                                                  ((0.2, None, None), [0.2, 0.111, 0.111], 1, 2),
                                                  ((0.2, 0.3), [0.2, 0.3], 0, 2)):
        auto.clear()
        filtered.clear()
        grid = [TlacParams(cutoff=c) for c in cutoffs]
        table = sweep_module.sweep(None, grid, [], default_setup(), ceiling=False)
        assert list(table["cutoff_hz"]) == expected and len(auto) == n_auto, cutoffs
        # sets after the first filter each run set once per cut-off they share
        assert len(filtered) == n_filtered == len(set(filtered)), (cutoffs, filtered)


def test_report_options_reject_bad_input(capsys, tmp_path):
    from tlac_core.cli import main

    assert main(["report", "tlac", "--n-boot", "many", "--cache-dir", str(tmp_path)]) == 2
    assert "--n-boot: got 'many'; allowed: an integer in 0..10000" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:  # argparse: the choices are listed
        main(["report", "tlac", "--preset", "fast"])
    assert exc.value.code == 2 and "paper" in capsys.readouterr().err
