"""Zooming into a time series re-draws it from every sample of the range in view.

The page draws the :data:`~app.ids.RESAMPLED` figures with their long line traces reduced to the
screen's resolution (app.figures.screen). When an x axis of one is zoomed, panned or reset, a
clientside callback (:data:`~app.export_view.ZOOM_VIEW_JS`) puts the ranges the plot now shows
into the figure's zoom store; the server rebuilds the figure as an export would (the same page
state, memoised) and patches only the reduced traces' x and y."""

from __future__ import annotations

from collections.abc import Mapping

from dash import Input, Output, Patch
from dash.exceptions import PreventUpdate

from app import ids
from app.export_view import ZOOM_VIEW_JS, view_of
from app.figures.screen import typed_array, zoomed_traces
from app.views import imported
from app.views.built import FIGURE_VIEW, PAGE_STATE, built_figure
from app.views.common import make_state

__all__ = ["SOURCES", "zoom_patch", "register"]


def _page(svc, name: str, *state):
    return built_figure(svc, name, make_state(*state))


#: figure -> (the page's controls it is built from, its full build from their values)
SOURCES = {name: (PAGE_STATE, _page) for name in ids.RESAMPLED if name in FIGURE_VIEW} | {
    "imported-timeseries": (imported.STATE, imported.built)}


def zoom_patch(svc, name: str, zoom: Mapping | None, *state) -> Patch:
    """The patch of figure ``name`` for ``zoom`` ({"view": {axis: [lo, hi]}} from the page) with
    the values ``state`` of its SOURCES controls: its reduced traces' x and y as drawn for that
    view (no update when the figure has none)."""
    if not isinstance(zoom, Mapping) or name not in SOURCES:
        raise PreventUpdate
    traces = zoomed_traces(SOURCES[name][1](svc, name, *state).figure, view_of(zoom.get("view")))
    if not traces:
        raise PreventUpdate
    patch = Patch()
    for i, (x, y) in traces.items():
        patch["data"][i]["x"] = typed_array(x)
        patch["data"][i]["y"] = typed_array(y)
    return patch


def register(app, actx) -> None:
    for name, (states, _) in SOURCES.items():
        app.clientside_callback(ZOOM_VIEW_JS, Output(ids.zoom(name), "data"),
                                Input(ids.graph(name), "relayoutData"), prevent_initial_call=True)

        @app.callback(Output(ids.graph(name), "figure", allow_duplicate=True), Input(ids.zoom(name), "data"),
                      *states, prevent_initial_call=True)
        def _zoom(zoom, *state, name=name):
            return zoom_patch(actx.svc, name, zoom, *state)
