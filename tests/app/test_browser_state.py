"""Browser tests of the state that survives: the panel in the URL (a reload and a shared link
restore it; a bad value from the link is refused by name and replaced by its default), a page
reloaded mid-run reattaches to its job and can cancel it, a second tab's Run is refused with a
message that clears when the first job ends, and the run bar's progress moves at least every 2 s;
Cancel stops a run and the app stays usable; a killed worker shows as failed."""

from __future__ import annotations

import os
import signal
import time
from types import SimpleNamespace

import pytest
from playwright.sync_api import Page, expect

from app import ids
from tests.app.test_browser import (  # noqa: F401
    _open,
    _param,
    _q_key_moves_the_replay,
    _records,
    _set,
    _start_run,
    _wait_done,
    errors,
)

pytestmark = pytest.mark.browser

Ids = ids.Ids


def _progress(page: Page) -> float:
    return float(page.locator(f"#{Ids.PROGRESS}").get_attribute("value") or 0.0)


def test_the_url_holds_the_panel_and_a_link_restores_it(page: Page, live_app, errors, browser):  # noqa: F811
    _open(page, live_app.url)
    _set(page, "p_lim", 0.7)
    page.wait_for_function("() => window.location.search.includes('p_lim=0.7')", timeout=60_000)
    page.reload()
    _open(page, page.url)
    expect(page.locator(_param("p_lim"))).to_have_value("0.7", timeout=60_000)
    assert "p_lim=0.7" in page.url  # the default set did not overwrite the link
    other = browser.new_context(viewport={"width": 1500, "height": 1000})
    try:
        second = other.new_page()
        _open(second, live_app.url + "?p_lim=0.65&quantile=1.5&u_lb=%2Fetc%2Fpasswd&thresholds=in-sample")
        expect(second.locator(_param("p_lim"))).to_have_value("0.65", timeout=60_000)
        msg = second.locator(f"#{Ids.URL_MESSAGE}")
        expect(msg).to_contain_text("quantile: 1.5 is not accepted; allowed: a number >= 0.5 and <= 0.999")
        expect(msg).to_contain_text("u_lb: '/etc/passwd' is not accepted")
        expect(second.locator(f"#{Ids.Q_READOUT}")).to_have_text("q = 0.800")  # the default
        expect(second.locator(f"#{Ids.THRESHOLD_MODE} input[value='in-sample']")).to_be_checked()
        # the refused values are not kept in the address: it now names the set the panel shows
        second.wait_for_function("() => window.location.search.includes('quantile=0.8&')", timeout=60_000)
    finally:
        other.close()


