"""The run bar of the page's own job (app.views.run.run_bar), drawn from the job record so that a
reloaded page shows, cancels and announces the job it started; the progress line's ETA; and the
cancel of a job that is between progress reports."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest

from app.jobs import JobRecords, run_job
from app.views import run


@pytest.fixture
def actx(tmp_path):
    cases = [SimpleNamespace(duration=200.0)] * 8
    return SimpleNamespace(records=JobRecords(tmp_path / "status", timeout_s=600), svc=SimpleNamespace(cases=cases))


def test_the_progress_line_counts_cases_turbine_time_and_the_eta():
    now = 1000.0
    rec = {"done": 3.0, "total": 8, "started": now - 20.0, "first_progress": [now - 10.0, 1.0]}
    text = run.progress_text(rec, 200.0, now)
    # 2 cases in the 10 s since the first report: 5 cases left take 25 s; 3 cases of 200 s = 600 s
    assert text == "3.0 / 8 cases · 600 s simulated · 20 s elapsed · ETA 25 s"
    early = run.progress_text({**rec, "done": 1.05}, None, now)
    assert "ETA" not in early and "simulated" not in early  # no rate yet, no duration known
    assert run.progress_text({"total": 0}, 200.0, now).startswith("starting")


def test_a_reloaded_page_shows_its_running_job_and_can_cancel_it(actx):
    rec = actx.records.create("closed_loop")
    request = {"job": rec["id"], "kind": "closed_loop"}
    actx.records.start(rec["id"])  # (this process stands for the worker)
    actx.records.update(rec["id"], done=2.5, total=8)
    value, top, label, run_disabled, cancel_disabled, end = run.run_bar(actx, request, None)
    assert (value, top) == ("2.50", "8") and "2.5 / 8 cases" in label and "500 s simulated" in label
    assert run_disabled and not cancel_disabled and end == ""
    run.cancel_job(actx, request)  # what the reloaded page's Cancel does
    assert actx.records.read(rec["id"])["cancel_requested"]


def test_the_end_of_a_job_is_announced_once_its_result_did_not_reach_the_page(actx):
    rec = actx.records.create("closed_loop")
    request = {"job": rec["id"], "kind": "closed_loop"}
    actx.records.start(rec["id"])
    actx.records.finish(rec["id"], "done", "", result={"computed": 8, "from_store": 0}, done=8.0, total=8)
    *_, run_disabled, cancel_disabled, end = run.run_bar(actx, request, None)  # reloaded while it ran
    assert not run_disabled and cancel_disabled
    assert "Closed loop done (the job this page started): 8 case(s) simulated" in str(end.children)
    *_, end = run.run_bar(actx, request, {"job": rec["id"], "state": "done"})  # the page got the result itself
    assert end == ""
    assert run.run_bar(actx, None, None) == ["0", "1", "", False, True, ""]


def test_a_cancel_stops_a_job_between_progress_reports(tmp_path):
    """A page reloaded mid-run cancels through the record only; a job busy between reports
    (preparing the supervisor, workers starting) stops within about a heartbeat."""
    records = JobRecords(tmp_path / "status", timeout_s=600)
    rec = records.create("closed_loop")

    def work(progress):
        progress(0, 8)
        threading.Event().wait(10)  # no progress report for 10 s
        return {"computed": 8}

    threading.Timer(0.5, records.request_cancel, args=(rec["id"],)).start()
    t0 = time.perf_counter()
    assert run_job(records, rec["id"], work)["state"] == "cancelled"
    assert time.perf_counter() - t0 < 4.0
    assert records.read(rec["id"])["state"] == "cancelled"
    time.sleep(1.5)  # no late alarm after the job ended


def test_a_restored_job_request_never_starts_its_job_twice(actx):
    """A reloaded page gets its job request back from session storage and Dash calls the
    background callback with it again: that call must not run the job a second time."""
    from dash.exceptions import PreventUpdate

    from app.jobs import JobTaken

    with pytest.raises(PreventUpdate):  # the session store's first, empty value
        run.job_body(actx, None, {})
    rec = actx.records.create("closed_loop")
    actx.records.start(rec["id"])
    with pytest.raises(JobTaken):
        actx.records.start(rec["id"])
    with pytest.raises(PreventUpdate):
        run.job_body(actx, None, {"job": rec["id"], "kind": "closed_loop"})
    actx.records.finish(rec["id"], "done", "", result={"computed": 8})
    with pytest.raises(PreventUpdate):
        run.job_body(actx, None, {"job": rec["id"], "kind": "closed_loop"})
    assert actx.records.read(rec["id"])["state"] == "done"


def test_a_forked_job_does_not_inherit_a_held_record_lock(tmp_path):
    """A job process is forked from the server while a page's poll may hold the records' lock:
    the child must still be able to start its job (else it stays queued for ever)."""
    import multiprocessing

    records = JobRecords(tmp_path / "status")
    rec = records.create("closed_loop")
    with records._locked():  # a server thread inside check() at the moment of the fork
        proc = multiprocessing.get_context("fork").Process(target=records.start, args=(rec["id"],))
        proc.start()
    proc.join(10)
    alive = proc.is_alive()
    if alive:
        proc.kill()
    assert not alive and records.read(rec["id"])["state"] == "running"


def test_run_stays_off_while_an_imported_set_is_viewed(tmp_path):
    """The run bar owns Run's enabled state once a second: it must not turn Run back on while
    the Set-to-view chooser shows an imported (read-only) set."""
    from types import SimpleNamespace

    from app.services import SIMULATED
    from app.views.run import run_bar

    actx = SimpleNamespace(records=None, svc=None)
    assert run_bar(actx, None, None, SIMULATED)[3] is False
    assert run_bar(actx, None, None, None)[3] is False
    assert run_bar(actx, None, None, "imported-set-id")[3] is True
