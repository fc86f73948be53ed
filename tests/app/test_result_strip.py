"""The result strip next to Run: its rows against tlac_core's report computed directly from the
stored runs, the preview's prediction beside them, and the change against the reference set
(default: the set run before). Two closed-loop runs of the small set: the held-out default, then
the same parameters with in-sample thresholds (a second setup)."""

from __future__ import annotations

import dataclasses
import json

import pytest

from app.ids import Ids
from app.jobs import JobRecords
from app.services import Services, result_report, values_of
from app.settings import AppSettings
from app.views import AppContext, result, run
from app.views.panel import params_store
from tests.app.test_callbacks import ID_LIST, READY, panel_of
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.reports import tlac_report
from tlac_core.workflow.runs import load_runs
from tlac_core.workflow.tlac import prepare_tlac


def _report(rows: list[dict], what: str) -> dict:
    return next(r for r in rows if r["what"] == what)


def test_strip_rows_of_hand_made_reports():
    rep = {"load_change_pct": {"tower_fa": {"p0.01": -4.0}}, "ci90_pct": {"tower_fa": {"p0.01": [-6.0, -1.5]}},
           "significant": {"tower_fa": {"p0.01": True}}, "energy_loss_pct": {"ntm": 1.25, "etm": 3.0, "aep": 0.9},
           "derated_fraction": {"ntm": 0.05, "etm": 0.25}, "del_change_pct": {"tower_fa": -2.0},
           "del_ci90_pct": {"tower_fa": [-3.0, 0.5]}}
    ref = {"load_change_pct": {"tower_fa": {"p0.01": -1.0}}, "energy_loss_pct": {"ntm": 0.5},
           "derated_fraction": {"ntm": 0.02}}
    rows = result.strip_rows(rep, {"derated_ntm": 0.04, "energy_ntm_pct": 1.1}, ref)
    tower = _report(rows, "tower-bottom fore-aft extreme, p = 0.01")
    assert (tower["value"], tower["ci"], tower["significant"], tower["reference"]) == (-4.0, [-6.0, -1.5], True, -1.0)
    assert tower["change"] == pytest.approx(-3.0)
    assert _report(rows, "tower-bottom fore-aft DEL")["significant"] is False  # -3 … +0.5 includes 0
    ntm = _report(rows, "energy loss NTM")
    assert (ntm["value"], ntm["predicted"], ntm["change"]) == (1.25, 1.1, pytest.approx(0.75))
    der = _report(rows, "derated time NTM")
    assert der["value"] == pytest.approx(5.0) and der["predicted"] == pytest.approx(4.0)
    assert der["change"] == pytest.approx(3.0)
    flap = _report(rows, "blade-root flap extreme, p = 0.01")
    assert flap["value"] is None and flap["change"] is None
    assert _report(result.strip_rows(rep), "energy loss ETM")["change"] is None  # no reference


@pytest.fixture(scope="module")
def actx(env, tmp_path_factory):
    svc = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)
    records = JobRecords(tmp_path_factory.mktemp("jobs") / "status", max_jobs=1, timeout_s=600)
    settings = AppSettings(cache_dir=env.cache, case_set=str(env.set_file), threshold_set=str(env.thr_file),
                           warm_up=False, job_workers=1)
    return AppContext(svc=svc, records=records, settings=settings, uid="strip")


def _run(actx, params, mode):
    vals, cutoff_mode = panel_of(values_of(params))
    request, _ = run.request_job(actx, Ids.RUN, vals, ID_LIST, cutoff_mode, READY, thresholds=mode)
    out, _ = run.job_body(actx, lambda _p: None, request)
    assert out["state"] == "done" and out["thresholds"] == mode
    return out["setup"]


def _text(component) -> str:
    return str(component)


def _strip(svc, params_data, reference=None):
    """result_strip once its report is there: the first look starts its one computation."""
    content, options, poll_off = result.result_strip(svc, params_data, reference or result.PREVIOUS, READY)
    if poll_off is False:
        result_report.wait_for_reports(300)
        content, options, poll_off = result.result_strip(svc, params_data, reference or result.PREVIOUS, READY)
    assert poll_off is True
    return content, options, poll_off


