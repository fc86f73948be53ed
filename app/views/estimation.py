"""Estimation: actual vs estimated rotor-average time series of a picked case, the estimate/actual
coherence with the 0.5 line (where the filter cut-off comes from), and the error histograms."""

from __future__ import annotations

from dash import Input, State, dcc, html

from app.figures import coherence_figure, error_histograms, estimation_timeseries
from app.ids import FIRST_TAB, VIEWS, Ids
from app.views.common import (
    ViewState,
    display,
    figure_card,
    figure_outputs,
    first_set_name,
    make_state,
    memoised,
    render,
)

__all__ = ["layout", "figures", "update", "register", "case_picker"]

VIEW = "estimation"
TITLES = {"estimation-timeseries": "Actual vs estimated rotor-average wind",
          "coherence": "Coherence of estimate and actual", "error-histograms": "Estimation errors"}


def case_picker(svc, pid: str, case: int | None) -> dcc.Dropdown:
    """A case dropdown starting on ``case`` (the default case, app.views.case_picker: where TLAC
    derates; the first case while unknown)."""
    return dcc.Dropdown(id=pid, options=[{"label": lab, "value": i} for i, lab in enumerate(svc.case_labels())],
                        value=0 if case is None else case, clearable=False, className="case-picker")


def layout(svc, case: int | None = None) -> html.Div:
    """The view; when it is the page's first tab and the page starts on ``case``, with its figures
    drawn for it (the page's first view needs no callback)."""
    drawn = {}
    if case is not None and VIEW == FIRST_TAB:
        state = make_state(None, est_case=case)
        out = render(memoised(svc, state, figures(svc, state)), VIEWS[VIEW], first_set_name(svc, state), (svc, state))
        drawn = {name: out[3 * k: 3 * k + 3] for k, name in enumerate(VIEWS[VIEW])}
    cards = {name: figure_card(name, title, drawn=drawn.get(name)) for name, title in TITLES.items()}
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[html.Label("case"), case_picker(svc, Ids.EST_CASE, case)]),
        cards["estimation-timeseries"],
        html.Div(className="card-row", children=[cards["coherence"], cards["error-histograms"]]),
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
                  Input(Ids.EST_CASE, "value"), State(Ids.PARAMS, "data"),
                  prevent_initial_call=True)  # as the first tab, the page comes with its figures (layout)
    def _update(active, baseline_state, case, params_data):
        return update(actx.svc, active, baseline_state, params_data, case)



