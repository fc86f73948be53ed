"""A vs B: the labels of what differs between parameter sets (hand-made dicts), and the Compare
tab's figures on two closed-loop sets of the small case set, against tlac_core's analysis
functions run directly on the stored runs (exceedance fits, energy loss per wind speed,
lifetime DELs, the time series) and the setup digests computed from prepare_tlac."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app import ids
from app.jobs import JobRecords
from app.services import Services
from app.services.compare import differing_params, set_labels
from app.settings import AppSettings
from app.views import AppContext, compare, history
from app.views.panel import params_store
from tests.app.test_callbacks import READY
from tests.app.test_result_strip import _check_view
from tlac_core.analysis.energy import energy_loss
from tlac_core.analysis.exceedance import exceedance, extremes
from tlac_core.analysis.fatigue import damage_rates, lifetime_del
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.runs import load_runs
from tlac_core.workflow.tlac import prepare_tlac


# ----------------------------------------------------------------------------- labels (no runs)
def test_differing_params_names_only_what_differs_in_declaration_order():
    a = {"quantile": 0.95, "p_lim": 0.6, "t_bs": 60.0, "strategy": "torque", "long_buffer": True}
    b = {"quantile": 0.8, "p_lim": 0.8, "t_bs": 60.0, "strategy": "torque", "long_buffer": True}
    assert differing_params(a, b) == "q 0.95 / p_lim 0.6"
    assert differing_params(b, a) == "q 0.8 / p_lim 0.8"
    assert differing_params(a, dict(a)) == "same parameters"
    # units of dimensioned parameters, booleans, choices, the threshold mode
    c = {**a, "t_bs": 30.0, "long_buffer": False, "strategy": "pitch", "thresholds": "in-sample"}
    assert differing_params(c, {**a, "thresholds": "held-out"}) == (
        "t_bs 30 s / strategy pitch / long_buffer off / thresholds in-sample")
    # the cut-off: absent (or NaN, as in a History table) means automatic
    assert differing_params({**a, "cutoff": 0.07}, a) == "cutoff 0.07 Hz"
    assert differing_params(a, {**a, "cutoff": 0.07}) == "cutoff auto"
    assert differing_params({**a, "cutoff": float("nan")}, a) == "same parameters"
    # keys that are not parameters (History's figures, the digest) and keys only one side has are ignored
    assert differing_params({**a, "setup": "abc", "energy_loss_aep_pct": 1.0, "t_bl": 300.0},
                            {**a, "setup": "def", "energy_loss_aep_pct": 2.0}) == "same parameters"
    with pytest.raises(Exception, match="parameters"):
        differing_params(a, None)


def test_set_labels_name_what_varies_over_all_sets():
    rows = [{"setup": "x1", "quantile": 0.8, "p_lim": 0.8, "t_bs": 60.0},
            {"setup": "x2", "quantile": 0.95, "p_lim": 0.8, "t_bs": 60.0},
            {"setup": "x3", "quantile": 0.8, "p_lim": 0.6, "t_bs": 60.0}]
    assert set_labels(rows) == ["q 0.8 / p_lim 0.8", "q 0.95 / p_lim 0.8", "q 0.8 / p_lim 0.6"]
    assert set_labels(rows[:2]) == [differing_params(rows[0], rows[1]), differing_params(rows[1], rows[0])]
    assert set_labels(rows[:1]) == ["same parameters"]


def test_the_builders_name_a_bad_pick():
    from app.figures.compare import Overlay, compare_energy, compare_timeseries
    from tests.app.figure_data import results
    from tlac_core.schema import ConfigError

    r = results()
    with pytest.raises(ConfigError, match="channel"):
        compare_timeseries(r.baseline, [Overlay("A", "A", r.tlac)], 0, "no_such_channel")
    with pytest.raises(ConfigError, match="case"):
        compare_timeseries(r.baseline, [Overlay("A", "A", r.tlac)], 99)
    with pytest.raises(ConfigError, match="overlays"):
        compare_energy([Overlay("A", "A", r.loss), Overlay("A", "again A", r.loss)])
    fig = compare_timeseries(r.baseline, [Overlay("A", "A", r.tlac)], 6, "power_setpoint").figure
    assert [t.name for t in fig.data] == ["A"]  # the baseline has no P_sp: left out, not drawn as zeros


# ----------------------------------------------------------------------------- two stored sets
@pytest.fixture(scope="module")
def pair(env, tmp_path_factory):
    """Services over the small store with two closed-loop sets run (held-out thresholds):
    A = q 0.6 / p_lim 0.6 (derates often and deep), B = q 0.95 / p_lim 0.8."""
    svc = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)
    records = JobRecords(tmp_path_factory.mktemp("jobs") / "status", max_jobs=1, timeout_s=600)
    settings = AppSettings(cache_dir=env.cache, case_set=str(env.set_file), threshold_set=str(env.thr_file),
                           warm_up=False, job_workers=1)
    actx = AppContext(svc=svc, records=records, settings=settings, uid="compare")
    pa = dataclasses.replace(env.params, quantile=0.6, p_lim=0.6)
    pb = dataclasses.replace(env.params, quantile=0.95)
    digests = [svc.run_closed_loop(p)["setup"] for p in (pa, pb)]
    return actx, (pa, pb), digests


def _direct(env, params):
    """The stored runs of ``params`` (held-out thresholds) loaded straight from the store, and
    their setup digest, without the app's services."""
    store, setup = Store(env.cache, readonly=True), default_setup()
    base = load_runs(store, setup, env.case_set.cases())
    thr = load_runs(store, setup, env.threshold_set.cases())
    prep = prepare_tlac(params, setup, thr)
    return base, load_runs(store, prep.setup, env.case_set.cases()), prep.setup.digest


