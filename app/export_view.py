"""What is seen is what is exported: the on-screen axis ranges of a figure (its "view") applied to
its server-side exports.

The page sends the view with each export click (a clientside callback reads the plotted figure's
current layout, :data:`READ_VIEW_JS`): every axis the user zoomed or panned, i.e. every
``xaxis``/``yaxis``/``xaxisN``/``yaxisN`` whose ``autorange`` is off, with its ``range``. A
``relayoutData`` event dict is understood as well (:func:`view_from_relayout`). PNG, SVG and HTML
exports are drawn with those ranges (the HTML file still holds all points: zoom out in it). CSV
exports always hold **all** the data of the figure; when the view was zoomed the file says so in
a leading ``#`` line (:func:`csv_note`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

import plotly.graph_objects as go

__all__ = ["view_of", "view_from_relayout", "apply_view", "describe_view", "csv_note", "READ_VIEW_JS", "ZOOM_VIEW_JS"]

_AXIS = re.compile(r"[xy]axis[0-9]*")
_RANGE_KEY = re.compile(r"([xy]axis[0-9]*)\.range(?:\[([01])\])?")
_MAX_AXES = 16

#: JS: ``viewOf(gid)``, the view of the figure plotted in the dcc.Graph of DOM id ``gid``: the axes
#: whose autorange is off, with their ranges (plotly.js keeps the current ones in ``gd.layout``)
_VIEW_OF_JS = """
    const viewOf = (gid) => {
        const outer = document.getElementById(gid);
        const gd = outer && (outer.classList.contains("js-plotly-plot") ? outer
                                                                          : outer.querySelector(".js-plotly-plot"));
        const view = {};
        if (gd && gd.layout) {
            for (const [key, ax] of Object.entries(gd.layout)) {
                if (/^[xy]axis[0-9]*$/.test(key) && ax && ax.autorange === false && Array.isArray(ax.range)) {
                    view[key] = [ax.range[0], ax.range[1]];
                }
            }
        }
        return view;
    };
"""

#: The clientside callback of the export buttons: {"figure", "fmt", "clicks", "view"} of the
#: clicked button, the view read from the plotted figure's layout (the graph's outer div has the
#: dcc.Graph id ``fig-<figure>``).
READ_VIEW_JS = """
function (_clicks) {""" + _VIEW_OF_JS + """
    const dc = window.dash_clientside, cx = dc.callback_context;
    if (!cx.triggered || !cx.triggered.length || !cx.triggered[0].value) { return dc.no_update; }
    const pid = cx.triggered[0].prop_id;
    const id = JSON.parse(pid.slice(0, pid.lastIndexOf(".")));
    return {figure: id.figure, fmt: id.fmt, clicks: cx.triggered[0].value, view: viewOf("fig-" + id.figure),
            t: Date.now()};
}
"""

#: The clientside callback of a graph's ``relayoutData``: {"view", "t"} after a zoom, pan or
#: autorange of an x axis (the view as the plot now shows it); no update for any other relayout
#: (a y zoom, the first draw's autosize), so the server hears of x moves only.
ZOOM_VIEW_JS = """
function (relayout) {""" + _VIEW_OF_JS + """
    const dc = window.dash_clientside, cx = dc.callback_context;
    const moved = relayout && Object.keys(relayout).some((k) => /^xaxis[0-9]*[.](range|autorange)/.test(k));
    if (!moved || !cx.triggered || !cx.triggered.length) { return dc.no_update; }
    const pid = cx.triggered[0].prop_id;
    return {view: viewOf(pid.slice(0, pid.lastIndexOf("."))), t: Date.now()};
}
"""


def _bound(x):
    """A range end as plotly keeps it: a finite number, or a date/category string."""
    if isinstance(x, bool):
        return None
    if isinstance(x, (int, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, str) and 0 < len(x) <= 40:
        return x
    return None


def view_of(view) -> dict[str, list]:
    """The usable part of a view sent by the page: {axis name: [start, end]} (anything else in
    it, a malformed range or an axis name that is none, is dropped)."""
    out: dict[str, list] = {}
    if not isinstance(view, Mapping):
        return out
    for key, rng in view.items():
        if len(out) >= _MAX_AXES or not (isinstance(key, str) and _AXIS.fullmatch(key)):
            continue
        if isinstance(rng, (list, tuple)) and len(rng) == 2:
            lo, hi = _bound(rng[0]), _bound(rng[1])
            if lo is not None and hi is not None and lo != hi:
                out[key] = [lo, hi]
    return out


def view_from_relayout(relayout) -> dict[str, list]:
    """The view of one plotly ``relayoutData`` event: ``xaxis.range[0]``/``[1]`` or
    ``xaxis.range`` set an axis, ``xaxis.autorange`` clears it (returns only the set axes)."""
    ranges: dict[str, list] = {}
    if not isinstance(relayout, Mapping):
        return {}
    for key, value in relayout.items():
        m = _RANGE_KEY.fullmatch(str(key))
        if m is None:
            continue
        axis, end = m.groups()
        if end is None:
            if isinstance(value, (list, tuple)) and len(value) == 2:
                ranges[axis] = list(value)
        else:
            ranges.setdefault(axis, [None, None])[int(end)] = value
    for key, value in relayout.items():
        if str(key).endswith(".autorange") and value:
            ranges.pop(str(key).rsplit(".", 1)[0], None)
    return view_of(ranges)


def apply_view(fig: go.Figure, view: Mapping | None) -> go.Figure:
    """A copy of ``fig`` drawn with the ranges of ``view`` (axes the figure does not have are
    ignored); ``fig`` itself when the view is empty."""
    v = view_of(view)
    if not v:
        return fig
    out = go.Figure(fig)
    present = {k for k in out.layout.to_plotly_json() if _AXIS.fullmatch(k)} | {"xaxis", "yaxis"}
    for axis, rng in v.items():
        if axis in present:
            out.update_layout({axis: {"range": rng, "autorange": False}})
    return out


def _fmt(x) -> str:
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def describe_view(view: Mapping | None) -> str:
    """``"xaxis 10 to 20, yaxis -1 to 3"`` (empty for no view)."""
    return ", ".join(f"{axis} {_fmt(lo)} to {_fmt(hi)}" for axis, (lo, hi) in sorted(view_of(view).items()))


def csv_note(view: Mapping | None) -> str:
    """The leading comment line of a CSV exported from a zoomed view ("" when not zoomed)."""
    text = describe_view(view)
    if not text:
        return ""
    return (f"# all data of the figure; the on-screen view ({text}; axis units, log axes in "
            "log10) is not applied to this table\r\n")
