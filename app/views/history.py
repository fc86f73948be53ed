"""History: every closed-loop TLAC parameter set in the store with its parameters and key figures,
the load-vs-energy trade-off with the Pareto front, and two runs side by side (pick A and B; A
can be loaded back into the panel)."""

from __future__ import annotations

import pandas as pd
from dash import Input, Output, State, dcc, html
from dash.exceptions import PreventUpdate

from app.figures import FigureData, compare_runs, tradeoff_figure
from app.figures.common import empty_figure
from app.ids import FIRST_TAB, VIEWS, Ids
from app.services.compare import set_labels
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state

__all__ = ["layout", "figures", "update", "choices", "register"]

VIEW = "history"


def layout(svc) -> html.Div:
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[
            html.Label("run A"), dcc.Dropdown(id=Ids.HIST_A, options=[], clearable=True, className="run-picker"),
            html.Label("run B"), dcc.Dropdown(id=Ids.HIST_B, options=[], clearable=True, className="run-picker"),
            html.Button("Load A into the panel", id=Ids.HIST_LOAD, n_clicks=0, className="secondary"),
            html.Span(id=Ids.HIST_MESSAGE, className="status-muted")]),
        figure_card("tradeoff", "Trade-off: extreme-load reduction vs energy loss"),
        figure_card("compare-runs", "Two runs side by side"),
    ])


def _empty(message: str) -> FigureData:
    return FigureData(empty_figure(message), pd.DataFrame(), message)


def figures(svc, state: ViewState) -> dict:
    def trade():
        table = svc.history()
        if table.empty:
            return _empty("no closed-loop TLAC run in the store yet: press Run")
        return tradeoff_figure(table, selected=tuple(s for s in (state.hist_a, state.hist_b) if s),
                               labels=set_labels(table.to_dict("records")))

    def pair():
        table = svc.history()
        a, b = state.hist_a, state.hist_b
        if table.empty or not a or not b or a == b or not {a, b} <= set(table["setup"]):
            return _empty("pick two different runs A and B to compare them")
        rows = [table[table["setup"] == k].iloc[0].to_dict() for k in (a, b)]
        return compare_runs(table, (a, b), labels=set_labels(rows))
    return {"tradeoff": trade, "compare-runs": pair}


def update(svc, active, baseline_state, a, b) -> list:
    return display(VIEW, figures, svc, active, baseline_state, make_state(None, hist_a=a, hist_b=b))


def choices(svc, active, params_data, a, b) -> list:
    """[options A, value A, options B, value B, message]: one option per stored parameter set."""
    if active != VIEW:
        raise PreventUpdate
    table = svc.history()
    if table.empty:
        return [[], None, [], None, "No closed-loop TLAC runs of this case set in the store yet."]
    options = []
    rows = table.to_dict("records")
    for row, differs in zip(rows, set_labels(rows), strict=True):
        aep, tower = row.get("energy_loss_aep_pct"), row.get("tower_fa_reduction_pct")
        figures = ("figures n/a" if aep is None or tower is None
                   else f"AEP loss {aep:.3g} %, tower extreme {-tower:+.3g} %")
        label = f"setup {row['setup']} · {differs} · {figures}" + (" · Pareto" if row.get("pareto") else "")
        options.append({"label": label, "value": row["setup"]})
    setups = [o["value"] for o in options]
    current = None
    try:
        state = make_state(params_data)
        current = svc.setup_digest(state.params, state.thresholds)
    except Exception:  # noqa: BLE001 - the current set may not be preparable; the pick stays as it is
        current = None
    a = a if a in setups else (current if current in setups else setups[0])
    b = b if b in setups and b != a else next((s for s in setups if s != a), None)
    return [options, a, options, b, f"{len(setups)} parameter set(s) run on this case set."]


def register(app, actx) -> None:
    @app.callback(Output(Ids.HIST_A, "options"), Output(Ids.HIST_A, "value"), Output(Ids.HIST_B, "options"),
                  Output(Ids.HIST_B, "value"), Output(Ids.HIST_MESSAGE, "children"),
                  Input(Ids.TABS, "value"), Input(Ids.STORE_VERSION, "data"), Input(Ids.JOB_RESULT, "data"),
                  State(Ids.PARAMS, "data"), State(Ids.HIST_A, "value"), State(Ids.HIST_B, "value"),
                  prevent_initial_call=VIEW != FIRST_TAB)
    def _choices(active, _version, _result, params_data, a, b):
        return choices(actx.svc, active, params_data, a, b)

    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.HIST_A, "value"), Input(Ids.HIST_B, "value"), prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, baseline_state, a, b):
        return update(actx.svc, active, baseline_state, a, b)
