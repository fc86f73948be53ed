"""The server's warm-up thread yields to a job: the job's pool uses every core, and the warm-up
computing beside it made a dashboard Run take twice as long as ``tlac simulate`` (34.6 s against
17.6 s for the reference set; 20.2 s against 20.4 s without the warm-up)."""

import threading
import time

import app.views as views


def test_the_warm_up_waits_while_a_job_runs_and_goes_on_after_it(monkeypatch):
    monkeypatch.setattr(views, "BUSY_POLL_S", 0.01)
    monkeypatch.setattr(views, "REST_DELAY_S", 0.0)
    monkeypatch.setattr(views, "prebuild_first_view", lambda svc, stages: None)
    done: list[str] = []

    class Services:
        def warm_up(self, stage):
            done.append(stage)

    job = threading.Event()
    job.set()  # a job runs from the start
    second = threading.Event()  # and another one starts after the first tab's results

    def busy():
        return job.is_set() or (len(done) == 2 and second.is_set())

    second.set()
    thread = views.start_warm_up(Services(), busy=busy)
    time.sleep(0.3)
    assert done == []  # nothing computed beside the job
    job.clear()
    time.sleep(0.3)
    assert done == ["preview", "estimation"]  # waits again, between two steps
    second.clear()
    thread.join(5)
    assert done == ["preview", "estimation", "separation", "exceedance"]
