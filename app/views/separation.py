"""Separation: ETM vs NTM segment statistics over wind speed with the live threshold curves of the
current parameters, and the separability (ROC AUC) per statistic and wind speed."""

from __future__ import annotations

from dash import Input, html

from app.figures import separability_figure, separation_scatter
from app.ids import FIRST_TAB, VIEWS, Ids
from app.views.common import ViewState, display, figure_card, figure_outputs, make_state

__all__ = ["layout", "figures", "update", "register"]

VIEW = "separation"


def layout(svc) -> html.Div:
    return html.Div(className="view", children=[
        figure_card("separation-scatter", "ETM vs NTM segment statistics and the thresholds",
                    "Estimated statistics per 100 s segment (what the detector can see); the threshold curves "
                    "follow the panel."),
        figure_card("separability", "Separability of ETM from NTM"),
    ])


def _with_note(svc, state: ViewState, fd):
    """``fd`` with where the thresholds come from (and both seed lists) in its caption."""
    return fd._replace(caption=f"{fd.caption} {svc.threshold_note(state.thresholds)}")


def figures(svc, state: ViewState) -> dict:
    return {
        "separation-scatter": lambda: _with_note(svc, state, separation_scatter(
            svc.separation(), svc.thresholds(state.params, state.thresholds), quantile=state.params.quantile)),
        "separability": lambda: separability_figure(svc.separation()),
    }


def update(svc, active, baseline_state, params_data) -> list:
    return display(VIEW, figures, svc, active, baseline_state, make_state(params_data))


def register(app, actx) -> None:
    @app.callback(*figure_outputs(VIEWS[VIEW]), Input(Ids.TABS, "value"), Input(Ids.BASELINE, "data"),
                  Input(Ids.PARAMS, "data"), prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, baseline_state, params_data):
        return update(actx.svc, active, baseline_state, params_data)
