"""Estimation: actual vs estimated rotor-average time series of a picked case, the estimate/actual
coherence with the 0.5 line (where the filter cut-off comes from), and the error histograms."""

from __future__ import annotations

from dash import Input, State, dcc, html

from app.figures import coherence_figure, error_histograms, estimation_timeseries
from app.ids import VIEWS, Ids
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state

__all__ = ["layout", "figures", "update", "register", "case_picker"]

VIEW = "estimation"


def case_picker(svc, pid: str) -> dcc.Dropdown:
    """A case dropdown starting on the default case (app.views.case_picker: where TLAC derates)."""
    from app.views.case_picker import initial_case

    return dcc.Dropdown(id=pid, options=[{"label": lab, "value": i} for i, lab in enumerate(svc.case_labels())],
                        value=initial_case(svc), clearable=False, className="case-picker")


def layout(svc) -> html.Div:
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[html.Label("case"), case_picker(svc, Ids.EST_CASE)]),
        figure_card("estimation-timeseries", "Actual vs estimated rotor-average wind"),
        html.Div(className="card-row", children=[
            figure_card("coherence", "Coherence of estimate and actual"),
            figure_card("error-histograms", "Estimation errors")]),
    ])


def figures(svc, state: ViewState) -> dict:
    return {
        "estimation-timeseries": lambda: estimation_timeseries(svc.baseline(), state.est_case),
        "coherence": lambda: coherence_figure(svc.coherence()),
        "error-histograms": lambda: error_histograms(svc.estimation_errors()),
    }


def update(svc, active, baseline_state, params_data, case) -> list:
    return display(VIEW, figures, svc, active, baseline_state, make_state(params_data, est_case=case))


def register(app, actx) -> None:
    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.EST_CASE, "value"), State(Ids.PARAMS, "data"))
    def _update(active, baseline_state, case, params_data):
        return update(actx.svc, active, baseline_state, params_data, case)



