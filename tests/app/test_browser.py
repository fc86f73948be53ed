"""Headless Chromium against a live ``tlac app`` on the small case set (Playwright, Debian's
/usr/bin/chromium; skipped with a reason only when it is missing): every view renders without
console errors; q moves the thresholds and the replay; an invalid p_lim is refused next to the
control and starts nothing; CSV and PNG downloads; Run with progress to the TLAC curve on the
exceedance view; two browser contexts keep their own parameters and results. (Cancel and a
killed worker need a job that runs for a while: tests/app/test_browser_state.py, on the long app.)"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect
from plotly.offline import get_plotlyjs_version

from app import ids
from app.figures.common import export_name
from app.main import PRELOADED_CHUNKS
from app.services import check_params, default_values, params_digest

pytestmark = pytest.mark.browser

#: records the type of every Blob the page turns into a download link (dcc.Download does)
BLOB_SPY = """
const orig = URL.createObjectURL.bind(URL);
window.__blobTypes = [];
URL.createObjectURL = (obj) => {
  if (obj && obj.type !== undefined) window.__blobTypes.push(obj.type);
  return orig(obj);
};
"""


def _param(name: str) -> str:
    return "[id='" + json.dumps(ids.param(name), sort_keys=True, separators=(",", ":")) + "']"


def _error(name: str) -> str:
    return "[id='" + json.dumps(ids.param_error(name), sort_keys=True, separators=(",", ":")) + "']"


def _data(page: Page, figure: str, js: str = "g.data"):
    return page.evaluate(f"() => {{ const g = document.querySelector('#{ids.graph(figure)} .js-plotly-plot'); "
                         f"return g && g.data ? {js} : null; }}")


#: captions of app.views.common.guarded's placeholders: the figure's build raised (or found no baseline)
ERROR_CAPTIONS = ("This figure failed", "Cannot show this figure", "The view opens when")
#: figures that have data only once closed-loop runs exist (before: a "press Run" placeholder)
NEEDS_RUN = frozenset({"load-change", "energy", "energy-wind", "tradeoff", "compare-runs", *ids.VIEWS["compare"]})
#: true when the figure has a trace with points (or a table with cells)
#: (arrays may arrive base64-encoded: {dtype, bdata})
_HAS_DATA = ("(g) => { const n = (v) => !!v && ((v.length > 0) "
             "|| (typeof v.bdata === 'string' && v.bdata.length > 0)); "
             "return g.data.some(t => ['x', 'y', 'values', 'z'].some(k => n(t[k])) "
             "|| (t.cells && t.cells.values && t.cells.values.length > 0 && n(t.cells.values[0]))); }")
#: true when the page's plotly.js knows every trace's type (an unregistered type, say one missing
#: from assets/vendor/plotly-tlac.min.js, is kept in _fullData as an invisible scatter, silently)
_TYPES_KNOWN = "(g) => g._fullData.every(f => f.type === (g.data[f.index].type || 'scatter'))"
#: the margins plotly.js's automargin widened beyond the figure's own (each widening draws the
#: figure a second time): {side: [given, drawn]} [px]
_PUSHED = ("(g) => { const m = g._fullLayout.margin, s = g._fullLayout._size, out = {}; "
           "for (const k of ['l', 'r', 't', 'b']) if (Math.round(s[k]) > m[k]) out[k] = [m[k], Math.round(s[k])]; "
           "return out; }")


def _wait_figure(page: Page, figure: str, timeout: float = 30_000, data: bool = True) -> None:
    """Wait until ``figure`` is drawn with its caption; fail on an error caption and (``data``)
    on a figure without data (a broken build turns into an empty figure with a caption)."""
    page.wait_for_function(
        f"() => {{ const g = document.querySelector('#{ids.graph(figure)} .js-plotly-plot'); "
        f"const c = document.getElementById('{ids.caption(figure)}'); "
        "return g && g.data && c && c.textContent.length > 0 && c.textContent !== 'computing…'; }", timeout=timeout)
    caption = page.locator(f"#{ids.caption(figure)}").text_content() or ""
    assert not caption.startswith(ERROR_CAPTIONS), f"{figure}: {caption}"
    if data:
        has = page.evaluate(f"() => ({_HAS_DATA})(document.querySelector('#{ids.graph(figure)} .js-plotly-plot'))")
        assert has, f"{figure} has no data: {caption}"
    known = page.evaluate(f"() => ({_TYPES_KNOWN})(document.querySelector('#{ids.graph(figure)} .js-plotly-plot'))")
    assert known, f"{figure} has a trace type the page's plotly.js does not know"
    # the top margin app.figures.theme.apply gives holds the title and the legend: plotly.js did not
    # widen it, which costs a second drawing of the figure (the sides hold the data's tick labels)
    pushed = page.evaluate(f"() => ({_PUSHED})(document.querySelector('#{ids.graph(figure)} .js-plotly-plot'))")
    assert "t" not in pushed, f"{figure}: plotly.js widened its top margin (given, drawn): {pushed['t']}"


@pytest.fixture
def errors(page: Page):
    """Console errors and uncaught exceptions of the page; every test ends with none."""
    found: list[str] = []
    page.on("console", lambda m: found.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: found.append(f"pageerror: {e}"))
    yield found
    assert found == []


def _open(page: Page, url: str) -> None:
    page.goto(url)
    _wait_figure(page, "replay-summary")


def _set(page: Page, name: str, value) -> None:
    box = page.locator(_param(name))
    box.fill(str(value))
    box.press("Enter")


def _records(cache: Path) -> list[dict]:
    out = []
    for p in (cache / "jobs" / "status").glob("*.json"):
        try:
            out.append(json.loads(p.read_text()))
        except (OSError, ValueError):
            pass
    return out


def _start_run(page: Page) -> None:
    page.click(f"#{ids.Ids.RUN}")
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_disabled(timeout=10_000)


def _wait_done(page: Page, timeout: float = 90_000) -> None:
    expect(page.locator(f"#{ids.Ids.JOB_OUTCOME}")).to_contain_text("Closed loop done", timeout=timeout)
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_enabled(timeout=10_000)


def _q_key_moves_the_replay(page: Page, key: str) -> None:
    """The app is still usable: the q slider's ``key`` changes the replay figure's numbers."""
    before = _data(page, "replay-summary", "Array.from(g.data[0].y)")
    thumb = page.locator(f"{_param('quantile')} [role=slider]")
    thumb.focus()
    thumb.press(key)
    page.wait_for_function(
        "(old) => { const g = document.querySelector('#fig-replay-summary .js-plotly-plot'); "
        "return JSON.stringify(Array.from(g.data[0].y)) !== JSON.stringify(old); }", arg=before)


def test_every_view_renders_without_console_errors(page: Page, live_app, errors):
    requested: list[str] = []
    page.on("request", lambda r: requested.append(r.url))
    t0 = time.time()
    _open(page, live_app.url)
    # the page's plotly.js is the app's partial bundle, of the version plotly writes figures for
    assert page.evaluate("window.Plotly.version") == get_plotlyjs_version()
    assert [u for u in requested if "plotly-tlac.min.js" in u]
    assert not [u for u in requested if "plotly.min.js" in u and "plotly-tlac" not in u]
    # Dash's @babel/polyfill is left out (app.main.TlacDash); the regenerator runtime its code
    # calls comes from assets/vendor/regenerator-runtime.js, and every view below renders with it
    assert not [u for u in requested if "/deps/polyfill@" in u]
    assert page.evaluate("[typeof regeneratorRuntime.mark, typeof window._babelPolyfill]") == ["function", "undefined"]
    assert time.time() - t0 < 30
    for view, figures in ids.VIEWS.items():
        page.click(f"#tab-{view}")
        for figure in figures:
            _wait_figure(page, figure, data=figure not in NEEDS_RUN)
    expect(page.locator("#kpi-derated-etm")).to_contain_text("%")
    expect(page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text("Closed loop")


def test_the_first_view_comes_with_the_page_and_hidden_tabs_wait_for_theirs(page: Page, live_app, errors):
    """No figure callback runs at load: the preview and the first tab's figures come with the
    page, and each hidden tab's callbacks run when it opens (each request at load costs the
    page's main thread and the server while the first view is drawn). The dcc chunks the page
    loads are the ones it preloads."""
    outputs: list[str] = []
    chunks: list[str] = []
    page.on("request", lambda r: outputs.append(json.loads(r.post_data)["output"])
            if "_dash-update-component" in r.url else None)
    page.on("request", lambda r: chunks.append(r.url.rsplit("/", 1)[-1]) if "/dcc/async-" in r.url else None)
    _open(page, live_app.url)
    for figure in ids.VIEWS[ids.FIRST_TAB]:
        _wait_figure(page, figure)
    page.wait_for_timeout(2000)  # the page's first callbacks, and its first job poll, are done by then
    asked = " ".join(outputs)
    assert outputs and not [f for f in ids.FIGURES if f"{ids.graph(f)}." in asked], asked
    assert ids.Ids.CASE_AUTO not in asked and f"{ids.Ids.KPI}." not in asked  # the page starts on them
    assert sorted(set(chunks)) == [f"async-{c}.js" for c in sorted(PRELOADED_CHUNKS)]
    page.click("#tab-separation")
    _wait_figure(page, "separation-scatter")
    assert f"{ids.graph('separation-scatter')}." in " ".join(outputs)


def test_moving_q_moves_the_threshold_curve_and_the_replay(page: Page, live_app, errors):
    _open(page, live_app.url)
    before = _data(page, "replay-summary", "g.data.map(t => Array.from(t.y))")
    kpi = page.locator("#kpi-derated-ntm").inner_text()
    thumb = page.locator(f"{_param('quantile')} [role=slider]")
    thumb.focus()
    thumb.press("End")  # q = 0.999
    page.wait_for_function(
        "(old) => { const g = document.querySelector('#fig-replay-summary .js-plotly-plot'); "
        "return g && g.data && JSON.stringify(Array.from(g.data[0].y)) !== JSON.stringify(old); }", arg=before[0])
    after = _data(page, "replay-summary", "g.data.map(t => Array.from(t.y))")
    assert all(b >= a for a, b in zip(before[0], after[0], strict=True))  # the mean threshold rose
    assert after[2] != before[2]  # the replayed derated time changed
    expect(page.locator("#kpi-derated-ntm")).not_to_have_text(kpi)
    page.click("#tab-separation")
    _wait_figure(page, "separation-scatter")
    names = _data(page, "separation-scatter", "g.data.map(t => t.name)")
    assert any("q = 0.999" in (n or "") for n in names)


def test_zooming_a_time_series_redraws_it_from_every_sample_in_view(page: Page, live_app, errors):
    """An x zoom asks the server for the samples in view and draws them (a y zoom asks nothing);
    a double-click's autorange brings the screen's reduction back."""
    asked: list[str] = []
    page.on("request", lambda r: asked.append(json.loads(r.post_data)["output"])
            if "_dash-update-component" in r.url else None)
    _open(page, live_app.url)
    _wait_figure(page, "estimation-timeseries")
    gd = f"document.querySelector('#{ids.graph('estimation-timeseries')} .js-plotly-plot')"
    drawn = f"() => {gd}._fullData.map(t => Array.from(t.x))"
    screen = page.evaluate(drawn)
    patched = f"{ids.graph('estimation-timeseries')}.figure"
    page.evaluate(f"() => Plotly.relayout({gd}, {{'yaxis.range': [0, 30]}})")
    page.wait_for_timeout(1000)
    assert not [a for a in asked if patched in a]
    page.evaluate(f"() => Plotly.relayout({gd}, {{'xaxis3.range': [100, 120]}})")
    page.wait_for_function(f"(n) => {gd}._fullData[0].x.length !== n", arg=len(screen[0]))
    assert [a for a in asked if patched in a]
    step = min(b - a for a, b in zip(screen[0], screen[0][1:], strict=False))  # the record's sample step
    for x in page.evaluate(drawn):
        inside = [t for t in x if 100 <= t <= 120]
        assert inside == pytest.approx([100 + k * step for k in range(round(20 / step) + 1)])
        assert 0 < len(x) - len(inside) < len(screen[0]) - len(inside)  # a coarse line outside the view
    page.evaluate(f"() => Plotly.relayout({gd}, {{'xaxis3.autorange': true}})")
    page.wait_for_function(f"(n) => {gd}._fullData[0].x.length === n", arg=len(screen[0]))
    assert page.evaluate(drawn) == screen


def test_an_invalid_p_lim_shows_the_message_and_starts_nothing(page: Page, live_app, errors):
    _open(page, live_app.url)
    jobs_before = len(_records(live_app.cache))
    _set(page, "p_lim", 1.7)
    expect(page.locator(_error("p_lim"))).to_have_text("p_lim: 1.7 is not accepted; allowed: a number >= 0.3 and <= 1")
    page.click(f"#{ids.Ids.RUN}")
    expect(page.locator(f"#{ids.Ids.RUN_MESSAGE}")).to_contain_text("Not started: invalid parameters")
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_enabled()
    time.sleep(1.0)
    assert len(_records(live_app.cache)) == jobs_before
    _set(page, "p_lim", 0.8)
    expect(page.locator(_error("p_lim"))).to_have_text("")


def _set_name(env, cache: Path, params) -> str:
    """The one name of ``params`` with held-out thresholds: its setup digest, from tlac_core."""
    from tlac_core.simulation.setup import default_setup
    from tlac_core.store import Store
    from tlac_core.workflow.runs import load_runs
    from tlac_core.workflow.tlac import prepare_tlac

    thr = load_runs(Store(cache, readonly=True), default_setup(), env.threshold_set.cases())
    return prepare_tlac(params, default_setup(), thr).setup.digest


def test_csv_and_png_downloads(page: Page, live_app, env, errors, tmp_path):
    page.add_init_script(BLOB_SPY)
    _open(page, live_app.url)
    _wait_figure(page, "coherence")
    digest = _set_name(env, live_app.cache, check_params(default_values()).params)
    assert digest != params_digest(check_params(default_values()).params)
    # one name: the status line and every export file name (server-side, modebar) say the same
    expect(page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text(f"setup {digest}")
    with page.expect_download() as dl:
        page.click(f"#{ids.card('coherence')} .export-csv")
    assert dl.value.suggested_filename == export_name("coherence", digest, "csv")
    csv = Path(dl.value.path()).read_text()
    assert csv.splitlines()[0].startswith("freq") and len(csv.splitlines()) > 20
    with page.expect_download(timeout=60_000) as dl:
        page.click(f"#{ids.card('coherence')} .export-png")
    assert dl.value.suggested_filename == export_name("coherence", digest, "png")
    png = Path(dl.value.path()).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    types = page.evaluate("() => window.__blobTypes")
    assert "text/csv" in types and "image/png" in types
    page.hover(f"#{ids.graph('coherence')}")
    with page.expect_download() as dl:  # the client-side modebar export as well
        page.click(f"#{ids.graph('coherence')} .modebar-btn[data-title='Download plot as a PNG']")
    assert Path(dl.value.path()).read_bytes()[:4] == b"\x89PNG"
    assert dl.value.suggested_filename == export_name("coherence", digest, "png")


def test_run_shows_progress_and_ends_with_the_tlac_curve_on_exceedance(page: Page, live_app, errors):
    _open(page, live_app.url)
    page.click("#tab-exceedance")
    _wait_figure(page, "exceedance")
    assert not any("TLAC" in (n or "") for n in _data(page, "exceedance", "g.data.map(t => t.name)"))
    expect(page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    _start_run(page)
    expect(page.locator(f"#{ids.Ids.CANCEL}")).to_be_enabled()
    page.wait_for_function("() => Number(document.getElementById('progress').value) > 0", timeout=60_000)
    assert page.locator(f"#{ids.Ids.PROGRESS}").get_attribute("max") == "8"
    _wait_done(page, timeout=240_000)  # the job ends when the runs are stored
    page.wait_for_function(
        "() => { const g = document.querySelector('#fig-exceedance .js-plotly-plot'); "
        "return g && g.data && g.data.some(t => (t.name || '').includes('TLAC')); }", timeout=20_000)
    expect(page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text("stored")
    _wait_figure(page, "load-change")
    strip = page.locator(f"#{ids.Ids.RESULT_STRIP}")  # the result next to Run
    # (the report follows, from the server's report process: 200 bootstrap resamples)
    expect(strip).to_contain_text("tower-bottom fore-aft extreme, p = 0.01", timeout=240_000)
    expect(strip).to_contain_text("90 % interval")
    expect(strip).to_contain_text("preview predicts")
    expect(page.locator(f"#{ids.Ids.RUN_MESSAGE}")).to_have_text("")  # "Started: …" is gone
    page.click("#tab-energy")
    _wait_figure(page, "energy")


def test_a_second_browser_context_gets_its_own_results(page: Page, live_app, errors, browser):
    _open(page, live_app.url)
    _set(page, "p_lim", 0.85)
    expect(page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    other = browser.new_context(viewport={"width": 1500, "height": 1000})
    second = other.new_page()
    second_errors: list[str] = []
    second.on("console", lambda m: second_errors.append(m.text) if m.type == "error" else None)
    try:
        _open(second, live_app.url)
        _set(second, "p_lim", 0.65)
        expect(second.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
        _start_run(page)
        second.click(f"#{ids.Ids.RUN}")  # one job at a time per app: refused while the first runs
        expect(second.locator(f"#{ids.Ids.RUN_MESSAGE}")).to_contain_text("already running")
        _wait_done(page)
        _start_run(second)
        _wait_done(second)
        first_status = page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}").inner_text()
        second_status = second.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}").inner_text()
        assert "stored" in first_status and "stored" in second_status
        setup = [s.split("setup ")[1].split()[0] for s in (first_status, second_status)]
        assert setup[0] != setup[1]  # each page shows the runs of its own parameters
        for p in (page, second):
            p.click("#tab-exceedance")
            p.wait_for_function(
                "() => { const g = document.querySelector('#fig-exceedance .js-plotly-plot'); "
                "return g && g.data && g.data.some(t => (t.name || '').includes('TLAC')); }", timeout=20_000)
        assert page.locator(_param("p_lim")).input_value() == "0.85"
        assert second.locator(_param("p_lim")).input_value() == "0.65"
        page.click("#tab-history")  # both runs (and any earlier ones) are in the History
        _wait_figure(page, "compare-runs")
        xs = _data(page, "tradeoff", "Array.from(g._fullData[0].x)")  # decoded (data may hold base64)
        assert len(xs) >= 2
        header = _data(page, "compare-runs", "g.data[0].header.values")
        assert len(header) == 4 and all("setup" in h for h in header[1:3])
    finally:
        other.close()
    assert second_errors == []


@pytest.fixture
def empty_app(small_env, tmp_path, start_server):
    """``tlac app`` on a store without the baseline runs (the turbulence boxes are cached)."""
    cache = tmp_path / "cache"
    cache.mkdir()
    for name in ("wind", "tables"):
        os.symlink(small_env.cache / name, cache / name)
    return start_server(cache, small_env.set_file, tmp_path / "server.log")


def test_first_use_builds_the_baseline_with_a_progress_bar(page: Page, empty_app, errors):
    page.goto(empty_app)
    expect(page.locator(f"#{ids.Ids.FIRST_USE}")).to_contain_text("First use", timeout=20_000)
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_disabled(timeout=10_000)  # the build runs as a job
    page.wait_for_function("() => Number(document.getElementById('progress').value) > 0", timeout=60_000)
    expect(page.locator(f"#{ids.Ids.JOB_OUTCOME}")).to_contain_text("Baseline runs built", timeout=90_000)
    _wait_figure(page, "replay-summary")
    _wait_figure(page, "estimation-timeseries")
    expect(page.locator(f"#{ids.Ids.FIRST_USE}")).to_have_text("")
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_enabled()


def test_a_failing_job_shows_its_error_and_the_app_stays_usable(page: Page, env, fresh_store, tmp_path,
                                                                start_server, errors):
    """A job that fails (here: its wall-clock limit of 1 s) is reported in the page by the
    background callback's on_error; the page keeps working."""
    url = start_server(fresh_store, env.set_file, tmp_path / "server.log", "--job-timeout", "1")
    _open(page, url)
    _set(page, "p_lim", 0.45)
    expect(page.locator(f"#{ids.Ids.CLOSED_LOOP_STATUS}")).to_contain_text("not run")
    page.click(f"#{ids.Ids.RUN}")
    expect(page.locator(f"#{ids.Ids.JOB_OUTCOME}")).to_contain_text(
        "Job failed: stopped: the wall-clock limit of 1 s was reached", timeout=60_000)
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_enabled(timeout=10_000)
    expect(page.locator(f"#{ids.Ids.JOB_WATCH}")).to_contain_text("Job timeout")
    _q_key_moves_the_replay(page, "End")


