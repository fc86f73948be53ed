"""Energy: the energy cost of TLAC from the closed-loop runs, per DLC and wind speed, AEP-weighted
(NTM) with the ETM loss apart, and per derating event."""

from __future__ import annotations

import pandas as pd
from dash import Input, html

from app.figures import FigureData, energy_tables
from app.figures.common import empty_figure
from app.figures.compare import Overlay, compare_energy
from app.ids import FIRST_TAB, VIEWS, Ids
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state, set_name

__all__ = ["layout", "figures", "update", "register"]

VIEW = "energy"


def layout(svc) -> html.Div:
    return html.Div(className="view", children=[figure_card("energy-wind", "Energy loss per wind speed"),
                                                figure_card("energy", "Energy loss of TLAC")])


def _not_run() -> FigureData:
    return FigureData(empty_figure("no closed-loop run of these parameters yet: press Run"), pd.DataFrame(),
                      "The energy loss needs the closed-loop TLAC runs; the preview above gives the replay's "
                      "estimate meanwhile.")


def figures(svc, state: ViewState) -> dict:
    def tables():
        ev = svc.energy(state.params, state.thresholds)
        return _not_run() if ev is None else energy_tables(ev.loss, ev.aep, ev.events)

    def by_wind_speed():
        ev = svc.energy(state.params, state.thresholds)
        if ev is None:
            return _not_run()
        name = f"TLAC · {set_name(svc, state)}"
        return compare_energy([Overlay("A", name, ev.loss)], title="Energy loss of TLAC per wind speed")
    return {"energy-wind": by_wind_speed, "energy": tables}


def update(svc, active, baseline_state, params_data) -> list:
    return display(VIEW, figures, svc, active, baseline_state, make_state(params_data))


def register(app, actx) -> None:
    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.PARAMS, "data"), Input(Ids.JOB_RESULT, "data"), Input(Ids.STORE_VERSION, "data"),
                  prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, baseline_state, params_data, _result, _version):
        return update(actx.svc, active, baseline_state, params_data)
