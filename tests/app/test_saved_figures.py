"""The first view's figures, KPIs and top case saved on disk (app.services.saved_figures, read
and written by app.views.common.first_value): a later start shows them from disk as a build
shows them, and only for the same inputs."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import plotly.graph_objects as go
import pytest
from plotly.io.json import to_json_plotly

from app import ids, layout
from app.figures.common import FigureData
from app.ids import Ids
from app.services import Services, saved_figures
from app.views import AppContext, estimation, prebuild_first_view, preview
from app.views.common import _drawn_value, _is_drawn, _saved_or_computed, first_view, make_state
from tests.app.test_first_view import _components

FIRST_VIEW = ("replay-summary", *ids.VIEWS[ids.FIRST_TAB])


def _services(env, cache: Path) -> Services:
    return Services(cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)


def _context(actx, svc) -> AppContext:
    return AppContext(svc=svc, records=actx.records, settings=actx.settings, uid="saved")


def _fail(*_a, **_k):
    raise AssertionError("a figure was built")


def test_a_later_start_draws_the_first_view_from_disk_as_a_build_draws_it(env, fresh_store, actx, monkeypatch,
                                                                          caplog):
    first_svc = _services(env, fresh_store)  # kept alive: the memos are per services object (id)
    built = layout.shell(_context(actx, first_svc))  # builds, draws, saves
    assert len(list((fresh_store / "figures").glob("*.json"))) == len(FIRST_VIEW) + 4  # + KPIs, top case, 2 names
    for name in ("replay_summary",):
        monkeypatch.setattr(preview, name, _fail)
    for name in ("estimation_timeseries", "coherence_figure", "error_histograms"):
        monkeypatch.setattr(estimation, name, _fail)
    later = _services(env, fresh_store)  # as another process's services: nothing in memory
    assert later is not first_svc
    for name in ("preview", "setup_digest"):  # the KPIs, the pickers' top case, the set's name: from disk too
        monkeypatch.setattr(later, name, _fail)
    prebuild_first_view(later)  # the warm-up: reads them (nothing built: a build would fail, and log)
    assert "failed" not in _logged(caplog)
    page, first = _components(layout.shell(_context(actx, later))), _components(built)
    for name in FIRST_VIEW:
        figure = page[ids.graph(name)]["figure"]
        assert figure["data"] and figure == first[ids.graph(name)]["figure"], name
        assert page[ids.caption(name)]["children"] == first[ids.caption(name)]["children"], name
        assert page[ids.graph(name)]["config"] == first[ids.graph(name)]["config"], name  # the file names
    kpis = [f"kpi-{k}" for k in ("derated-ntm", "derated-etm", "energy-ntm", "energy-etm")]
    assert all("%" in page[k]["children"] for k in kpis) and "Hz" in page["kpi-cutoff"]["children"]
    for k in (*kpis, "kpi-cutoff", Ids.EST_CASE, Ids.CL_CASE, Ids.CASE_AUTO):
        assert page[k] == first[k], k


def _stub(root: Path, writable: bool = True, keys=(["a" * 40], ["b" * 40])) -> SimpleNamespace:
    return SimpleNamespace(store_root=root, writable=writable, baseline_inputs=lambda: keys,
                           init_args=("cache", "reference", None, 200), case_set_description=lambda: "set",
                           threshold_note=lambda mode: f"thresholds {mode}")


def _figure(y) -> FigureData:
    return FigureData(go.Figure(go.Scatter(y=y)), None, f"caption {y}")


def load_or_build(svc, state, name, build):
    """first_view's disk path for one figure, without the memory in front of it."""
    value = _saved_or_computed(svc, state, name, lambda: _drawn_value(name, build()), _is_drawn)
    return value["figure"], value["caption"]


def test_only_the_same_inputs_read_a_saved_figure(tmp_path, monkeypatch):
    calls = []

    def build(y=(1.0, 2.0)):
        calls.append(y)
        return _figure(list(y))

    svc, state = _stub(tmp_path), make_state(None, est_case=1)
    figure, caption = load_or_build(svc, state, "coherence", build)
    again = load_or_build(svc, state, "coherence", build)
    assert len(calls) == 1 and again[1] == caption
    assert again[0] == json.loads(to_json_plotly(figure))  # the drawn JSON, as the page receives it
    others = [(svc, make_state(None, est_case=2), "coherence"), (svc, state, "error-histograms"),
              (_stub(tmp_path, keys=(["c" * 40], ["b" * 40])), state, "coherence"),
              (_stub(tmp_path, keys=(["a" * 40], ["d" * 40])), state, "coherence")]
    for k, (s, st, name) in enumerate(others):
        load_or_build(s, st, name, build)
        assert len(calls) == 2 + k, (k, name)
    as_object = _stub(tmp_path)
    as_object.init_args = ("cache", "reference", SimpleNamespace(name="threshold set"), 200)  # a CaseSet, say
    assert saved_figures.figure_key(as_object, state, "coherence") != saved_figures.figure_key(svc, state, "coherence")
    monkeypatch.setattr(saved_figures, "sources_digest", lambda: "other code")
    load_or_build(svc, state, "coherence", build)
    assert len(calls) == 6


def test_a_damaged_file_is_built_again_and_nothing_is_saved_of_a_failed_build(tmp_path, caplog):
    svc, state = _stub(tmp_path), make_state(None)
    load_or_build(svc, state, "coherence", lambda: _figure([1.0]))
    (path,) = (tmp_path / "figures").glob("*.json")
    path.write_text('{"format": 1, "caption": "x", "fig')
    figure, _ = load_or_build(svc, state, "coherence", lambda: _figure([3.0]))
    assert "unusable" in _logged(caplog) and isinstance(figure, go.Figure)
    assert json.loads(path.read_text())["value"]["figure"]["data"][0]["y"]  # written again, whole
    path.write_text('{"format": 2, "value": {"figure": "not a figure"}}')  # readable, but not a drawn figure
    figure, caption = load_or_build(svc, state, "coherence", lambda: _figure([4.0]))
    assert isinstance(figure, go.Figure) and caption == "caption [4.0]"
    path.unlink()
    with pytest.raises(ZeroDivisionError):
        load_or_build(svc, state, "coherence", lambda: 1 / 0)
    assert not path.exists()
    read_only = _stub(tmp_path / "ro", writable=False)
    assert load_or_build(read_only, state, "coherence", lambda: _figure([1.0]))[1] == "caption [1.0]"
    assert not (tmp_path / "ro").exists()


def _logged(caplog) -> str:
    return " ".join(r.getMessage() for r in caplog.records)


def test_a_first_view_figure_whose_build_fails_shows_why_and_is_not_kept(env, fresh_store):
    svc = _services(env, fresh_store)
    state = make_state(None)
    figure, caption = first_view(svc, state, "coherence", lambda: 1 / 0)
    assert "failed" in caption and "ZeroDivisionError" in caption
    assert not (fresh_store / "figures").exists()
    thunk = estimation.figures(svc, state)["coherence"]
    assert first_view(svc, state, "coherence", thunk)[0].data  # tried again, built, saved
    assert len(list((fresh_store / "figures").glob("*.json"))) == 1
