"""Long time series drawn at the screen's resolution (app.figures.screen) and re-drawn from every
sample on zoom (app.views.zoom): checked against loops written out here, sample by sample."""

from __future__ import annotations

import base64
import json

import numpy as np
import plotly.graph_objects as go
import pytest
from dash.exceptions import PreventUpdate
from plotly.subplots import make_subplots

from app import ids, layout
from app.figures.screen import SCREEN_POINTS, minmax_indices, on_screen, trace_arrays, typed_array, zoomed_traces
from app.views import imported
from app.views.built import built_figure
from app.views.common import SCREEN_NOTE, drawn_figure, make_state, memoised, render
from app.views.estimation import figures as estimation_figures
from app.views.zoom import SOURCES, zoom_patch

T = np.round(np.arange(7001) * 0.1, 1)  # a 700 s case at 10 Hz


def _signal(seed: int, n: int = T.size) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(size=n)) + 5 * rng.normal(size=n) * (rng.random(n) < 0.01)  # walk and spikes


@pytest.mark.parametrize("n, n_out, nan_at", [(7001, 2000, ()), (7001, 2000, (0, 17, 18, 19, 3500, 7000)),
                                              (2500, 2000, (5,)), (10_000, 101, ()), (10, 4, ())])
def test_minmax_keeps_the_ends_and_every_runs_extremes_and_gaps(n, n_out, nan_at):
    y = _signal(n, n)
    y[list(nan_at)] = np.nan
    idx = minmax_indices(y, n_out)
    assert list(idx) == sorted(set(idx.tolist())) and idx[0] == 0 and idx[-1] == n - 1
    gaps = 0
    per = -(-(n - 2) // ((n_out - 2) // 2))  # the runs between the first and the last sample
    kept = set(idx.tolist())
    for start in range(1, n - 1, per):
        run = y[start:min(start + per, n - 1)]
        members = {start + k for k in range(run.size)}
        finite = [start + k for k in range(run.size) if not np.isnan(run[k])]
        if finite:  # the run's minimum and maximum are drawn
            drawn = [y[i] for i in kept & members if not np.isnan(y[i])]
            assert min(drawn) == min(y[i] for i in finite) and max(drawn) == max(y[i] for i in finite)
        if np.isnan(run).any():  # and its gap
            gaps += 1
            assert any(np.isnan(y[i]) for i in kept & members)
    assert idx.size <= n_out + gaps


def test_minmax_keeps_every_sample_of_a_short_trace_and_asks_for_four_points():
    assert minmax_indices(np.ones(SCREEN_POINTS)).tolist() == list(range(SCREEN_POINTS))
    with pytest.raises(ValueError, match="n_out=3: at least 4"):
        minmax_indices(np.ones(10), 3)


def _long(mode="lines", **kw) -> go.Scatter:
    return go.Scatter(x=T, y=_signal(1), mode=mode, **kw)


@pytest.mark.parametrize("trace, reduced", [
    (_long(), True),
    (go.Scatter(x=T, y=_signal(1)), True),  # plotly draws a long trace without a mode as lines
    (_long("lines+markers"), False),
    (_long("markers"), False),
    (_long(customdata=np.arange(T.size)), False),  # per-point data the reduction would misalign
    (_long(marker={"color": np.arange(T.size)}), False),
    (go.Scatter(x=T[::-1], y=_signal(1), mode="lines"), False),  # x not increasing
    (go.Scatter(x=T[:SCREEN_POINTS], y=_signal(1)[:SCREEN_POINTS], mode="lines"), False),
    (go.Scattergl(x=T, y=_signal(1), mode="lines"), False),
    (go.Bar(x=T, y=_signal(1)), False),
])
def test_only_long_line_traces_are_reduced(trace, reduced):
    fig = go.Figure(trace)
    out = on_screen(fig)
    assert (out is not fig) == reduced
    assert len(fig.data[0].x) == len(trace.x)  # the figure given is not changed
    if reduced:
        x, y = np.asarray(out.data[0].x), np.asarray(out.data[0].y)
        assert x.size <= SCREEN_POINTS
        at = np.searchsorted(T, x)  # every drawn point is a sample at its own time
        assert np.array_equal(T[at], x) and np.array_equal(np.asarray(fig.data[0].y)[at], y)


def test_trace_arrays_reads_plotlys_typed_arrays_and_lists():
    y = _signal(2)
    for form in (typed_array(y), y.tolist(), y):
        xy = trace_arrays({"type": "scatter", "mode": "lines", "x": typed_array(T), "y": form})
        assert xy is not None and np.array_equal(xy[0], T) and np.array_equal(xy[1], y)
    assert trace_arrays({"x": {"dtype": "f8", "bdata": base64.b64encode(T).decode(), "shape": "7001, 1"},
                         "y": typed_array(y)}) is None


def _subplots() -> go.Figure:
    """Two rows on one shared time axis, two traces a row, and a markers trace that stays."""
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True)
    for row in (1, 2):
        for seed in (row, row + 10):
            fig.add_trace(go.Scatter(x=T, y=_signal(seed), mode="lines"), row=row, col=1)
    fig.add_trace(go.Scatter(x=T[::100], y=np.ones(71), mode="markers"), row=1, col=1)
    return fig


