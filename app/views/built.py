"""A figure rebuilt on the server as the page shows it: from its name and the page state the
figures are built from (the export buttons and the zoom of a time series both need it)."""

from __future__ import annotations

from dash import State

from app import ids
from app.figures import FigureData
from app.ids import Ids
from app.views import figure_builders
from app.views.common import ViewState, guarded, memoised

__all__ = ["FIGURE_VIEW", "PAGE_STATE", "built_figure"]

#: figure -> the view (figure builder module) that builds it
FIGURE_VIEW = {"replay-summary": "preview"} | {f: v for v, figs in ids.VIEWS.items() for f in figs}

#: the page's controls a figure is built from, in the order app.views.common.make_state takes them
PAGE_STATE = (State(Ids.PARAMS, "data"), State(Ids.EST_CASE, "value"), State(Ids.CL_CASE, "value"),
              State(Ids.EXC_PROBS, "value"), State(Ids.HIST_A, "value"), State(Ids.HIST_B, "value"),
              State(Ids.CMP_A, "value"), State(Ids.CMP_B, "value"), State(Ids.CMP_CASE, "value"),
              State(Ids.CMP_CHANNEL, "value"))


def built_figure(svc, name: str, state: ViewState) -> FigureData:
    """Figure ``name`` (one of :data:`FIGURE_VIEW`) for ``state``, in full: every sample, as
    exported (memoised like the page's own builds; a failed build gives its placeholder)."""
    return guarded(memoised(svc, state, figure_builders()[FIGURE_VIEW[name]](svc, state))[name])
