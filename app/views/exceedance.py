"""Exceedance: extreme-load exceedance curves, baseline vs TLAC (when run), with the fitted curve
and the seed-bootstrap band, and the fitted load change at the chosen probabilities."""

from __future__ import annotations

import pandas as pd
from dash import Input, dcc, html

from app.figures import FigureData, exceedance_figure, load_change_table
from app.figures.common import empty_figure
from app.ids import FIRST_TAB, VIEWS, Ids
from app.services import EXCEEDANCE_PROBABILITIES
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state

__all__ = ["layout", "figures", "update", "register"]

VIEW = "exceedance"


def layout(svc) -> html.Div:
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[
            html.Label("load change at exceedance probability (per 100 s segment)"),
            dcc.Checklist(id=Ids.EXC_PROBS, options=[{"label": f"{p:g}", "value": p} for p in EXCEEDANCE_PROBABILITIES],
                          value=[0.1, 0.01], inline=True, className="param-check")]),
        figure_card("exceedance", "Extreme-load exceedance, baseline vs TLAC"),
        figure_card("load-change", "Load change at the chosen probabilities"),
    ])


def figures(svc, state: ViewState) -> dict:
    def curves():
        ev = svc.exceedance(state.params, state.probabilities, state.thresholds)
        return exceedance_figure(ev.baseline, ev.tlac, ev.compare, per="segment")

    def table():
        ev = svc.exceedance(state.params, state.probabilities, state.thresholds)
        if ev.compare is None:
            return FigureData(empty_figure("no closed-loop run of these parameters yet: press Run"), pd.DataFrame(),
                              "The load change needs the closed-loop TLAC runs of the current parameter set.")
        return load_change_table(ev.compare)
    return {"exceedance": curves, "load-change": table}


def update(svc, active, baseline_state, params_data, probabilities) -> list:
    return display(VIEW, figures, svc, active, baseline_state, make_state(params_data, probabilities=probabilities))


def register(app, actx) -> None:
    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.PARAMS, "data"), Input(Ids.EXC_PROBS, "value"), Input(Ids.JOB_RESULT, "data"),
                  Input(Ids.STORE_VERSION, "data"), prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, baseline_state, params_data, probabilities, _result, _version):
        return update(actx.svc, active, baseline_state, params_data, probabilities)
