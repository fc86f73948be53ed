"""Closed loop: baseline vs TLAC time series of a picked case on one shared time axis with the
derated intervals shaded, and the replay of the same case (where TLAC would trigger, before a
run)."""

from __future__ import annotations

from dash import Input, html

from app.figures import closed_loop_timeseries, replay_timeseries
from app.ids import FIRST_TAB, VIEWS, Ids
from app.views import case_picker as ranking
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state
from app.views.estimation import case_picker

__all__ = ["layout", "figures", "update", "register"]

VIEW = "closed-loop"


def layout(svc, case: int | None = None) -> html.Div:
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[html.Label("case"), case_picker(svc, Ids.CL_CASE, case)]),
        ranking.layout(case),
        figure_card("closed-loop-timeseries", "Baseline vs TLAC"),
        figure_card("replay-timeseries", "Replay of the detector on this case (open loop)"),
    ])


def figures(svc, state: ViewState) -> dict:
    def closed():
        cl = svc.closed_loop(state.params, state.thresholds)
        return closed_loop_timeseries(svc.baseline(), None if cl is None else cl.tlac, state.cl_case)

    def replayed():
        return replay_timeseries(svc.preview(state.params, state.thresholds).replay, svc.baseline(), state.cl_case)
    return {"closed-loop-timeseries": closed, "replay-timeseries": replayed}


def update(svc, active, baseline_state, params_data, case) -> list:
    return display(VIEW, figures, svc, active, baseline_state, make_state(params_data, cl_case=case))


def register(app, actx) -> None:
    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.PARAMS, "data"), Input(Ids.CL_CASE, "value"), Input(Ids.JOB_RESULT, "data"),
                  Input(Ids.STORE_VERSION, "data"), prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, baseline_state, params_data, case, _result, _version):
        return update(actx.svc, active, baseline_state, params_data, case)



