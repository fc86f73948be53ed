"""The replay preview above the tabs: on every parameter change, the detector replayed open loop
on the stored baseline estimates (derated time fractions and energy cost per DLC, the threshold
curves) before any closed-loop run; and whether the closed-loop runs of the set are stored."""

from __future__ import annotations

import math
from collections.abc import Mapping

from dash import ALL, Input, Output, State, html, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.figures import replay_summary
from app.ids import Ids
from app.services import BaselineMissing, ConfigError, StoreError
from app.views.common import (
    ViewState,
    figure_card,
    figure_outputs,
    first_set_name,
    first_value,
    make_state,
    memoised,
    render,
    set_name,
)
from app.views.panel import panel_check, params_store

__all__ = ["layout", "figures", "kpis", "kpi_summary", "update_preview", "preview_from_panel", "closed_loop_status",
           "register", "FIGURES"]

FIGURES = ("replay-summary",)


def layout(threshold_note: str = "", drawn: list | None = None) -> html.Section:
    """The KPI boxes and the replay figure; ``drawn``: what :func:`update_preview` gives for the
    page's parameter set (else dashes and a placeholder until the callback answers)."""
    boxes, figure = (drawn[0], drawn[1:]) if drawn is not None else (kpis(None), None)
    return html.Section(className="preview", children=[
        html.Div(id=Ids.KPI, className="kpis", children=boxes),
        figure_card("replay-summary", "Replay preview: thresholds and predicted derating", threshold_note,
                    drawn=figure),
    ])


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.2f} %"


def _kpi(title: str, value: str, note: str, key: str) -> html.Div:
    return html.Div(className=f"kpi kpi-{key}", children=[
        html.Div(title, className="kpi-title"), html.Div(value, className="kpi-value", id=f"kpi-{key}"),
        html.Div(note, className="kpi-note")])


def kpis(summary: Mapping | None) -> list:
    """The KPI boxes of a Preview summary (dashes before the baseline exists)."""
    s = summary or {}
    e_n, e_e = s.get("energy_ntm_pct"), s.get("energy_etm_pct")
    cutoff = s.get("cutoff_hz")
    return [
        _kpi("NTM derated time", _pct(s.get("derated_ntm")), "predicted, DLC 1.2", "derated-ntm"),
        _kpi("ETM derated time", _pct(s.get("derated_etm")), "predicted, DLC 1.3", "derated-etm"),
        _kpi("NTM energy cost", "–" if e_n is None else f"{e_n:.2f} %", "estimate (open loop)", "energy-ntm"),
        _kpi("ETM energy cost", "–" if e_e is None else f"{e_e:.2f} %", "estimate (open loop)", "energy-etm"),
        _kpi("filter cut-off", "–" if cutoff is None else f"{cutoff:.3f} Hz",
             s.get("cutoff_note", ""), "cutoff"),
    ]


def figures(svc, state: ViewState) -> dict:
    def summary():
        pv = svc.preview(state.params, state.thresholds)
        fd = replay_summary(pv.replay, pv.thresholds, quantile=state.params.quantile)
        return fd._replace(caption=f"{fd.caption} {svc.threshold_note(state.thresholds)}")
    return {"replay-summary": summary}


def kpi_summary(svc, state: ViewState) -> dict:
    """What the KPI boxes show of the preview of ``state``: its numbers (None where not finite,
    as a saved copy reads them) and how the cut-off was set; the replay's own time left out."""
    pv = svc.preview(state.params, state.thresholds)
    numbers = {k: (float(v) if v is not None and math.isfinite(v) else None) for k, v in pv.summary.items()
               if k != "replay_s"}
    return {**numbers, "cutoff_note": "auto: coherence falls to 0.5" if pv.cutoff_auto else "set by hand"}


def _is_summary(value) -> bool:
    return isinstance(value, dict) and isinstance(value.get("cutoff_note"), str)


def update_preview(svc, params_data, baseline_state, first: bool = False) -> list:
    """[KPI boxes, replay-summary figure, caption, config]; ``first``: for the page's first view
    (its KPIs, figure and set name may come from disk, app.views.common.first_value)."""
    if not (baseline_state or {}).get("ready"):
        raise PreventUpdate
    state = make_state(params_data)
    try:
        summary = (first_value(svc, state, "preview-kpis", lambda: kpi_summary(svc, state), _is_summary) if first
                   else kpi_summary(svc, state))
    except (BaselineMissing, ConfigError, StoreError):
        summary = None
    name = first_set_name(svc, state) if first else set_name(svc, state)
    return [kpis(summary), *render(memoised(svc, state, figures(svc, state)), FIGURES, name,
                                   (svc, state) if first else None)]


def closed_loop_status(svc, params_data, baseline_state) -> html.Span:
    """Whether the closed-loop runs of the current parameter set are stored."""
    if not (baseline_state or {}).get("ready"):
        return html.Span("Closed loop: waiting for the baseline runs.", className="status-muted")
    state = make_state(params_data)
    try:
        missing, total = svc.closed_loop_status(state.params, state.thresholds)
        digest = svc.setup_digest(state.params, state.thresholds)
    except (BaselineMissing, ConfigError, StoreError) as err:
        return html.Span(f"Closed loop: {err}", className="error")
    if missing == 0:
        return html.Span([html.Strong("Closed loop: stored"), f" — all {total} cases of setup {digest} are in the "
                          "store; the views show them."], className="status-ok")
    done = total - missing
    return html.Span([html.Strong("Closed loop: not run"), f" for these parameters ({done}/{total} cases stored, "
                      f"setup {digest}); press Run to simulate the set with TLAC."], className="status-muted")


def preview_from_panel(svc, values, id_list, cutoff_mode, baseline_state, thresholds=None, current=None) -> list:
    """update_preview straight from the panel's controls (a slider move is one request), plus the
    parameter set shown for the ``params`` store, which then triggers the closed-loop status and
    the views (no update when it is the ``current`` set: the page's first call then starts
    nothing); invalid values: no update (everything keeps the last valid set)."""
    check = panel_check(values, id_list, cutoff_mode)
    if not check.ok:
        raise PreventUpdate
    data = params_store(check.params, thresholds)
    return [*update_preview(svc, data, baseline_state), no_update if data == current else data]


def register(app, actx) -> None:
    @app.callback(Output(Ids.KPI, "children"), *figure_outputs(FIGURES), Output(Ids.PARAMS, "data"),
                  Input({"type": ids.PARAM, "name": ALL}, "value"), Input(Ids.CUTOFF_MODE, "value"),
                  Input(Ids.BASELINE, "data"), Input(Ids.THRESHOLD_MODE, "value"),
                  State({"type": ids.PARAM, "name": ALL}, "id"), State(Ids.PARAMS, "data"),
                  prevent_initial_call=True)  # the page comes with the preview of its set (app.layout.shell)
    def _preview(values, cutoff_mode, baseline_state, thresholds, id_list, current):
        return preview_from_panel(actx.svc, values, id_list, cutoff_mode, baseline_state, thresholds, current)

    # after the preview has answered (it needs the CPU first: it writes PARAMS), and whenever the
    # store grew
    @app.callback(Output(Ids.CLOSED_LOOP_STATUS, "children"),
                  Input(Ids.PARAMS, "data"), Input(Ids.JOB_RESULT, "data"), Input(Ids.STORE_VERSION, "data"),
                  State(Ids.BASELINE, "data"))
    def _status(params_data, _result, _version, baseline_state):
        return closed_loop_status(actx.svc, params_data, baseline_state)

