"""The view of an export (app.export_view): the on-screen ranges the page sends, a relayoutData
event, their application to a figure and the CSV's label."""

from __future__ import annotations

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.export_view import apply_view, csv_note, describe_view, view_from_relayout, view_of


def test_view_of_keeps_only_axis_ranges():
    view = {"xaxis": [1, 2.5], "yaxis3": ["2026-01-01", "2026-02-01"], "xaxis2": [1, 1], "zaxis": [0, 1],
            "yaxis": [0, float("nan")], "xaxis4": [True, 2], "legend": {"x": 1}, "xaxis5": [0, 1, 2]}
    assert view_of(view) == {"xaxis": [1.0, 2.5], "yaxis3": ["2026-01-01", "2026-02-01"]}
    assert view_of(None) == {} and view_of([1, 2]) == {}


def test_view_from_relayout_events():
    assert view_from_relayout({"xaxis.range[0]": 3, "xaxis.range[1]": 7, "yaxis2.range": [0, 1]}) == {
        "xaxis": [3.0, 7.0], "yaxis2": [0.0, 1.0]}
    assert view_from_relayout({"xaxis.range[0]": 3, "xaxis.range[1]": 7, "xaxis.autorange": True}) == {}
    assert view_from_relayout({"xaxis.range[0]": 3}) == {}  # half a range is no range
    assert view_from_relayout({"autosize": True}) == {} and view_from_relayout(None) == {}


def test_apply_view_sets_the_ranges_of_existing_axes_only():
    fig = make_subplots(rows=2, cols=1)
    fig.add_trace(go.Scatter(x=[0, 10], y=[0, 1]), row=1, col=1)
    fig.add_trace(go.Scatter(x=[0, 10], y=[5, 6]), row=2, col=1)
    out = apply_view(fig, {"xaxis2": [2, 4], "yaxis7": [0, 1]})
    assert out is not fig and list(out.layout.xaxis2.range) == [2, 4] and out.layout.xaxis2.autorange is False
    assert out.layout.xaxis.range is None and "yaxis7" not in out.layout.to_plotly_json()
    assert fig.layout.xaxis2.range is None  # the figure itself is left as it was
    assert apply_view(fig, {}) is fig
    assert list(apply_view(go.Figure(go.Scatter(x=[0, 1], y=[0, 1])), {"yaxis": [0.2, 0.8]}).layout.yaxis.range) == [
        0.2, 0.8]


def test_the_csv_label_says_all_data_and_the_view():
    assert csv_note({}) == "" and describe_view(None) == ""
    note = csv_note({"yaxis": [0.4, 0.9], "xaxis": [-1.30103, -0.69897]})
    assert note.startswith("# all data of the figure") and note.endswith("\r\n") and note.count("\n") == 1
    assert "xaxis -1.30103 to -0.69897, yaxis 0.4 to 0.9" in note