def _traces(fig, axis: str = "x"):
    """name -> trace of the lines (fits, energy curves, time series) on subplot ``axis``."""
    return {t.name: t for t in fig.data if (t.xaxis or "x") == axis and t.x is not None and t.x[0] is not None}


def test_the_compare_figures_overlay_a_b_and_the_baseline_as_the_analysis_computes_them(pair, env):
    actx, (pa, pb), (da, db) = pair
    svc = actx.svc
    base, tl_a, name_a = _direct(env, pa)
    _, tl_b, name_b = _direct(env, pb)
    assert (name_a, name_b) == (da, db)  # the one name: the setup digest
    options, a, _, b, msg = compare.choices(svc, "compare", params_store(pa, "held-out"), None, None)
    assert (a, b) == (da, db)  # A: the current set (stored); B: the set run before it
    assert {o["value"]: o["label"] for o in options} == {
        da: f"setup {da} · q 0.6 / p_lim 0.6", db: f"setup {db} · q 0.95 / p_lim 0.8"}
    assert "2 stored set(s)" in msg
    case, channel = 6, "tower_base_fa"  # ETM 14 m/s seed 1 of the small set
    out = compare.update(svc, "compare", READY, params_store(pa), da, db, case, channel)
    figs = _check_view(out, ids.VIEWS["compare"])
    legend = {"baseline": "baseline", "A": f"A · setup {da} (q 0.6 / p_lim 0.6)",
              "B": f"B · setup {db} (q 0.95 / p_lim 0.8)"}

    # exceedance: per load panel one fit line and one set of block maxima per set, as analysis fits them
    fig = figs["compare-exceedance"][0]
    runs = {"baseline": base, "A": tl_a, "B": tl_b}
    curves = {k: exceedance(extremes(r), n_boot=0) for k, r in runs.items()}
    for k, channel_name in enumerate(("tower_base_fa", "blade_root_moop", "shaft_resultant")):
        axis = "x" if k == 0 else f"x{k + 1}"
        lines = {t.name: t for t in fig.data if t.xaxis == axis and t.mode == "lines"}
        points = {t.name: t for t in fig.data if t.xaxis == axis and t.mode == "markers"}
        assert set(lines) == set(legend.values())
        assert len(points) == 3
        for role, set_name in legend.items():
            cv = curves[role][channel_name]
            assert np.asarray(lines[set_name].x) == pytest.approx(cv.fitted * 1e-6, rel=1e-9)
            assert np.asarray(lines[set_name].y) == pytest.approx(cv.p_grid)
            assert np.asarray(points[f"{set_name} block maxima"].x) == pytest.approx(cv.values * 1e-6, rel=1e-12)
    assert sum(bool(t.showlegend) for t in fig.data) == 3  # one legend entry per set

    # energy loss per wind speed, NTM and ETM panels: one curve per set
    fig = figs["compare-energy"][0]
    for axis, model in (("x", "NTM"), ("x2", "ETM")):
        lines = _traces(fig, axis)
        assert set(lines) == {legend["A"], legend["B"]}
        for role, tl in (("A", tl_a), ("B", tl_b)):
            ws = energy_loss(base, tl).by_wind_speed
            ws = ws[ws["model"] == model].sort_values("wind_speed")
            assert list(lines[legend[role]].x) == pytest.approx(list(ws["wind_speed"]))
            assert list(lines[legend[role]].y) == pytest.approx(list(ws["loss_percent"]), rel=1e-9)
    assert any(t.name.startswith("baseline") for t in fig.data)  # the 0 % reference in the legend

    # DELs: one bar per set per fatigue channel, lifetime-weighted rainflow DELs of each run
    fig = figs["compare-dels"][0]
    rates = {k: damage_rates(r) for k, r in runs.items()}
    for k, fat in enumerate(("tower_fa", "blade_flap", "shaft")):
        axis = "x" if k == 0 else f"x{k + 1}"
        bars = {t.name: t for t in fig.data if t.xaxis == axis}
        if fat not in rates["baseline"]:
            assert not bars
            continue
        assert set(bars) == set(legend.values())
        for role, set_name in legend.items():
            assert bars[set_name].y[0] == pytest.approx(lifetime_del(rates[role], fat, "I") * 1e-6, rel=1e-9)

    # the time series of the chosen case and channel, the same case of A and B
    fig = figs["compare-timeseries"][0]
    lines = _traces(fig)
    assert set(lines) == set(legend.values())
    label = base.cases["label"].iloc[case]
    for role, r in runs.items():
        j = int(np.flatnonzero(r.cases["label"].to_numpy() == label)[0])
        full = r[channel][j] * 1e-6
        # drawn at the screen's resolution: each point the run's sample at its time, the peaks kept
        line = lines[legend[role]]
        drawn = np.searchsorted(r.time, np.asarray(line.x))
        assert r.time[drawn] == pytest.approx(np.asarray(line.x))
        assert np.asarray(line.y) == pytest.approx(full[drawn])
        assert (max(line.y), min(line.y)) == pytest.approx((full.max(), full.min()))
    assert label in figs["compare-timeseries"][1]
    assert not np.allclose(lines[legend["A"]].y, lines[legend["baseline"]].y)  # A derates this case


