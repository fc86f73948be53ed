"""The dashboard: start-up to the first usable view, replay-preview latency, closed-loop re-run.

Figures and targets:

- ``first_view_s``: from starting ``tlac app`` (reference set, its and its threshold set's
  baseline runs in the store) to the first usable view in a headless browser: the control
  panel, the KPIs, the replay preview and the result strip drawn (the page answers every
  control from then on); ``first_tab_s`` until the first tab's figures are drawn too
  (coherence, error histograms and the estimation time series: 42,000 samples, drawn with 10,500
  points at the screen's resolution); median, min and max of four starts on a store that has
  the sets' snapshots and coherence and the saved first view (its figures, KPIs, top case and set
  name: derived data that the first start after a store got new runs builds; that start is
  printed on its own, as ``cold_start_s``). Target < 5 s; issue 13 asks for the first tab
  within 3 s. Beside them, the CPU each side has used by the first tab (both share the machine's
  cores): ``server_cpu_s``, the server process (user + system), and ``browser_main_s``, the page's
  main thread (Chromium's
  TaskDuration, from the DevTools Performance metrics).
- ``preview_server_ms``: server-side time of the preview callback per slider move of q (thresholds
  and replay on memoised detector statistics), median and max over the moves; ``preview_tbs_ms``
  for a T_BS change (new detector statistics). ``preview_browser_ms``: a q step by keyboard in the
  browser until the replay figure shows new numbers (measured once the server's start-up warm-up
  is over, 8 s after the first view). Target < 300 ms.
- ``job_s`` vs ``cli_s``: the closed-loop re-run of the set with the same new TLAC parameters
  through the dashboard's background job (Run click to "done" in the browser) and through
  ``tlac simulate --controller tlac`` (both on fresh copies of the baseline store, each pair with
  its own new p_lim), three pairs in alternated order: medians, and ``job_over_cli`` the median of
  the pairs' ratios (each pair's in ``job_over_cli_pairs``). Target: job within 1.2x the CLI
  (issue 13).

The reference baseline runs come from ``$TLAC_BENCH_CACHE`` (default: the project's store when it
holds them, else /tmp/tlac-bench-reference, built there once with ``tlac simulate``, not timed).
``TLAC_BENCH_SET`` = a case-matrix TOML runs the closed-loop comparison on a smaller set;
``TLAC_BENCH_JOB=0`` skips it.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import psutil

from tests.support import stop_process_tree
from tlac_core.paths import default_cache_dir
from tlac_core.simulation.cases import resolve_case_set
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.runs import missing_cases

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]
TLAC = [str(Path(sys.executable).with_name("tlac"))] if Path(sys.executable).with_name("tlac").exists() else [
    sys.executable, "-m", "tlac_core.cli"]
STARTS = 5  # app starts: the first builds the store's derived data, the median is of the other four
JOB_PAIRS = 3  # (dashboard job, CLI) pairs of the closed-loop re-run
BENCH_P_LIM = 0.75  # a parameter set the store does not hold yet (fresh store copies anyway)
P_LIM_INPUT = "[id='{\"name\":\"p_lim\",\"type\":\"param\"}']"
Q_THUMB = "[id='{\"name\":\"quantile\",\"type\":\"param\"}'] [role=slider]"


def _reference_store() -> Path:
    """A store with the baseline runs of the reference set and of its held-out threshold set
    (the app's first-use build), built once when none has them."""
    from tlac_core.workflow.evaluation import setup_covering

    cases, thr = resolve_case_set("reference").cases(), resolve_case_set("threshold").cases()
    setup = default_setup()

    def complete(root) -> bool:
        st = Store(root, readonly=True)
        return not missing_cases(st, setup, cases) and not missing_cases(st, setup_covering(setup, thr), thr)

    for root in filter(None, (os.environ.get("TLAC_BENCH_CACHE"), str(default_cache_dir()))):
        if Path(root).is_dir() and complete(root):
            return Path(root)
    root = Path(os.environ.get("TLAC_BENCH_CACHE") or "/tmp/tlac-bench-reference")
    print(f"building the reference and threshold-set baseline runs into {root} (once, not timed) ...", flush=True)
    for name in ("reference", "threshold"):
        subprocess.run([*TLAC, "simulate", "--set", name, "--cache-dir", str(root), "--executor", "process",
                        "--workers", "2"], check=True)
    return root


def _clone(src: Path, dst: Path, kind: str = "baseline") -> Path:
    """A store with only the baseline entries of ``src`` (caches shared by symlink)."""
    dst.mkdir(parents=True)
    shutil.copy2(src / "FORMAT", dst / "FORMAT")
    store = Store(src, readonly=True)
    for row in store.entries():
        if (row.get("summary") or {}).get("controller") == kind:
            d = store.path_of(row["key"])
            shutil.copytree(d, dst / "objects" / row["key"][:2] / row["key"])
    for name in ("wind", "tables"):
        if (src / name).exists():
            os.symlink((src / name).resolve(), dst / name)
    return dst


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(cache: Path, case_set: str, log: Path):
    port = _port()
    env = {**os.environ, "BROWSER_PATH": CHROMIUM, "CHOREO_PROXY_SERVER": "http://127.0.0.1:9"}
    t0 = time.perf_counter()
    proc = subprocess.Popen([*TLAC, "app", "--port", str(port), "--cache-dir", str(cache), "--set", case_set],
                            env=env, stdout=open(log, "w"), stderr=subprocess.STDOUT)  # noqa: SIM115
    url = f"http://127.0.0.1:{port}/"
    while True:
        try:
            urllib.request.urlopen(url, timeout=1).read()
            return proc, url, t0, time.perf_counter() - t0
        except OSError:
            if proc.poll() is not None or time.perf_counter() - t0 > 60:
                raise RuntimeError(log.read_text()) from None
            time.sleep(0.05)


def _figure_ready(page, figure: str, timeout: float = 60_000) -> None:
    page.wait_for_function(
        f"() => {{ const g = document.querySelector('#fig-{figure} .js-plotly-plot'); "
        f"const c = document.getElementById('caption-{figure}'); return g && g.data && g.data.length > 0 "
        "&& c && c.textContent.length > 0; }", timeout=timeout)


_IN_PAGE_STEP = """(sel) => new Promise((resolve) => {
  const g = document.querySelector('#fig-replay-summary .js-plotly-plot');
  const shown = () => JSON.stringify(g.data.map(t => Array.from(t.y)));
  const old = shown();
  const thumb = document.querySelector(sel);
  const t0 = performance.now();
  thumb.dispatchEvent(new KeyboardEvent('keydown', {key: 'PageUp', code: 'PageUp', bubbles: true}));
  const check = () => { if (shown() !== old) resolve(performance.now() - t0); else requestAnimationFrame(check); };
  requestAnimationFrame(check);
})"""


def _browser_preview_ms(page, moves: int = 10) -> tuple[list[float], list[float]]:
    """Steps of q by keyboard; per step the time until the replay figure shows new numbers:
    measured in the page (key event to the first animation frame with the new figure), and
    from the test driver (Playwright's key press and polling included)."""
    in_page, driver = [], []
    thumb = page.locator(Q_THUMB)
    thumb.focus()
    for _ in range(moves):
        in_page.append(page.evaluate(_IN_PAGE_STEP, Q_THUMB))
        time.sleep(0.3)
        before = page.evaluate("() => JSON.stringify(document.querySelector('#fig-replay-summary .js-plotly-plot')"
                               ".data.map(t => Array.from(t.y)))")
        t0 = time.perf_counter()
        thumb.press("PageDown")
        page.wait_for_function(
            "(old) => JSON.stringify(document.querySelector('#fig-replay-summary .js-plotly-plot')"
            ".data.map(t => Array.from(t.y))) !== old", arg=before, timeout=10_000)
        driver.append(1000 * (time.perf_counter() - t0))
        time.sleep(0.3)
    return in_page, driver


def _server_preview_ms(cache: Path, case_set: str) -> tuple[list[float], list[float]]:
    import dataclasses

    from app.services import Services, check_params, default_values, params_digest, values_of
    from app.views import preview

    svc = Services(cache, case_set)
    svc.warm_up()
    base = check_params(default_values()).params
    ready = {"ready": True}

    def call(p) -> float:
        t0 = time.perf_counter()
        preview.update_preview(svc, {"values": values_of(p), "digest": params_digest(p)}, ready)
        return 1000 * (time.perf_counter() - t0)

    q_moves = [call(dataclasses.replace(base, quantile=q)) for q in (0.81, 0.83, 0.85, 0.87, 0.9, 0.93, 0.95, 0.97)]
    tbs_moves = [call(dataclasses.replace(base, t_bs=t)) for t in (40.0, 50.0, 70.0, 80.0)]
    return q_moves, tbs_moves


def _job_s(browser, ref: Path, set_name: str, tmp: Path, p_lim: float) -> tuple[float, float]:
    """(Run click to "done" in the page, the job record's started-to-finished) of a TLAC re-run of
    ``set_name`` at ``p_lim`` through the dashboard, on a fresh copy of the baseline store."""
    tmp.mkdir()
    store = _clone(ref, tmp / "store")
    proc, url, _, _ = _start(store, set_name, tmp / "server.log")
    try:
        page = browser.new_page(viewport={"width": 1500, "height": 1000})
        page.goto(url)
        _figure_ready(page, "replay-summary")
        page.fill(P_LIM_INPUT, str(p_lim))
        page.press(P_LIM_INPUT, "Enter")
        page.wait_for_function(
            "() => document.getElementById('closed-loop-status').textContent.includes('not run')", timeout=30_000)
        t0 = time.perf_counter()
        page.click("#run")
        page.wait_for_function("() => document.getElementById('job-outcome').textContent.includes('done')",
                               timeout=3_600_000)
        job_s = time.perf_counter() - t0
        page.close()
        rec = [json.loads(p.read_text()) for p in (store / "jobs" / "status").glob("*.json")]
        done = [r for r in rec if r.get("state") == "done"]
        return job_s, (done[0]["finished"] - done[0]["started"] if done else float("nan"))
    finally:
        stop_process_tree(proc)


def _cli_s(_browser, ref: Path, set_name: str, tmp: Path, p_lim: float) -> tuple[float, float]:
    """(wall, run_cases' own wall) of the same re-run through ``tlac simulate --controller tlac``."""
    tmp.mkdir()
    params = tmp / "params.toml"
    params.write_text(f"p_lim = {p_lim}\n")
    store = _clone(ref, tmp / "store")
    t0 = time.perf_counter()
    res = subprocess.run([*TLAC, "simulate", "--set", set_name, "--controller", "tlac", "--params", str(params),
                          "--cache-dir", str(store), "--json"], check=True, capture_output=True, text=True)
    return time.perf_counter() - t0, json.loads(res.stdout)["wall_s"]


def main() -> dict:
    from playwright.sync_api import sync_playwright

    ref = _reference_store()
    set_name = os.environ.get("TLAC_BENCH_SET", "reference")
    print(f"reference store: {ref}; closed-loop set: {set_name}", flush=True)
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        tmp = Path(tmp)
        browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        # 1. start-up to the first usable view (reference set), three starts
        app_store = _clone(ref, tmp / "app")
        first, tab, http, server_cpu, browser_main = [], [], [], [], []
        for k in range(STARTS):
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            cdp = page.context.new_cdp_session(page)
            cdp.send("Performance.enable")
            proc, url, t0, http_s = _start(app_store, "reference", tmp / f"server{k}.log")
            try:
                page.goto(url)
                _figure_ready(page, "replay-summary")
                page.wait_for_function("() => document.getElementById('kpi-derated-etm').textContent.includes('%')")
                # the result strip next to Run has answered (its closed-loop result or "no run yet")
                page.wait_for_function("() => /closed loop|No closed-loop run/.test("
                                       "document.getElementById('result-strip').textContent)")
                first.append(time.perf_counter() - t0)
                for figure in ("coherence", "error-histograms", "estimation-timeseries"):
                    _figure_ready(page, figure)
                tab.append(time.perf_counter() - t0)
                http.append(http_s)
                cpu = psutil.Process(proc.pid).cpu_times()
                server_cpu.append(cpu.user + cpu.system)
                metrics = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
                browser_main.append(metrics["TaskDuration"])
            except BaseException:
                stop_process_tree(proc)
                raise
            if k < STARTS - 1:
                page.close()
                stop_process_tree(proc)
        # start 0 finds a store without the sets' snapshots and coherence (derived data, built by the
        # first start and read by every start after it): reported on its own, the rest are the figure
        out["cold_start_s"] = {"first_view": first[0], "first_tab": tab[0], "server_answers": http[0]}
        first, tab, http, server_cpu, browser_main = first[1:], tab[1:], http[1:], server_cpu[1:], browser_main[1:]
        out["first_view_s"] = {"median": statistics.median(first), "min": min(first), "max": max(first)}
        out["first_tab_s"] = {"median": statistics.median(tab), "min": min(tab), "max": max(tab)}
        out["server_answers_s"] = {"median": statistics.median(http), "min": min(http), "max": max(http)}
        out["server_cpu_s"] = statistics.median(server_cpu)
        out["browser_main_s"] = statistics.median(browser_main)
        print(f"first usable view after `tlac app` (panel, KPIs and replay preview), {STARTS - 1} starts on a store "
              f"that has its snapshots: median {statistics.median(first):.2f} s (min {min(first):.2f}, max "
              f"{max(first):.2f}); the server answered after {statistics.median(http):.2f} s; the first tab's "
              f"figures all drawn after {statistics.median(tab):.2f} s (min {min(tab):.2f}, max {max(tab):.2f}); "
              f"target < 5 s (issue 13: the first tab drawn within 3 s). CPU used by then: server "
              f"{out['server_cpu_s']:.2f} s, the page's main thread {out['browser_main_s']:.2f} s. The first start, "
              f"which built the snapshots: first view {out['cold_start_s']['first_view']:.2f} s, first tab "
              f"{out['cold_start_s']['first_tab']:.2f} s", flush=True)
        try:
            time.sleep(8.0)  # the server's warm-up of the other tabs is over
            ms, driven = _browser_preview_ms(page)
            out["preview_browser_ms"] = {"median": statistics.median(ms), "max": max(ms)}
            out["preview_browser_driver_ms"] = {"median": statistics.median(driven), "max": max(driven)}
            print(f"replay preview in the browser per q step: median {statistics.median(ms):.0f} ms, max "
                  f"{max(ms):.0f} ms in the page (key event to the new figure; seen from the test driver: median "
                  f"{statistics.median(driven):.0f} ms, max {max(driven):.0f} ms); target < 300 ms", flush=True)
        finally:
            page.close()  # left open, it keeps polling the stopped server and takes CPU from the job below
            stop_process_tree(proc)
        q_ms, tbs_ms = _server_preview_ms(app_store, "reference")
        out["preview_server_ms"] = {"median": statistics.median(q_ms), "max": max(q_ms)}
        out["preview_tbs_ms"] = {"median": statistics.median(tbs_ms), "max": max(tbs_ms)}
        print(f"replay preview callback (server side) per q move: median {statistics.median(q_ms):.0f} ms, max "
              f"{max(q_ms):.0f} ms; per T_BS move (new detector statistics): median "
              f"{statistics.median(tbs_ms):.0f} ms, max {max(tbs_ms):.0f} ms; target < 300 ms", flush=True)

        if os.environ.get("TLAC_BENCH_JOB") == "0":
            browser.close()
            return out
        # 2. the closed-loop re-run: background job vs CLI, same parameters, fresh stores; pairs
        # alternated in order (one pair's ratio moves by 0.3 with this machine's noise)
        pairs = []
        for k in range(JOB_PAIRS):
            p_lim = BENCH_P_LIM + 0.001 * k
            first = ("job", "cli") if k % 2 == 0 else ("cli", "job")
            pairs.append({side: (_job_s if side == "job" else _cli_s)(browser, ref, set_name, tmp / f"{side}{k}", p_lim)
                          for side in first})
        ratios = [pair["job"][0] / pair["cli"][0] for pair in pairs]
        out["job_s"] = statistics.median(pair["job"][0] for pair in pairs)
        out["job_worker_s"] = statistics.median(pair["job"][1] for pair in pairs)
        out["cli_s"] = statistics.median(pair["cli"][0] for pair in pairs)
        out["cli_run_s"] = statistics.median(pair["cli"][1] for pair in pairs)
        out["job_over_cli"] = statistics.median(ratios)
        out["job_over_cli_pairs"] = ratios
        print(f"closed-loop re-run of {set_name}, {JOB_PAIRS} alternated pairs: background job {out['job_s']:.1f} s "
              f"(worker {out['job_worker_s']:.1f} s) vs CLI {out['cli_s']:.1f} s ({out['cli_run_s']:.1f} s in "
              f"run_cases), medians; ratio median {out['job_over_cli']:.2f} (pairs "
              f"{', '.join(f'{r:.2f}' for r in ratios)}); target <= 1.2", flush=True)
        browser.close()
    return out