def test_an_imported_set_shows_read_only_and_labelled(page: Page, env, fresh_store, tmp_path, start_server, errors):
    """An OpenFAST run imported into the store is offered by 'Set to view' under its label;
    choosing it opens the Imported tab with its time series (labelled), turns Run off and puts
    the does-not-apply line atop the other tabs."""
    from tlac_core.cli import main as tlac_main

    fixture = Path(__file__).resolve().parents[1] / "core" / "io" / "fixtures" / "Test2.outb"
    assert tlac_main(["runs", "import", str(fixture), "--channel-map", "openfast", "--label", "T2",
                      "--cache-dir", str(fresh_store)]) == 0
    title = "imported: T2, openfast-outb-2, Test2.outb"
    url = start_server(fresh_store, env.set_file, tmp_path / "server.log")
    _open(page, url)
    page.click(f"#{ids.Ids.DATA_SET}")
    page.get_by_role("option", name=title).click()
    _wait_figure(page, "imported-timeseries")
    assert _data(page, "imported-timeseries", "g.layout.title.text").startswith(title)
    assert len(_data(page, "imported-timeseries", "g.data")) == 4  # the map's default channels
    expect(page.locator(f"#{ids.Ids.DATA_SET}")).to_contain_text(title)
    expect(page.locator(f"#{ids.caption('imported-timeseries')}")).to_contain_text(title)
    expect(page.locator(f"#{ids.Ids.RUN}")).to_be_disabled()
    page.click("#tab-estimation")
    expect(page.locator(f"#{ids.set_note('estimation')}")).to_contain_text(f"Not for {title}")
