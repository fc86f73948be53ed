"""Closed-loop re-runs and the first-use build as background jobs: Run, Cancel, progress, and the
watch that tells a killed worker from a cancel.

Flow: Run (or a page that finds the baseline runs missing) -> :func:`request_job` checks the
parameters and the job limit and writes a job record -> the ``job-request`` store starts the
background callback :func:`job_body` (a forked process or a Celery worker) that runs the cases
through services into the store -> its small result dict lands in ``job-result``. Every second
:func:`watch_jobs` reads the job record: it reports failures Dash cannot see (a killed worker
looks like a cancel to Dash), other pages' jobs, the end of a first-use build, and bumps
``store-version`` when any job ended so the views reload from the store.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

from dash import ALL, Input, Output, State, ctx, html, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.ids import Ids
from app.jobs import JobFailed, JobRefused, JobTaken, run_job
from app.services import DEFAULT_THRESHOLD_MODE, SIMULATED, THRESHOLD_MODES, check_params, values_of
from app.views import context_for, result
from app.views.panel import panel_check

__all__ = ["layout", "first_use_banner", "request_job", "job_body", "job_error", "cancel_job", "watch_jobs", "run_bar",
           "progress_text", "register"]


def layout() -> html.Div:
    return html.Div(className="run-bar", children=[
        html.Div(className="run-buttons", children=[
            html.Button("Run closed loop", id=Ids.RUN, n_clicks=0, className="primary",
                        title="simulate the case set with TLAC and these parameters (missing cases only)"),
            html.Button("Cancel", id=Ids.CANCEL, n_clicks=0, disabled=True, className="secondary"),
            html.Div(className="progress-wrap", children=[
                html.Progress(id=Ids.PROGRESS, value="0", max="1", **{"aria-label": "job progress"}),
                html.Span(id=Ids.PROGRESS_LABEL, className="progress-label")]),
            html.Div(id=Ids.INVALID_SUMMARY, className="invalid-summary", role="alert"),  # panel.validate_panel
        ]),
        result.layout(),
        html.Div(id=Ids.CLOSED_LOOP_STATUS, className="closed-loop-status"),
        html.Div(id=Ids.RUN_MESSAGE, className="run-message", role="alert"),
        html.Div(id=Ids.JOB_OUTCOME, className="job-outcome", role="alert"),
        html.Div(id=Ids.JOB_WATCH, className="job-watch", role="status"),
        html.Div(id=Ids.JOB_END, className="job-end", role="status"),
    ])


def first_use_banner(baseline_state: Mapping | None):
    """The first-use notice while the baseline runs are missing (nothing once they are there)."""
    b = baseline_state or {}
    if b.get("ready"):
        return None
    return html.Div(className="first-use-box", children=[
        html.Strong("First use: "),
        f"{b.get('missing', '?')} of {b.get('total', '?')} baseline runs of the case set are not in the store yet. "
        "They are being built as a background job (progress bar above); the views open when they are done. "
        "`tlac simulate --set …` builds them from the command line too."])


def _progress_text(rec: Mapping) -> str:
    total = rec.get("total") or 0
    return f"{rec.get('done', 0):.1f}/{total} cases" if total else "starting"


# ----------------------------------------------------------------------------- callback bodies
def request_job(actx, trigger: str | None, values: Sequence, id_list: Sequence[Mapping], cutoff_mode: str | None,
                baseline_state: Mapping | None, current: Mapping | None = None, thresholds: str | None = None) -> list:
    """[job-request (or no update), run message] for a Run click or a page without baseline runs
    (``current``: the job this page started last)."""
    records, svc = actx.records, actx.svc
    ready = bool((baseline_state or {}).get("ready"))
    if trigger != Ids.RUN:  # page load / baseline state changed: the first-use build
        if ready:
            raise PreventUpdate
        building = [r for r in records.active() if r.get("kind") == "baseline"]
        if building and any(r.get("id") == (current or {}).get("job") for r in building):
            raise PreventUpdate  # this page's own build is running
        if building:
            return [no_update, f"First use: the baseline runs are being built by another page "
                               f"({_progress_text(building[0])}); this page opens the views when they are done."]
        if not svc.writable:
            return [no_update, html.Span(f"The baseline runs are missing and the store at {svc.store_root} is "
                                         "read-only: run `tlac simulate` with a writable --cache-dir.",
                                         className="error")]
        try:
            rec = records.create("baseline")
        except JobRefused as err:
            return [no_update, str(err)]
        missing, total = svc.baseline_status()
        n_thr = svc.threshold_missing()
        return [{"job": rec["id"], "app": actx.uid, "kind": "baseline"},
                f"First use: building the {missing} missing baseline runs of {total}: {missing - n_thr} of the case "
                f"set (the same as `tlac simulate --set {svc.case_set_name}`) and {n_thr} of its held-out threshold "
                "set (the default thresholds are fitted on them); the views open when they are done."]
    if not ready:
        return [no_update, "Not started: the baseline runs are still being built."]
    check = panel_check(values, id_list, cutoff_mode)
    if not check.ok:
        return [no_update, html.Span("Not started: invalid parameters — " + "; ".join(check.errors.values()),
                                     className="error")]
    mode = thresholds if thresholds in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE
    missing, total = svc.closed_loop_status(check.params, mode)
    if missing == 0:
        return [no_update, f"Nothing to run: all {total} closed-loop cases of these parameters are already in the "
                           "store (shown in the views)."]
    if not svc.writable:
        return [no_update, html.Span(f"Not started: the store at {svc.store_root} is read-only.", className="error")]
    try:
        rec = records.create("closed_loop", {"values": values_of(check.params), "thresholds": mode})
    except JobRefused as err:
        return [no_update, html.Span(str(err), className="error")]
    return [{"job": rec["id"], "app": actx.uid, "kind": "closed_loop"},
            f"Started: {missing} of {total} closed-loop cases to simulate (the rest are in the store)."]


def job_body(actx, set_progress, request: Mapping) -> list:
    """The background job: [job-result, outcome line]. Runs in the worker process."""
    job_id = request.get("job")
    if not job_id:  # the session store's first (empty) value
        raise PreventUpdate
    rec = actx.records.read(job_id)
    if rec is None:
        raise JobFailed("the job has no record (the server's job directory was reset)")
    if rec.get("state") != "queued":  # a reloaded page's restored request: its job runs or ran already
        raise PreventUpdate
    workers = actx.settings.job_workers
    if rec.get("kind") == "baseline":
        def work(progress):
            return actx.svc.build_baseline(progress, workers=workers)
    else:
        check = check_params((rec.get("payload") or {}).get("values") or {})
        if not check.ok:
            actx.records.finish(job_id, "failed", "invalid parameters")
            raise JobFailed("invalid parameters: " + "; ".join(check.errors.values()))
        params = check.params
        mode = (rec.get("payload") or {}).get("thresholds") or DEFAULT_THRESHOLD_MODE

        def work(progress):  # the result strip's report follows from the server (result_report)
            return actx.svc.run_closed_loop(params, progress, workers=workers, mode=mode)
    t0 = time.time()
    try:
        result = run_job(actx.records, job_id, work, set_progress)
    except JobTaken:  # started by an earlier call of the same request (a reload raced the start)
        raise PreventUpdate from None
    if result["state"] == "cancelled":
        return [result, "Cancelled: cases finished before the cancel are kept in the store."]
    what = "Baseline runs built" if rec.get("kind") == "baseline" else "Closed loop done"
    return [result, html.Span(f"{what}: {result.get('computed', 0)} case(s) simulated, "
                              f"{result.get('from_store', 0)} from the store, in {time.time() - t0:.0f} s.",
                              className="status-ok")]


def job_error(err: Exception) -> list:
    """on_error of the background callback (runs in the server process)."""
    text = str(err).split("\n", 1)[0].removeprefix("An error occurred inside a background callback: ")
    return [no_update, html.Span(f"Job failed: {text} (the app stays usable; details in the server log).",
                                 className="error")]


def cancel_job(actx, request: Mapping | None) -> dict:
    """Cancel pressed: flag the record (Dash kills the worker, which the watch then reads as a
    cancel, not a failure)."""
    if not request or not request.get("job"):
        raise PreventUpdate
    rec = actx.records.request_cancel(request["job"])
    return {"job": request["job"], "state": (rec or {}).get("state"), "t": time.time()}


def watch_jobs(actx, request: Mapping | None, baseline_state: Mapping | None, version) -> list:
    """[watch line, baseline-state (or no update), store-version (or no update)]."""
    records, svc = actx.records, actx.svc
    lines = []
    own = records.check(request["job"]) if request and request.get("job") else None
    if own is not None:
        state = own.get("state")
        if state in ("failed", "timeout"):
            lines.append(html.Div(f"Job {state}: {own.get('message')}", className="error"))
        elif state == "running":
            lines.append(html.Div(f"Running: {_progress_text(own)}, {time.time() - own.get('started', time.time()):.0f}"
                                  " s", className="status-muted"))
        elif state == "cancelled":
            lines.append(html.Div("Cancelled.", className="status-muted"))
    for r in records.active():
        if own is None or r.get("id") != own.get("id"):
            what = "building the baseline runs" if r.get("kind") == "baseline" else "a closed-loop run"
            lines.append(html.Div(f"Another page is {what} ({_progress_text(r)}).", className="status-muted"))
    baseline_out = no_update
    if not (baseline_state or {}).get("ready"):
        missing, total = svc.baseline_status()
        if missing == 0:
            baseline_out = {"ready": True, "missing": 0, "total": total}
        elif (baseline_state or {}).get("missing") != missing:
            baseline_out = {"ready": False, "missing": missing, "total": total}
    current = records.store_version()
    version_out = current if current != version else no_update
    return [lines, baseline_out, version_out]


def _duration(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


def progress_text(rec: Mapping, case_duration: float | None, now: float | None = None) -> str:
    """The run bar's line for a running job: cases done, turbine time simulated, elapsed time and
    the ETA (from the rate since the job's first report; none before a tenth of a case)."""
    now = time.time() if now is None else now
    done, total = float(rec.get("done") or 0.0), int(rec.get("total") or 0)
    if not total:
        return "starting (the worker processes load the model)"
    parts = [f"{done:.1f} / {total} cases"]
    if case_duration:
        parts.append(f"{done * case_duration:,.0f} s simulated")
    parts.append(f"{_duration(now - float(rec.get('started') or now))} elapsed")
    t0, d0 = (rec.get("first_progress") or [None, None])[:2]
    if t0 is not None and done - d0 >= 0.1 and done < total:
        parts.append(f"ETA {_duration((total - done) * (now - t0) / (done - d0))}")
    return " · ".join(parts)


def run_bar(actx, request: Mapping | None, result: Mapping | None, data_set: str | None = None) -> list:
    """[progress value, progress max, progress label, Run disabled, Cancel disabled, end line] of
    the job this page started (``request``, kept in the tab's session storage, so a reloaded
    page shows it too and can cancel it); the end line announces a job whose result did not
    reach this page (it was reloaded while the job ran). Run stays off while ``data_set`` (the
    Set-to-view chooser) is an imported set: those are read-only."""
    bar = _run_bar(actx, request, result)
    if data_set not in (None, SIMULATED):
        bar[3] = True
    return bar


def _run_bar(actx, request: Mapping | None, result: Mapping | None) -> list:
    rec = actx.records.check(request["job"]) if request and request.get("job") else None
    if rec is None:
        return ["0", "1", "", False, True, ""]
    state, total = rec.get("state"), max(int(rec.get("total") or 0), 1)
    if state in ("queued", "running"):
        durations = {c.duration for c in actx.svc.cases} if rec.get("kind") == "closed_loop" else set()
        text = progress_text(rec, durations.pop() if len(durations) == 1 else None)
        return [f"{float(rec.get('done') or 0.0):.2f}", str(total), text, True, False, ""]
    end = ""
    if (result or {}).get("job") != rec.get("id"):
        what = "Baseline runs built" if rec.get("kind") == "baseline" else "Closed loop done"
        took = _duration(float(rec.get("finished") or 0) - float(rec.get("started") or rec.get("finished") or 0))
        res = rec.get("result") or {}
        end = {"done": html.Span(f"{what} (the job this page started): {res.get('computed', 0)} case(s) simulated, "
                                 f"{res.get('from_store', 0)} from the store, in {took}.", className="status-ok"),
               "cancelled": html.Span("The job this page started was cancelled; finished cases are kept.",
                                      className="status-muted")}.get(state, "")
    value = f"{float(rec.get('done') or 0.0):.2f}"
    return [value, str(total), f"{state}: {float(rec.get('done') or 0.0):.1f} / {total} cases", False, True, end]


def _job_entry(request):
    """Module-level background function: finds its app by the uid in the request (so that
    equal functions of several apps in one process never cross). Progress goes to the job
    record only (drawn by run_bar)."""
    return job_body(context_for((request or {}).get("app")), None, request or {})


# ----------------------------------------------------------------------------- wiring
def register(app, actx) -> None:
    @app.callback(Output(Ids.JOB_REQUEST, "data"), Output(Ids.RUN_MESSAGE, "children"),
                  Input(Ids.RUN, "n_clicks"), Input(Ids.BASELINE, "data"),
                  State({"type": ids.PARAM, "name": ALL}, "value"), State({"type": ids.PARAM, "name": ALL}, "id"),
                  State(Ids.CUTOFF_MODE, "value"), State(Ids.JOB_REQUEST, "data"), State(Ids.THRESHOLD_MODE, "value"))
    def _request(_n, baseline_state, values, id_list, cutoff_mode, current, thresholds):
        return request_job(actx, ctx.triggered_id, values, id_list, cutoff_mode, baseline_state, current, thresholds)

    @app.callback(Output(Ids.PROGRESS, "value"), Output(Ids.PROGRESS, "max"), Output(Ids.PROGRESS_LABEL, "children"),
                  Output(Ids.RUN, "disabled"), Output(Ids.CANCEL, "disabled"), Output(Ids.JOB_END, "children"),
                  Input(Ids.JOB_POLL, "n_intervals"), Input(Ids.JOB_REQUEST, "data"), Input(Ids.DATA_SET, "value"),
                  State(Ids.JOB_RESULT, "data"))
    def _run_bar_callback(_n, request, data_set, result):
        return run_bar(actx, request, result, data_set)

    app.callback(
        Output(Ids.JOB_RESULT, "data"), Output(Ids.JOB_OUTCOME, "children"),
        Input(Ids.JOB_REQUEST, "data"),
        # the run bar (progress, Run/Cancel enabled) is drawn by _run_bar from the job record,
        # the same for this page and for a reloaded one
        background=True, interval=500, prevent_initial_call=True,
        cancel=[Input(Ids.CANCEL, "n_clicks")],
        on_error=job_error,
    )(_job_entry)

    # a job ended (this page's or any other's): "Started …" or "already running" no longer holds
    @app.callback(Output(Ids.RUN_MESSAGE, "children", allow_duplicate=True), Input(Ids.JOB_RESULT, "data"),
                  Input(Ids.STORE_VERSION, "data"), prevent_initial_call=True)
    def _clear_run_message(_result, _version):
        return ""

    @app.callback(Output(Ids.FIRST_USE, "children"), Input(Ids.BASELINE, "data"), prevent_initial_call=True)
    def _banner(baseline_state):
        return first_use_banner(baseline_state)

    @app.callback(Output(Ids.CANCEL_ACK, "data"), Input(Ids.CANCEL, "n_clicks"), State(Ids.JOB_REQUEST, "data"),
                  prevent_initial_call=True)
    def _cancel(_n, request):
        return cancel_job(actx, request)

    @app.callback(Output(Ids.JOB_WATCH, "children"), Output(Ids.BASELINE, "data"), Output(Ids.STORE_VERSION, "data"),
                  Input(Ids.JOB_POLL, "n_intervals"), State(Ids.JOB_REQUEST, "data"), State(Ids.BASELINE, "data"),
                  State(Ids.STORE_VERSION, "data"),
                  prevent_initial_call=True)  # the page starts with both (app.layout); the first poll is after 1 s
    def _watch(_n, request, baseline_state, version):
        return watch_jobs(actx, request, baseline_state, version)
