"""The result strip next to Run: once the closed-loop runs of the current set are stored, what
they found (the evaluated report of tlac_core.workflow.reports: extreme-load changes at
p = 0.01 per 100 s segment with their 90 % paired-seed bootstrap intervals, DEL changes, energy
loss, derated time), the preview's open-loop prediction beside it, and the change against a
reference set (default: the set run before this one).

:func:`strip_rows` is the pure part (report dicts in, rows out); :func:`result_strip` reads the
stored reports (app.services.result_report: the Run job computes a set's report at its end; a set
run elsewhere gets it once in the background while the strip polls), so a page load never runs
the bootstrap."""

from __future__ import annotations

from collections.abc import Mapping

from dash import Input, Output, State, dcc, html, no_update

from app.ids import Ids
from app.services import BaselineMissing, ConfigError, StoreError
from app.services.result_report import COMPUTING, FAILED, NOT_RUN, READY, read_report, request_report
from app.views.common import make_state

__all__ = ["layout", "strip_rows", "result_strip", "reference_options", "PREVIOUS", "PROBABILITY", "register"]

#: the reference picker's value for "the set run before this one"
PREVIOUS = "previous"
#: the exceedance probability per 100 s segment the strip reports (the report's headline)
PROBABILITY = "p0.01"

_LOADS = (("tower_fa", "tower-bottom fore-aft"), ("blade_flap", "blade-root flap"), ("shaft", "shaft"))


def layout() -> html.Section:
    return html.Section(className="result-strip-wrap", **{"aria-label": "closed-loop result"}, children=[
        html.Div(className="result-strip-head", children=[
            html.Strong("Closed-loop result"),
            html.Label("compare with", htmlFor=Ids.REFERENCE_SET, className="reference-label"),
            dcc.Dropdown(id=Ids.REFERENCE_SET, options=[{"label": "the previous run", "value": PREVIOUS}],
                         value=PREVIOUS, clearable=False, searchable=False, className="reference-set"),
        ]),
        html.Div(id=Ids.RESULT_STRIP, className="result-strip", role="status",
                 children="No closed-loop run of this parameter set yet: press Run to get its result here."),
        dcc.Interval(id=Ids.RESULT_POLL, interval=2000, disabled=True),
    ])


def _get(d: Mapping | None, *path):
    for key in path:
        if not isinstance(d, Mapping):
            return None
        d = d.get(key)
    return d


def _pct100(x):
    return None if x is None else 100.0 * float(x)


def strip_rows(report: Mapping, predicted: Mapping | None = None, reference: Mapping | None = None) -> list[dict]:
    """Rows ``{"what", "unit", "value", "ci", "significant", "predicted", "reference", "change"}``
    of the strip: ``report`` and ``reference`` are tlac_report dicts (``reference`` may be None),
    ``predicted`` a Preview summary (derated fractions, energy estimates). Values are in %
    (load and DEL changes against the baseline, energy loss, derated time); ``change`` is value
    minus reference in percentage points."""
    rows = []

    def add(what, value, ref, ci=None, significant=None, predicted_value=None):
        rows.append({"what": what, "unit": "%", "value": value, "ci": ci, "significant": significant,
                     "predicted": predicted_value, "reference": ref,
                     "change": None if value is None or ref is None else value - ref})

    for key, name in _LOADS:
        add(f"{name} extreme, p = {PROBABILITY[1:]}", _get(report, "load_change_pct", key, PROBABILITY),
            _get(reference, "load_change_pct", key, PROBABILITY), _get(report, "ci90_pct", key, PROBABILITY),
            _get(report, "significant", key, PROBABILITY))
    for key, name in _LOADS:
        ci = _get(report, "del_ci90_pct", key)
        add(f"{name} DEL", _get(report, "del_change_pct", key), _get(reference, "del_change_pct", key),
            ci if ci and None not in ci else None,
            None if not ci or None in ci else not (ci[0] <= 0.0 <= ci[1]))
    p = predicted or {}
    for key, name, pred in (("ntm", "energy loss NTM", "energy_ntm_pct"), ("etm", "energy loss ETM", "energy_etm_pct"),
                            ("aep", "energy loss, AEP-weighted", None)):
        add(name, _get(report, "energy_loss_pct", key), _get(reference, "energy_loss_pct", key),
            predicted_value=p.get(pred) if pred else None)
    for key, name in (("ntm", "derated time NTM"), ("etm", "derated time ETM")):
        add(name, _pct100(_get(report, "derated_fraction", key)), _pct100(_get(reference, "derated_fraction", key)),
            predicted_value=_pct100(p.get(f"derated_{key}")))
    return rows


def _fmt(x, signed: bool = False) -> str:
    if x is None:
        return "–"
    return f"{x:+.2f}" if signed else f"{x:.2f}"