@pytest.fixture
def compare_app(env, small_env, tmp_path, start_server):
    """``tlac app`` on a store with two closed-loop sets (held-out thresholds): q 0.6 / p_lim 0.6
    (run first) and q 0.95 / p_lim 0.8; yields (url, [first digest, second digest]). The store is
    a copy of the session's baseline-only store, not of this module's (earlier tests' sets would
    change what differs between the stored sets, and so the labels checked)."""
    import dataclasses

    from app.services import Services
    from tests.app.conftest import clone_store

    store = clone_store(small_env.cache, tmp_path / "compare-cache")
    svc = Services(store, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)
    digests = [svc.run_closed_loop(dataclasses.replace(env.params, **kw))["setup"]
               for kw in ({"quantile": 0.6, "p_lim": 0.6}, {"quantile": 0.95})]
    return start_server(store, env.set_file, tmp_path / "server.log"), digests


def _pick(page: Page, picker: str, digest: str) -> None:
    page.click(f"#{picker}")
    page.locator(".dash-dropdown-option", has_text=f"setup {digest}").first.click()


def test_compare_overlays_the_two_picked_sets_and_the_baseline(page: Page, compare_app, errors):
    url, (first, second) = compare_app
    _open(page, url)
    page.click("#tab-compare")
    compare_figures = ids.VIEWS["compare"]
    for figure in compare_figures:  # defaults: A the latest set, B the one run before it
        _wait_figure(page, figure, timeout=120_000)  # a new pair: two exceedance fits with bootstrap, two rainflows
    _pick(page, ids.Ids.CMP_A, first)  # swap them by hand
    _pick(page, ids.Ids.CMP_B, second)
    a_name = f"A · setup {first} (q 0.6 / p_lim 0.6)"
    b_name = f"B · setup {second} (q 0.95 / p_lim 0.8)"
    page.wait_for_function(
        "(name) => { const g = document.querySelector('#fig-compare-timeseries .js-plotly-plot'); "
        "return g && g.data && g.data.some(t => t.name === name); }", arg=a_name, timeout=60_000)
    for figure in compare_figures:
        _wait_figure(page, figure, timeout=120_000)  # the swapped pair is a new pair too
        names = set(_data(page, figure, "g.data.filter(t => t.showlegend !== false).map(t => t.name)"))
        assert {a_name, b_name} <= names, (figure, names)
        if figure != "compare-energy":  # the energy loss is measured against the baseline: its 0 % line
            assert "baseline" in names, (figure, names)
    page.click("#tab-history")
    _wait_figure(page, "tradeoff")
    labels = _data(page, "tradeoff", "Array.from(g.data[0].text)")
    assert sorted(labels) == ["q 0.6 / p_lim 0.6", "q 0.95 / p_lim 0.8"]
