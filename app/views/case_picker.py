"""The case picker: the set's cases ranked by derated time or by the change of a load, each with a
button that shows it in the Closed-loop view; and the default case of the case-level views
(Closed loop, Estimation): the top-ranked case by derated time of the current set, followed as
the set changes until the engineer picks another case.

The numbers come from :mod:`app.services.case_ranking` (tlac_core's replay, derating events,
per-run extremes and energy loss); this module only lays them out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from dash import ALL, Input, Output, State, ctx, dcc, html, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.ids import FIRST_TAB, Ids
from app.services import BaselineMissing, ConfigError, StoreError
from app.services.case_ranking import LOADS, RANKINGS, case_table, rank_cases, ranking_basis, top_case
from app.views.common import first_value, make_state

__all__ = ["layout", "initial_case", "default_case", "ranking_view", "default_cases", "jump_to", "register", "PICKERS"]

#: case-auto store key -> the picker it follows
PICKERS = {"cl": Ids.CL_CASE, "est": Ids.EST_CASE}


def initial_case(svc) -> int | None:
    """The case the pickers start on: the top case of the default parameters (computed here,
    waited for while the warm-up computes it, or read from an earlier start's), None before the
    baseline runs exist (the default-case callback sets the pickers once they do)."""
    state = make_state(None)
    try:
        return first_value(svc, state, "top-case", lambda: top_case(svc, state.params, state.thresholds),
                           lambda v: isinstance(v, int))
    except (BaselineMissing, ConfigError, StoreError):
        return None


def default_case(svc) -> int:
    """The case the pickers follow for the default parameters, 0 before the baseline runs exist."""
    case = initial_case(svc)
    return 0 if case is None else case


def layout(case: int | None = None) -> html.Details:
    """The ranking, and the store of what the pickers were set to by default: ``case``, the page's
    start (None before the baseline runs exist: the default-case callback's first call then sets
    every picker)."""
    options = [{"label": label, "value": key} for key, label in RANKINGS.items()]
    return html.Details(open=True, className="case-ranking", children=[
        html.Summary("Cases ranked: where TLAC derates and where the loads change"),
        html.Div(className="case-ranking-head", children=[
            html.Span("rank by", className="case-ranking-label", id="rank-by-label"),
            dcc.RadioItems(id=Ids.RANK_BY, options=options, value="derated", inline=True, className="param-radio"),
        ]),
        dcc.Store(id=Ids.CASE_AUTO, data=None if case is None else {key: case for key in PICKERS}),
        html.Div(id=Ids.CASE_RANKING, className="case-ranking-table", role="region",
                 **{"aria-label": "ranked cases", "aria-live": "polite"}),
    ])


def _pct(x, signed: bool = False) -> str:
    if x is None or not math.isfinite(float(x)):
        return "–"
    return f"{float(x):+.1f} %" if signed else f"{float(x):.1f} %"


_HEAD = ("rank", "case", "derated (replay)", "derated (closed loop)",
         *(f"Δ {v} max" for v in LOADS.values()), "energy loss", "")


def _table(ranked, current: int | None, basis: str) -> html.Table:
    rows = []
    for r in ranked.itertuples(index=False):
        case = int(r.case)
        shown = case == current
        rows.append(html.Tr(className="current" if shown else None, children=[
            html.Td(str(r.rank) if r.rank else "–"),
            html.Th(r.label, scope="row"),
            html.Td(_pct(100 * r.derated_replay)),
            html.Td(_pct(100 * r.derated_closed)),
            *[html.Td(_pct(getattr(r, f"{k}_change_pct"), signed=True)) for k in LOADS],
            html.Td(_pct(r.energy_loss_pct, signed=True)),
            html.Td(html.Button("shown" if shown else "show", id=ids.case_jump(case), n_clicks=0,
                                className="secondary case-jump", disabled=shown,
                                title=f"show {r.label} in the Closed-loop view")),
        ]))
    return html.Table(className="result-table ranking-table", **{"data-basis": basis}, children=[
        html.Thead(html.Tr([html.Th(h, scope="col") for h in _HEAD])), html.Tbody(rows)])


def ranking_view(svc, params_data: Mapping | None, by: str | None, current, baseline_state: Mapping | None) -> list:
    """[the ranked table with its note] of the current set (or why there is none)."""
    if not (baseline_state or {}).get("ready"):
        return [html.P("The ranking opens when the baseline runs are built.", className="result-note")]
    state = make_state(params_data)
    by = by if by in RANKINGS else "derated"
    try:
        table = case_table(svc, state.params, state.thresholds)
    except (BaselineMissing, ConfigError, StoreError) as err:
        return [html.P(f"No ranking: {err}", className="result-note error")]
    basis = ranking_basis(table, by)
    ranked = rank_cases(table, by)
    run = bool(ranked["derated_closed"].notna().all())
    if by == "derated":
        note = ("Ranked by the derated time of this set's closed-loop runs (P_sp < 1 after the transient)." if run
                else "Ranked by the derated time the replay predicts (open loop; no closed-loop run of this set yet).")
    else:
        note = (f"Ranked by the change of each case's {LOADS[by]} maximum, TLAC vs baseline, largest first "
                "(reductions and increases)." if run else
                "The load changes need this set's closed-loop runs: press Run. Until then the cases keep the set's "
                "order.")
    return [html.P(note + " Load and energy columns: TLAC against the baseline of the same case.",
                   className="result-note"),
            _table(ranked, current if isinstance(current, int) else None, basis)]


def default_cases(svc, params_data: Mapping | None, baseline_state: Mapping | None, cl, est,
                  auto: Mapping | None) -> list:
    """[Closed-loop case, Estimation case, case-auto store]: each picker the engineer has not
    changed (its value is what this callback set last; on the page's first call, every picker)
    follows the top case by derated time."""
    if not (baseline_state or {}).get("ready"):
        raise PreventUpdate
    state = make_state(params_data)
    try:
        top = top_case(svc, state.params, state.thresholds)
    except (BaselineMissing, ConfigError, StoreError):
        raise PreventUpdate from None
    first = not isinstance(auto, Mapping)
    auto = {} if first else dict(auto)
    new = dict(auto)
    out = []
    for key, value in (("cl", cl), ("est", est)):
        if first or value is None or value == auto.get(key):  # not picked by hand: follow the ranking
            out.append(no_update if value == top else top)
            new[key] = top
        else:
            out.append(no_update)
    return [*out, new if new != auto else no_update]


def jump_to(triggered: Mapping | None, value) -> int:
    """The case of the ranking button that was clicked."""
    if not isinstance(triggered, Mapping) or triggered.get("type") != ids.CASE_JUMP or not value:
        raise PreventUpdate
    return int(triggered["case"])


def register(app, actx) -> None:
    @app.callback(Output(Ids.CASE_RANKING, "children"), Input(Ids.PARAMS, "data"), Input(Ids.RANK_BY, "value"),
                  Input(Ids.CL_CASE, "value"), Input(Ids.BASELINE, "data"), Input(Ids.STORE_VERSION, "data"),
                  Input(Ids.TABS, "value"), prevent_initial_call=FIRST_TAB != "closed-loop")
    def _ranking(params_data, by, case, baseline_state, _version, active):
        if active != "closed-loop":
            raise PreventUpdate  # brought up to date when the tab is opened
        return ranking_view(actx.svc, params_data, by, case, baseline_state)

    @app.callback(Output(Ids.CL_CASE, "value"), Output(Ids.EST_CASE, "value"), Output(Ids.CASE_AUTO, "data"),
                  Input(Ids.PARAMS, "data"), Input(Ids.BASELINE, "data"), Input(Ids.STORE_VERSION, "data"),
                  State(Ids.CL_CASE, "value"), State(Ids.EST_CASE, "value"), State(Ids.CASE_AUTO, "data"),
                  prevent_initial_call=True)  # the page starts on the default case (app.layout.shell)
    def _default(params_data, baseline_state, _version, cl, est, auto):
        return default_cases(actx.svc, params_data, baseline_state, cl, est, auto)

    @app.callback(Output(Ids.CL_CASE, "value", allow_duplicate=True),
                  Input({"type": ids.CASE_JUMP, "case": ALL}, "n_clicks"), prevent_initial_call=True)
    def _jump(_clicks):
        return jump_to(ctx.triggered_id, ctx.triggered[0]["value"] if ctx.triggered else None)
