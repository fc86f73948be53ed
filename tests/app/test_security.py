"""Serving safety of the dashboard against a hostile client (Flask test client, no browser)."""

import json
import subprocess
import sys
import time

import psutil
import pytest

from app.main import create_app
from app.settings import AppSettings


@pytest.fixture(scope="module")
def client(env):
    app = create_app(AppSettings(cache_dir=env.cache, case_set=str(env.set_file),
                                 threshold_set=str(env.thr_file), warm_up=False))
    return app.server.test_client()


def _background_request():
    """The body of a poll of the run job's background callback."""
    return {"output": "..job-result.data...job-outcome.children..",
            "outputs": [{"id": "job-result", "property": "data"}, {"id": "job-outcome", "property": "children"}],
            "inputs": [{"id": "job-request", "property": "data", "value": {"forged": True}}],
            "changedPropIds": ["job-request.data"], "state": []}


@pytest.mark.parametrize("forge", ["{pid}", "{pid}~" + "0" * 64, "{pid}~deadbeef"])
def test_forged_job_and_cancel_handles_cannot_kill_a_process(client, forge):
    """Dash 4.5 signs background-callback handles: a client that sends the PID of a process of
    the server's user as oldJob / cancelJob / job must not get it killed."""
    victim = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        handle = forge.format(pid=victim.pid)
        for query in (f"oldJob={handle}", f"cancelJob={handle}", f"job={handle}&cacheKey=forged~00",
                      f"oldJob={handle}&cancelJob={handle}&job={handle}&cacheKey=forged"):
            r = client.post(f"/_dash-update-component?{query}", data=json.dumps(_background_request()),
                            content_type="application/json")
            assert r.status_code < 500 or "Traceback" not in r.get_data(as_text=True)
        time.sleep(0.5)
        assert psutil.pid_exists(victim.pid) and victim.poll() is None
    finally:
        victim.kill()
        victim.wait()


def test_a_forged_cache_key_reads_nothing(client):
    r = client.post("/_dash-update-component?cacheKey=0123456789abcdef&job=1", data=json.dumps(_background_request()),
                    content_type="application/json")
    body = r.get_data(as_text=True)
    assert "Traceback" not in body and "background_callback_error" not in body


def test_errors_do_not_leak_tracebacks(client):
    r = client.post("/_dash-update-component", data="{not json", content_type="application/json")
    body = r.get_data(as_text=True)
    assert r.status_code >= 400 and "Traceback" not in body and "Werkzeug" not in body


def test_no_path_from_the_client_is_served(client):
    for url in ("/assets/../pyproject.toml", "/assets/%2e%2e/pyproject.toml", "/_dash-component-suites/../../x",
                "/_dash-component-suites/dash/..%2f..%2fpyproject.toml"):
        r = client.get(url)
        body = r.get_data(as_text=True)
        assert r.status_code >= 400, url
        assert "[project]" not in body and "Traceback" not in body, url