@pytest.mark.parametrize("axis", ["xaxis", "xaxis2"])
def test_a_zoom_of_a_shared_axis_draws_every_sample_in_view_on_every_row(axis):
    fig = _subplots()
    traces = zoomed_traces(fig, {axis: [150.05, 100.0], "yaxis": [0, 1]})
    assert sorted(traces) == [0, 1, 2, 3]  # the markers trace is not touched
    inside = np.flatnonzero((T >= 100.0) & (T <= 150.05))
    for i, (x, y) in traces.items():
        full = np.asarray(fig.data[i].y)
        window = np.arange(inside[0] - 1, inside[-1] + 2)  # and one sample each side, to the plot's edges
        at = np.searchsorted(x, T[window])
        assert np.array_equal(x[at], T[window]) and np.array_equal(y[at], full[window])
        outside = (x < T[window[0]]) | (x > T[window[-1]])
        assert 0 < outside.sum() <= 400 + 2 and x[0] == T[0] and x[-1] == T[-1]  # a coarse line around it


def test_no_x_zoom_draws_the_trace_as_the_screen_does():
    fig = _subplots()
    screen = on_screen(fig)
    for view in ({}, {"yaxis": [0, 1]}, {"xaxis": ["2026-01-01", "2026-01-02"]}):
        traces = zoomed_traces(fig, view)
        for i, (x, y) in traces.items():
            assert np.array_equal(x, screen.data[i].x) and np.array_equal(y, screen.data[i].y)


# ----------------------------------------------------------------------------- the views
def test_the_page_draws_the_estimation_series_reduced_and_exports_them_whole(actx):
    svc = actx.svc
    state = make_state(None, 0)
    full = built_figure(svc, "estimation-timeseries", state).figure
    n = len(full.data[0].x)
    assert n == svc.baseline().time.size
    drawn = render(memoised(svc, state, estimation_figures(svc, state)), ["estimation-timeseries"], "x")
    if n > SCREEN_POINTS:
        assert all(len(t.x) < n for t in drawn[0].data) and drawn[1].endswith(SCREEN_NOTE)
        # reduced once per built figure: the page's layout and each callback draw the same object
        assert drawn_figure("estimation-timeseries", full) is drawn[0]
    else:  # the small set's 200 s fit on the screen: drawn whole, and said nothing of
        assert drawn[0] is full and SCREEN_NOTE not in drawn[1]


def test_a_zoom_patches_the_reduced_traces_with_every_sample_in_view(actx):
    svc = actx.svc
    full = built_figure(svc, "estimation-timeseries", make_state(None, 1)).figure
    patch = zoom_patch(svc, "estimation-timeseries", {"view": {"xaxis3": [100, 120]}}, None, 1).to_plotly_json()
    ops = {(tuple(op["location"])): op["params"]["value"] for op in patch["operations"]}
    assert {loc for loc in ops} == {("data", i, k) for i in range(len(full.data)) for k in ("x", "y")}
    for i, trace in enumerate(full.data):
        x, y = (np.frombuffer(base64.b64decode(ops["data", i, k]["bdata"])) for k in ("x", "y"))
        t, v = np.asarray(trace.x), np.asarray(trace.y)
        inside = (t >= 100) & (t <= 120)
        assert np.array_equal(x[(x >= 100) & (x <= 120)], t[inside])
        assert np.array_equal(y[(x >= 100) & (x <= 120)], v[inside])


@pytest.mark.parametrize("zoom, name", [(None, "estimation-timeseries"), ("bad", "estimation-timeseries"),
                                        ({"view": {"xaxis": [0, 10]}}, "coherence")])
def test_a_zoom_without_a_view_or_of_a_figure_without_long_lines_changes_nothing(actx, zoom, name):
    with pytest.raises(PreventUpdate):
        zoom_patch(actx.svc, name, zoom, None, 0)


def test_every_resampled_figure_has_its_zoom_store_in_the_layout_and_its_source(actx):
    text = json.dumps(layout.shell(actx).to_plotly_json(), default=lambda o: o.to_plotly_json())
    figures = (*ids.FIGURES, *imported.FIGURES)
    assert set(ids.RESAMPLED) <= set(figures) and set(SOURCES) == set(ids.RESAMPLED)
    for name in figures:
        assert text.count(f'"{ids.zoom(name)}"') == (name in ids.RESAMPLED), name