def _table(rows: list[dict], ref_name: str | None) -> html.Table:
    head = ["", "closed loop [%]", "90 % interval", "preview predicts [%]",
            f"reference {ref_name} [%]" if ref_name else "reference", "change [pp]"]
    body = []
    for r in rows:
        ci = "–" if not r["ci"] else f"{r['ci'][0]:+.2f} … {r['ci'][1]:+.2f}"
        if r["significant"] is False:
            ci += " (includes 0)"
        signed = "change" in r["what"] or "extreme" in r["what"] or "DEL" in r["what"]
        body.append(html.Tr([html.Th(r["what"], scope="row"), html.Td(_fmt(r["value"], signed)), html.Td(ci),
                             html.Td(_fmt(r["predicted"])), html.Td(_fmt(r["reference"], signed)),
                             html.Td(_fmt(r["change"], True))]))
    return html.Table(className="result-table", children=[
        html.Thead(html.Tr([html.Th(h, scope="col") for h in head])), html.Tbody(body)])


def reference_options(svc, current: str | None) -> list[dict]:
    """The reference picker's options: the previous run, then every other stored set by name."""
    out = [{"label": "the previous run", "value": PREVIOUS}]
    for digest in reversed(svc.run_order()):
        if digest != current:
            out.append({"label": f"setup {digest}", "value": digest})
    return out


def _reference_report(svc, ref: str) -> dict | None:
    """The reference set's stored report, else its point estimates (no intervals: cheap)."""
    params, mode = svc.params_of_setup(ref), svc.mode_of_setup(ref)
    if params is None or mode is None:
        return None
    return read_report(svc, params, mode) or svc.report(params, mode)


def result_strip(svc, params_data, reference: str | None, baseline_state: Mapping | None) -> list:
    """[strip content, reference options, poll disabled]: the stored report of the current set
    (one being computed in the background: a note, and the poll on until it is there)."""
    if not (baseline_state or {}).get("ready"):
        return ["The result shows here once the baseline runs are built and a closed-loop run is done.", no_update,
                True]
    state = make_state(params_data)
    try:
        digest = svc.setup_digest(state.params, state.thresholds)
        report = read_report(svc, state.params, state.thresholds)
        status, detail = (READY, "") if report is not None else request_report(svc, state.params, state.thresholds)
    except (BaselineMissing, ConfigError, StoreError) as err:
        return [html.Span(f"No result: {err}", className="error"), no_update, True]
    if status == NOT_RUN:  # (the options are listed only with a result: a slider move stays cheap)
        return [f"No closed-loop run of setup {digest} yet: press Run to get its result here.", no_update, True]
    if status == COMPUTING:
        return [f"Setup {digest}: its closed-loop runs are stored; computing its result once "
                f"({svc.n_boot}-resample bootstrap intervals); it shows here when done.", no_update, False]
    if status == FAILED:
        return [html.Span(f"No result for setup {digest}: {detail}", className="error"), no_update, True]
    options = reference_options_safe(svc, digest)
    ref = svc.previous_run(digest) if reference in (None, PREVIOUS) else reference
    ref_report = _reference_report(svc, ref) if ref and ref != digest else None
    predicted = svc.preview(state.params, state.thresholds).summary
    rows = strip_rows(report, predicted, ref_report)
    n_seeds = len(report.get("evaluation_seeds") or [])
    note = (f"Setup {digest} · thresholds {state.thresholds} · changes against the baseline on the same "
            f"{n_seeds} evaluation seeds; intervals: 90 % paired-seed bootstrap; p per 100 s segment.")
    warn = [html.Div("; ".join(report["warnings"]), className="status-muted")] if report.get("warnings") else []
    return [[html.Div(note, className="result-note"), _table(rows, ref_report and f"setup {ref}"), *warn], options,
            True]


def reference_options_safe(svc, current: str | None) -> list[dict]:
    try:
        return reference_options(svc, current)
    except (BaselineMissing, ConfigError, StoreError):
        return [{"label": "the previous run", "value": PREVIOUS}]


def register(app, actx) -> None:
    @app.callback(Output(Ids.RESULT_STRIP, "children"), Output(Ids.REFERENCE_SET, "options"),
                  Output(Ids.RESULT_POLL, "disabled"),
                  Input(Ids.PARAMS, "data"), Input(Ids.REFERENCE_SET, "value"), Input(Ids.JOB_RESULT, "data"),
                  Input(Ids.STORE_VERSION, "data"), Input(Ids.RESULT_POLL, "n_intervals"), State(Ids.BASELINE, "data"))
    def _strip(params_data, reference, _result, _version, _poll, baseline_state):
        return result_strip(actx.svc, params_data, reference, baseline_state)