def test_a_page_reloaded_mid_run_reattaches_and_can_cancel(page: Page, long_app, errors, browser):  # noqa: F811
    live_app = long_app  # (a job of the small set's 200 s cases ends before the reloaded page is drawn)
    _open(page, live_app.url)
    _set(page, "p_lim", 0.62)
    expect(page.locator(f"#{Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    _start_run(page)
    page.wait_for_function("() => Number(document.getElementById('progress').value) > 0", timeout=60_000)
    page.reload()
    expect(page.locator(_param("p_lim"))).to_have_value("0.62", timeout=60_000)
    expect(page.locator(f"#{Ids.CANCEL}")).to_be_enabled(timeout=10_000)  # its own job, after the reload
    expect(page.locator(f"#{Ids.RUN}")).to_be_disabled()
    expect(page.locator(f"#{Ids.PROGRESS_LABEL}")).to_contain_text("cases")
    expect(page.locator(f"#{Ids.JOB_WATCH}")).not_to_contain_text("Another page")
    expect(page.locator(f"#{Ids.JOB_OUTCOME}")).not_to_contain_text("failed")  # the restored request ran nothing
    page.click(f"#{Ids.CANCEL}")
    expect(page.locator(f"#{Ids.JOB_END}")).to_contain_text("cancelled", timeout=60_000)
    expect(page.locator(f"#{Ids.RUN}")).to_be_enabled(timeout=10_000)
    states = [r["state"] for r in _records(live_app.cache) if r["payload"].get("values", {}).get("p_lim") == 0.62]
    assert states == ["cancelled"]


def test_a_second_tab_run_is_refused_and_the_message_clears_when_the_first_ends(page: Page, live_app, errors,  # noqa: F811
                                                                                 browser):
    _open(page, live_app.url)
    _set(page, "p_lim", 0.63)
    expect(page.locator(f"#{Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    other = browser.new_context(viewport={"width": 1500, "height": 1000})
    try:
        second = other.new_page()
        _open(second, live_app.url)
        _set(second, "p_lim", 0.64)
        expect(second.locator(f"#{Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
        _start_run(page)
        second.click(f"#{Ids.RUN}")
        expect(second.locator(f"#{Ids.RUN_MESSAGE}")).to_contain_text("already running")
        _wait_done(page)
        expect(second.locator(f"#{Ids.RUN_MESSAGE}")).to_have_text("", timeout=5_000)
        expect(second.locator(f"#{Ids.RUN}")).to_be_enabled()
    finally:
        other.close()


@pytest.fixture(scope="module")
def long_app(tmp_path_factory):
    """``tlac app`` on the small set with a third seed, at 3600 s per case (the longest a case may
    be), with one job worker: a job of about 10 s on the slower machine, 5-6 s on the usual one.
    The small set's 200 s cases run in well under a second, too short to watch or to reload a
    page in; at 1200 s and two seeds the job took 4 s once the plant integrated with Heun's second
    order, and a reloaded page found it finished."""
    import dataclasses

    from tests.app.conftest import SMALL_SET, SMALL_THRESHOLD_SET, start_app, stop_app, threshold_file_of
    from tlac_core.schema import dump_toml
    from tlac_core.simulation.setup import default_setup
    from tlac_core.store import Store
    from tlac_core.workflow.runs import ensure_runs

    root = tmp_path_factory.mktemp("tlac-long")
    cache, set_file = root / "cache", root / "long.toml"
    sets = [dataclasses.replace(SMALL_SET, name="small-long", duration=3600.0, seeds=(1, 2, 3)),
            dataclasses.replace(SMALL_THRESHOLD_SET, name="small-threshold-long", duration=3600.0)]
    set_file.write_text(dump_toml(sets[0]), encoding="utf-8")
    threshold_file_of(set_file).write_text(dump_toml(sets[1]), encoding="utf-8")
    for cs in sets:
        ensure_runs(Store(cache), default_setup(), cs.cases(), cache_dir=cache)
    proc, url = start_app(cache, set_file, root / "server.log", "--job-workers", "1")
    try:
        yield SimpleNamespace(url=url, cache=cache)
    finally:
        stop_app(proc)


def test_the_run_bar_progress_moves_at_least_every_2_s(page: Page, long_app, errors, browser):  # noqa: F811
    live_app = long_app
    _open(page, live_app.url)
    _set(page, "p_lim", 0.66)
    expect(page.locator(f"#{Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    _start_run(page)
    page.wait_for_function("() => Number(document.getElementById('progress').value) > 0", timeout=60_000)
    total = float(page.locator(f"#{Ids.PROGRESS}").get_attribute("max"))
    seen, labels = [(time.monotonic(), _progress(page))], set()
    while seen[-1][1] < total and time.monotonic() - seen[0][0] < 120:
        time.sleep(0.2)
        value = _progress(page)
        labels.add(page.locator(f"#{Ids.PROGRESS_LABEL}").inner_text())
        if value != seen[-1][1]:
            seen.append((time.monotonic(), value))
    assert seen[-1][1] == total, seen
    gaps = [b[0] - a[0] for a, b in zip(seen, seen[1:], strict=False)]
    assert len(seen) >= 4 and max(gaps) <= 2.0, f"progress changes at {seen}"
    assert any("ETA" in t and "s simulated" in t for t in labels), labels
    _wait_done(page)


def test_cancel_stops_a_run_and_the_app_stays_usable(page: Page, long_app, errors):  # noqa: F811
    live_app = long_app  # (a job of the small set ended before the Cancel click landed)
    _open(page, live_app.url)
    _set(page, "p_lim", 0.6)
    expect(page.locator(f"#{Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    _start_run(page)
    page.wait_for_function("() => Number(document.getElementById('progress').value) > 0", timeout=60_000)
    page.click(f"#{Ids.CANCEL}")
    expect(page.locator(f"#{Ids.RUN}")).to_be_enabled(timeout=15_000)
    expect(page.locator(f"#{Ids.JOB_WATCH}")).to_contain_text("Cancelled", timeout=10_000)
    time.sleep(2.5)  # longer than the watch's grace for a dead worker: it stays a cancel
    expect(page.locator(f"#{Ids.JOB_WATCH}")).not_to_contain_text("failed")
    states = [r["state"] for r in _records(live_app.cache) if r["payload"].get("values", {}).get("p_lim") == 0.6]
    assert states == ["cancelled"]
    _q_key_moves_the_replay(page, "Home")


def test_a_killed_worker_shows_as_failed(page: Page, long_app, errors):  # noqa: F811
    live_app = long_app
    _open(page, live_app.url)
    _set(page, "p_lim", 0.55)
    expect(page.locator(f"#{Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    _start_run(page)
    deadline = time.time() + 30
    while True:
        running = [r for r in _records(live_app.cache) if r["state"] == "running" and r.get("pid")]
        if running:
            break
        assert time.time() < deadline, "the job never started"
        time.sleep(0.1)
    os.kill(running[0]["pid"], signal.SIGKILL)  # what the OOM killer would do
    expect(page.locator(f"#{Ids.JOB_WATCH}")).to_contain_text(
        "Job failed: the worker process ended without a result", timeout=15_000)
    expect(page.locator(f"#{Ids.RUN}")).to_be_enabled(timeout=10_000)
