"""Compare: any two stored closed-loop parameter sets A and B and the baseline overlaid on the
extreme-load exceedance curves, the energy loss per wind speed, the lifetime DELs and one case's
time series of a chosen channel. Each set is named by its one name (its setup digest, as in the
status line and History) and what differs from the other set.

A tab of its own rather than a section of History: the four overlays need their own pickers
(case, channel) and take a few seconds on a new pair (two exceedance fits, two rainflow counts),
which History's trade-off and table should not wait for."""

from __future__ import annotations

import functools

import pandas as pd
from dash import Input, Output, State, dcc, html
from dash.exceptions import PreventUpdate

from app.figures.common import FigureData, empty_figure
from app.figures.compare import (
    TIMESERIES_CHANNELS,
    Overlay,
    compare_dels,
    compare_energy,
    compare_exceedance,
    compare_timeseries,
)
from app.ids import FIRST_TAB, VIEWS, Ids
from app.services.compare import compare_sets, set_labels, stored_sets
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state
from app.views.estimation import case_picker

__all__ = ["layout", "figures", "update", "choices", "register", "VIEW"]

VIEW = "compare"


def layout(svc, case: int | None = None) -> html.Div:
    channels = [{"label": lab.replace("<sub>", "").replace("</sub>", ""), "value": k}
                for k, (lab, _) in TIMESERIES_CHANNELS.items()]
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[
            html.Label("set A", htmlFor=Ids.CMP_A),
            dcc.Dropdown(id=Ids.CMP_A, options=[], clearable=False, className="run-picker"),
            html.Label("set B", htmlFor=Ids.CMP_B),
            dcc.Dropdown(id=Ids.CMP_B, options=[], clearable=False, className="run-picker"),
            html.Span(id=Ids.CMP_MESSAGE, className="status-muted")]),
        figure_card("compare-exceedance", "Extreme-load exceedance: baseline, A and B"),
        html.Div(className="card-row", children=[
            figure_card("compare-energy", "Energy loss per wind speed"),
            figure_card("compare-dels", "Lifetime damage-equivalent loads")]),
        html.Div(className="view-controls", children=[
            html.Label("case", htmlFor=Ids.CMP_CASE), case_picker(svc, Ids.CMP_CASE, case),
            html.Label("channel", htmlFor=Ids.CMP_CHANNEL),
            dcc.Dropdown(id=Ids.CMP_CHANNEL, options=channels, value="tower_base_fa", clearable=False,
                         className="case-picker")]),
        figure_card("compare-timeseries", "One case over time: baseline, A and B"),
    ])


def _empty(message: str) -> FigureData:
    return FigureData(empty_figure(message), pd.DataFrame(), message)


def figures(svc, state: ViewState) -> dict:
    a, b = state.cmp_a, state.cmp_b

    @functools.cache
    def comparison():
        return compare_sets(svc, a, b)

    def overlays(part):
        return [Overlay(s.role, s.name, part(s)) for s in comparison().sets]

    def guard(build):
        def thunk():
            if not a or not b or a == b:
                return _empty("pick two different stored sets A and B (press Run to store a set)")
            return build()
        return thunk

    return {
        "compare-exceedance": guard(lambda: compare_exceedance(comparison().baseline_curves, overlays(
            lambda s: s.curves), {s.role: s.changes for s in comparison().sets})),
        "compare-energy": guard(lambda: compare_energy(overlays(lambda s: s.energy.loss))),
        "compare-dels": guard(lambda: compare_dels(overlays(lambda s: s.dels))),
        "compare-timeseries": guard(lambda: compare_timeseries(
            comparison().baseline, overlays(lambda s: s.closed.tlac), state.cmp_case, state.cmp_channel)),
    }


def update(svc, active, baseline_state, params_data, a, b, case, channel) -> list:
    state = make_state(params_data, cmp_a=a, cmp_b=b, cmp_case=case, cmp_channel=channel)
    return display(VIEW, figures, svc, active, baseline_state, state)


def choices(svc, active, params_data, a, b) -> list:
    """[options A, value A, options B, value B, message]: one option per stored set, labelled by
    its one name and what differs among the stored sets. Defaults: A the current set if it is
    stored, else the latest; B the set run before A."""
    if active != VIEW:
        raise PreventUpdate
    stored = stored_sets(svc)  # oldest first
    if not stored:
        return [[], None, [], None, "No closed-loop TLAC runs of this case set in the store yet: press Run."]
    setups = list(stored)
    options = [{"label": f"setup {d} · {lab}", "value": d}
               for d, lab in zip(setups, set_labels(list(stored.values())), strict=True)]
    try:
        state = make_state(params_data)
        current = svc.setup_digest(state.params, state.thresholds)
    except Exception:  # noqa: BLE001 - the current set may not be preparable; fall back to the latest
        current = None
    a = a if a in setups else (current if current in setups else setups[-1])
    if b not in setups or b == a:
        i = setups.index(a)  # the set run before A, else the latest other one
        b = setups[i - 1] if i > 0 else next((d for d in reversed(setups) if d != a), None)
    note = f"{len(setups)} stored set(s)." + ("" if b else " Run a second parameter set to compare two.")
    return [options, a, options, b, note]


def register(app, actx) -> None:
    @app.callback(Output(Ids.CMP_A, "options"), Output(Ids.CMP_A, "value"), Output(Ids.CMP_B, "options"),
                  Output(Ids.CMP_B, "value"), Output(Ids.CMP_MESSAGE, "children"),
                  Input(Ids.TABS, "value"), Input(Ids.STORE_VERSION, "data"), Input(Ids.JOB_RESULT, "data"),
                  State(Ids.PARAMS, "data"), State(Ids.CMP_A, "value"), State(Ids.CMP_B, "value"),
                  prevent_initial_call=VIEW != FIRST_TAB)
    def _choices(active, _version, _result, params_data, a, b):
        return choices(actx.svc, active, params_data, a, b)

    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.CMP_A, "value"), Input(Ids.CMP_B, "value"), Input(Ids.CMP_CASE, "value"),
                  Input(Ids.CMP_CHANNEL, "value"), State(Ids.PARAMS, "data"), prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, baseline_state, a, b, case, channel, params_data):
        return update(actx.svc, active, baseline_state, params_data, a, b, case, channel)
