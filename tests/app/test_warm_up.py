"""The server's warm-up thread yields to a job: the job's pool uses every core, and the warm-up
computing beside it made a dashboard Run take twice as long as ``tlac simulate`` (34.6 s against
17.6 s for the reference set; 20.2 s against 20.4 s without the warm-up)."""

import threading
import time

import app.views as views


class _Services:
    """Records the warm-up's steps (no data behind them)."""

    def __init__(self):
        self.done: list[str] = []

    def warm_up(self, stage):
        self.done.append(stage)


def _quick(monkeypatch, after_job_s: float) -> _Services:
    monkeypatch.setattr(views, "BUSY_POLL_S", 0.01)
    monkeypatch.setattr(views, "REST_DELAY_S", 0.0)
    monkeypatch.setattr(views, "AFTER_JOB_S", after_job_s)
    monkeypatch.setattr(views, "prebuild_first_view", lambda svc, stages: None)
    return _Services()


def test_the_warm_up_waits_while_a_job_runs_and_goes_on_after_it(monkeypatch):
    svc = _quick(monkeypatch, 0.0)
    done = svc.done
    job = threading.Event()
    job.set()  # a job runs from the start
    second = threading.Event()  # and another one starts after the first tab's results

    def busy():
        return job.is_set() or (len(done) == 2 and second.is_set())

    second.set()
    thread = views.start_warm_up(svc, busy=busy)
    time.sleep(0.3)
    assert done == []  # nothing computed beside the job
    job.clear()
    time.sleep(0.3)
    assert done == ["preview", "estimation"]  # waits again, between two steps
    second.clear()
    thread.join(5)
    assert done == ["preview", "estimation", "separation", "exceedance"]


def test_the_warm_up_leaves_the_time_after_a_job_to_the_page(monkeypatch):
    svc = _quick(monkeypatch, 0.4)
    done = svc.done
    job = threading.Event()
    job.set()
    thread = views.start_warm_up(svc, busy=job.is_set)
    time.sleep(0.1)
    job.clear()
    time.sleep(0.2)
    assert done == []  # the job ended, and the page's refresh after it goes first
    job.set()  # another job starts meanwhile: the warm-up waits for it too
    time.sleep(0.4)
    assert done == []
    job.clear()
    thread.join(5)
    assert done == ["preview", "estimation", "separation", "exceedance"]


def test_the_warm_up_builds_the_figures_the_first_page_asks_for(env, monkeypatch):
    """The estimation tab's figures are built for the case the pickers default to (the top case by
    derated time, not case 0), so the page's first default-case and estimation callbacks find
    them built."""
    from app.services import Services
    from app.services.case_ranking import top_case
    from app.services.params import check_params, default_values
    from app.views import case_picker, estimation
    from app.views.panel import params_store

    svc = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=0)
    views.prebuild_first_view(svc)
    params = check_params(default_values()).params
    top = top_case(svc, params)
    assert top != 0  # else this test could not tell the cases apart
    built = []
    original = estimation.estimation_timeseries
    monkeypatch.setattr(estimation, "estimation_timeseries", lambda runs, case: built.append(case) or original(
        runs, case))
    data = params_store(params)  # what the preview callback writes on the page's first call
    _, est, _ = case_picker.default_cases(svc, data, {"ready": True}, 0, 0, None)
    assert est == top
    out = estimation.update(svc, "estimation", {"ready": True}, data, est)
    assert built == []  # served from what the warm-up built
    assert out[0] is not None
    estimation.update(svc, "estimation", {"ready": True}, data, 0)
    assert built == [0]  # another case is built on demand (the check above can fail)