def test_the_strip_shows_the_report_the_prediction_and_the_change_against_the_previous_run(actx, env):
    params = dataclasses.replace(env.params, p_lim=0.7)
    held = params_store(params, "held-out")
    before, _, poll_off = result.result_strip(actx.svc, held, result.PREVIOUS, READY)
    assert poll_off is True
    assert "No closed-loop run" in before
    first = _run(actx, params, "held-out")
    second = _run(actx, params, "in-sample")
    assert first != second
    for mode in ("held-out", "in-sample"):  # a Run job ends with its runs stored, as `tlac simulate` does
        assert result_report.read_report(_fresh(env), params, mode) is None

    store, setup = Store(env.cache), default_setup()
    base = load_runs(store, setup, env.case_set.cases())
    thr_base = load_runs(store, setup, env.threshold_set.cases())
    direct = {}
    for mode, source in (("held-out", thr_base), ("in-sample", base)):
        prep = prepare_tlac(params, setup, source)
        tl = load_runs(store, prep.setup, env.case_set.cases())
        direct[mode] = tlac_report(base, tl, n_boot=20)
    assert direct["held-out"]["load_change_pct"] != direct["in-sample"]["load_change_pct"]

    # the in-sample set (run last): its reference is the held-out run before it
    content, options, _ = _strip(actx.svc, params_store(params, "in-sample"))
    assert [o["value"] for o in options] == [result.PREVIOUS, first]
    rows = result.strip_rows(actx.svc.report(params, "in-sample", intervals=True),
                             actx.svc.preview(params, "in-sample").summary, actx.svc.report(params, "held-out"))
    tower = _report(rows, "tower-bottom fore-aft extreme, p = 0.01")
    d_in, d_held = direct["in-sample"], direct["held-out"]
    assert tower["value"] == pytest.approx(d_in["load_change_pct"]["tower_fa"]["p0.01"])
    assert tower["ci"] == pytest.approx(d_in["ci90_pct"]["tower_fa"]["p0.01"])
    assert tower["change"] == pytest.approx(d_in["load_change_pct"]["tower_fa"]["p0.01"]
                                            - d_held["load_change_pct"]["tower_fa"]["p0.01"])
    aep = _report(rows, "energy loss, AEP-weighted")
    assert aep["value"] == pytest.approx(d_in["energy_loss_pct"]["aep"])
    der = _report(rows, "derated time ETM")
    assert der["value"] == pytest.approx(100 * d_in["derated_fraction"]["etm"])
    pv = actx.svc.preview(params, "in-sample").summary
    assert der["predicted"] == pytest.approx(100 * pv["derated_etm"])
    text = _text(content)
    assert f"setup {first}" in text and f"Setup {second}" in text and "thresholds in-sample" in text
    assert f"{tower['value']:+.2f}" in text and f"{tower['change']:+.2f}" in text

    # the held-out set was run first: "previous" falls back to the latest other run; an explicit pick wins
    content, _, _ = _strip(actx.svc, held)
    assert f"reference setup {second}" in _text(content)
    content, _, _ = _strip(actx.svc, held, second)
    assert f"reference setup {second}" in _text(content)


# ----------------------------------------------------------------------------- the report follows the job
def _fresh(env) -> Services:
    """The services of a new server process (nothing memoised) on the same store."""
    return Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)


@pytest.fixture
def bootstraps(monkeypatch):
    """Counts the evaluated reports (tlac_report) the services compute from here on."""
    import app.services.data as data

    calls = []
    real = data.tlac_report

    def counted(*args, **kwargs):
        calls.append(kwargs.get("n_boot"))
        return real(*args, **kwargs)
    monkeypatch.setattr(data, "tlac_report", counted)
    return calls


def test_a_set_whose_runs_are_stored_gets_its_report_once_in_the_background(actx, env, bootstraps):
    """The first look starts one computation, in the report process (none in this one, whose
    callbacks it would stall); polls and later page loads, of this server or a new one, start
    none and read the stored file, which is the whole report."""
    params = dataclasses.replace(env.params, p_lim=0.7)
    if actx.svc.closed_loop(params, "held-out") is None:
        pytest.skip("needs the runs of the strip test above (run the module)")
    path = result_report.report_file(actx.svc, params, "held-out")
    path.unlink()  # runs stored by a job or by `tlac simulate`, no report yet
    held = params_store(params, "held-out")
    svc, before = _fresh(env), len(result_report.started)
    content, _, poll_off = result.result_strip(svc, held, result.PREVIOUS, READY)
    assert "computing its result once" in content and poll_off is False  # the page polls
    result.result_strip(svc, held, result.PREVIOUS, READY)  # a poll while it runs starts nothing more
    result_report.wait_for_reports(300)
    content, _, poll_off = result.result_strip(svc, held, result.PREVIOUS, READY)
    assert poll_off is True and "closed loop [%]" in _text(content) and path.is_file()
    for _ in range(2):  # later page loads, in this server and in a new one, read the file
        result.result_strip(svc, held, result.PREVIOUS, READY)
        result.result_strip(_fresh(env), held, result.PREVIOUS, READY)
    assert result_report.started[before:] == [path.name]  # one computation
    assert [n for n in bootstraps if n] == []  # and not in this process
    computed = svc.report(params, "held-out", intervals=True)  # the same report, computed here on its own
    assert result_report.read_report(_fresh(env), params, "held-out") == json.loads(
        json.dumps(computed, default=lambda v: v.item()))