def test_compare_asks_for_two_sets_and_names_a_bad_pick(pair):
    actx, _, (da, _db) = pair
    out = compare.update(actx.svc, "compare", READY, None, da, da, 0, "tower_base_fa")
    for k in range(4):
        assert out[3 * k + 1].startswith("pick two different stored sets")
    out = compare.update(actx.svc, "compare", READY, None, da, "0123456789ab", 0, "tower_base_fa")
    assert out[1].startswith("Cannot show this figure: B: got '0123456789ab'; allowed: a setup with stored "
                             "closed-loop runs")


def test_history_points_are_labelled_by_what_differs(pair):
    actx, _, (da, db) = pair
    out = history.update(actx.svc, "history", READY, da, db)
    figs = _check_view(out, ids.VIEWS["history"])
    fig = figs["tradeoff"][0]
    sets = next(t for t in fig.data if t.name == "parameter set")
    labels = dict(zip(sets.customdata, sets.text, strict=True))
    assert labels == {da: "q 0.6 / p_lim 0.6", db: "q 0.95 / p_lim 0.8"}
    assert "textposition" in sets and "text" in sets.mode


def test_a_compare_export_holds_the_picked_sets(pair):
    actx, (pa, _), (da, db) = pair
    from app.figures.common import export_name
    from app.views import exports

    name = actx.svc.setup_digest(pa)  # the page's set names the file, as every export
    sent, msg = exports.export_figure(actx.svc, {"figure": "compare-dels", "fmt": "csv"}, 1, params_store(pa),
                                      compare=(da, db, 6, "tower_base_fa"))
    assert sent["filename"] == export_name("compare-dels", name, "csv") and msg == f"Saved {sent['filename']}."
    lines = sent["content"].splitlines()
    assert lines[0].split(",")[:4] == ["channel", "role", "set", "del_MNm"]
    assert {ln.split(",")[1] for ln in lines[1:]} == {"baseline", "A", "B"}
    assert any(f"setup {db}" in ln for ln in lines[1:])