# ----------------------------------------------------------------------------- the views after the runs
#: captions of app.views.common.guarded's placeholders: a figure whose build raised
ERROR_CAPTIONS = ("This figure failed", "Cannot show this figure", "The view opens when")


def _has_data(figure) -> bool:
    """At least one trace with points (a table with cells): an empty figure is a failure."""
    for tr in figure.data:
        for attr in ("y", "x", "values", "z"):
            v = getattr(tr, attr, None)
            if v is not None and len(v):
                return True
        cells = getattr(tr, "cells", None)
        if cells is not None and cells.values is not None and len(cells.values) and len(cells.values[0]):
            return True
    return False


def _check_view(out: list, names) -> dict:
    """figure, caption, config per name (app.views.common.render): every figure has data and no
    error caption."""
    figs = {}
    for k, name in enumerate(names):
        fig, caption, config = out[3 * k: 3 * k + 3]
        assert not caption.startswith(ERROR_CAPTIONS), (name, caption)
        assert _has_data(fig), (name, caption)
        figs[name] = (fig, caption, config)
    return figs


def test_the_closed_loop_exceedance_energy_and_history_views_render_the_runs(actx, env):
    from app import ids
    from app.views import closed_loop, energy, exceedance, history

    params = dataclasses.replace(env.params, p_lim=0.7)
    data = params_store(params, "in-sample")
    if actx.svc.closed_loop(params, "in-sample") is None:
        pytest.skip("needs the runs of the strip test above (run the module)")
    svc = actx.svc
    name = svc.setup_digest(params, "in-sample")
    cl = _check_view(closed_loop.update(svc, "closed-loop", READY, data, 1), ids.VIEWS["closed-loop"])
    fig = cl["closed-loop-timeseries"][0]
    assert {t.name for t in fig.data} >= {"baseline", "TLAC"}
    assert name in cl["closed-loop-timeseries"][2]["toImageButtonOptions"]["filename"]  # the one name
    ex = _check_view(exceedance.update(svc, "exceedance", READY, data, [0.1, 0.01]), ids.VIEWS["exceedance"])
    table = ex["load-change"][0].data[0]
    assert list(table.cells.values[1]) == [0.1, 0.01] * (len(table.cells.values[1]) // 2)
    ev = svc.exceedance(params, (0.1, 0.01), "in-sample")  # the view shows the change the services fitted
    assert list(table.cells.values[5]) == pytest.approx(list(ev.compare["change_percent"]))
    en = _check_view(energy.update(svc, "energy", READY, data), ids.VIEWS["energy"])
    assert "energy" in en
    # the loss per wind speed drawn is energy_loss of the stored runs, computed here on its own
    from tlac_core.analysis.energy import energy_loss

    cl_runs = svc.closed_loop(params, "in-sample")
    expected = energy_loss(cl_runs.baseline, cl_runs.tlac).by_wind_speed
    for trace in en["energy-wind"][0].data:
        if trace.name and trace.name.startswith("TLAC"):
            model = "NTM" if trace.xaxis in (None, "x") else "ETM"
            rows = expected[expected["model"] == model].sort_values("wind_speed")
            assert list(trace.x) == pytest.approx(list(rows["wind_speed"]))
            assert list(trace.y) == pytest.approx(list(rows["loss_percent"]))
    assert any(t.name and t.name.startswith(f"TLAC · {name}") for t in en["energy-wind"][0].data)
    first, second = svc.run_order()[-2:]
    hi = _check_view(history.update(svc, "history", READY, first, second), ids.VIEWS["history"])
    assert set(hi) == {"tradeoff", "compare-runs"}
    options, a, _, b, msg = history.choices(svc, "history", data, None, None)
    assert a == name and b == first and "2 parameter set(s)" in msg
    assert all(o["label"].startswith(f"setup {o['value']} ") for o in options)  # the one name
    assert any("thresholds in-sample" in o["label"] for o in options)
