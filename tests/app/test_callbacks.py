"""The dashboard's callbacks called as plain functions (the Dash unit-test pattern), the job
records (killed worker, cancel, time limit, job limit), the settings and ``tlac app``, and the
serving settings of create_app (CSP, request size limit, trusted hosts, owner-only job cache)."""

from __future__ import annotations

import base64
import dataclasses
import io
import json
import multiprocessing
import os
import signal
import stat
import threading
import time

import pandas as pd
import pytest
from dash import no_update
from dash.exceptions import PreventUpdate

from app import ids, jobs, layout
from app.figures.common import export_name
from app.ids import Ids
from app.jobs import JobFailed, JobRecords, JobRefused, run_job
from app.services import PANEL_ORDER, Services, default_values, params_digest, params_toml, values_of
from app.settings import AppSettings, SettingsError, is_loopback
from app.views import AppContext, estimation, exports, panel, preview, run, separation
from tlac_core.cli import main as tlac_main
from tlac_core.control.tlac import TlacParams

ID_LIST = [ids.param(n) for n in PANEL_ORDER]
READY = {"ready": True, "missing": 0, "total": 8}


def panel_of(values: dict) -> tuple[list, str]:
    """The raw control values of a parameter dict, as the panel's ALL pattern delivers them."""
    vals = [([panel._ON] if values[n] else []) if n == "long_buffer" else values[n] for n in PANEL_ORDER]
    return vals, "auto" if values.get("cutoff") is None else "value"


def store_of(params: TlacParams, thresholds: str = "held-out") -> dict:
    return {"values": values_of(params), "digest": params_digest(params), "thresholds": thresholds}


# ----------------------------------------------------------------------------- panel
def test_valid_panel_values_reach_the_params_store():
    vals, mode = panel_of({**default_values(), "quantile": 0.9})
    messages, note = panel.validate_panel(vals, ID_LIST, mode)
    assert messages == [""] * len(PANEL_ORDER) and note == ""
    assert panel.panel_check(vals, ID_LIST, mode).params == TlacParams(quantile=0.9)


def test_an_invalid_p_lim_is_shown_next_to_it_and_keeps_the_last_valid_set():
    vals, mode = panel_of({**default_values(), "p_lim": 0.1})
    messages, note = panel.validate_panel(vals, ID_LIST, mode)
    i = PANEL_ORDER.index("p_lim")
    assert messages[i] == "p_lim: 0.1 is not accepted; allowed: a number >= 0.3 and <= 1"
    assert [m for k, m in enumerate(messages) if k != i] == [""] * (len(PANEL_ORDER) - 1)
    assert "1 invalid value" in note
    with pytest.raises(PreventUpdate):  # the preview (which writes the params store) keeps the last valid set
        preview.preview_from_panel(None, vals, ID_LIST, mode, READY)


def test_a_fixed_cutoff_needs_a_number():
    vals, _ = panel_of(default_values())
    messages, _ = panel.validate_panel(vals, ID_LIST, "value")  # "value" chosen, box empty
    assert "cutoff" in messages[PANEL_ORDER.index("cutoff")]
    assert not panel.panel_check(vals, ID_LIST, "value").ok
    vals[PANEL_ORDER.index("cutoff")] = 0.07
    assert panel.panel_check(vals, ID_LIST, "value").params == TlacParams(cutoff=0.07)


def _upload(text: str) -> str:
    return "data:application/toml;base64," + base64.b64encode(text.encode()).decode()


def test_upload_sets_the_controls_and_a_bad_upload_is_rejected():
    p = TlacParams(quantile=0.93, long_buffer=False, cutoff=0.06)
    vals, mode, msg = panel.load_panel(Ids.UPLOAD, _upload(params_toml(p)), ID_LIST, 64 * 1024)
    assert panel.panel_values(vals, ID_LIST, mode) == values_of(p)
    assert mode == "value" and msg.startswith("Loaded the uploaded parameter set")
    vals, mode, msg = panel.load_panel(Ids.UPLOAD, _upload("p_lim = 7\n"), ID_LIST, 64 * 1024)
    assert vals == [no_update] * len(ID_LIST) and mode is no_update
    assert "Upload rejected: p_lim is 7" in msg.children
    _, _, msg = panel.load_panel(Ids.UPLOAD, _upload("#" * 2000), ID_LIST, 1000)
    assert "at most 1000 bytes" in msg.children
    vals, mode, _ = panel.load_panel(Ids.RESET, None, ID_LIST, 1000)
    assert panel.panel_values(vals, ID_LIST, mode) == default_values()


def test_history_run_loads_into_the_panel():
    p = TlacParams(p_lim=0.6, t_bs=45.0)
    vals, mode, msg = panel.load_panel(Ids.HIST_LOAD, None, ID_LIST, 1000, history_params=p)
    assert panel.panel_values(vals, ID_LIST, mode) == values_of(p) and "History" in msg
    with pytest.raises(PreventUpdate):
        panel.load_panel(Ids.HIST_LOAD, None, ID_LIST, 1000, history_params=None)


def test_toml_download_parses_back():
    p = TlacParams(p_lim=0.75, statistics="mean")
    vals, mode = panel_of(values_of(p))
    data, note = panel.download_toml(vals, ID_LIST, mode)
    assert data["filename"] == f"tlac-params-{params_digest(p)}.toml" and note == ""
    from app.services import params_from_toml

    assert params_from_toml(data["content"]) == p
    bad, _ = panel_of({**default_values(), "t_bs": 1.0})
    assert panel.download_toml(bad, ID_LIST, "auto")[0] is no_update


def test_fields_of_the_other_mode_are_disabled():
    assert panel.toggle_fields("factor", [panel._ON], "auto") == [False, True, True, False, False, True]
    assert panel.toggle_fields("absolute", [], "value") == [True, False, False, True, True, False]


# ----------------------------------------------------------------------------- preview and views
def test_preview_kpis_are_the_replay_figures(actx, env):
    out = preview.update_preview(actx.svc, store_of(env.params), READY)
    kpis, figure, caption, config = out
    s = actx.svc.preview(env.params).summary
    values = {k.children[1].id: k.children[1].children for k in kpis}
    assert values["kpi-derated-ntm"] == f"{100 * s['derated_ntm']:.2f} %"
    assert values["kpi-energy-etm"] == f"{s['energy_etm_pct']:.2f} %"
    assert values["kpi-cutoff"] == f"{s['cutoff_hz']:.3f} Hz"
    thr = actx.svc.thresholds(env.params).table
    assert list(figure.data[0].y) == list(thr.mean)
    assert actx.svc.setup_digest(env.params) in config["toImageButtonOptions"]["filename"]
    with pytest.raises(PreventUpdate):
        preview.update_preview(actx.svc, store_of(env.params), {"ready": False})
    vals, mode = panel_of(values_of(env.params))
    direct = preview.preview_from_panel(actx.svc, vals, ID_LIST, mode, READY)
    assert direct[-1] == store_of(env.params) and list(direct[1].data[0].y) == list(thr.mean)


def test_a_view_renders_only_when_its_tab_is_open(actx, env):
    out = estimation.update(actx.svc, "estimation", READY, store_of(env.params), 3)
    assert len(out) == 3 * len(ids.VIEWS["estimation"])
    assert actx.svc.case_labels()[3] in out[1]  # the picked case in the caption
    with pytest.raises(PreventUpdate):
        estimation.update(actx.svc, "separation", READY, store_of(env.params), 0)
    with pytest.raises(PreventUpdate):
        estimation.update(actx.svc, "estimation", {"ready": False}, store_of(env.params), 0)


def test_separation_draws_the_thresholds_of_the_current_q(actx, env):
    lo = separation.update(actx.svc, "separation", READY, store_of(env.params))
    hi = separation.update(actx.svc, "separation", READY, store_of(dataclasses.replace(env.params, quantile=0.97)))
    thr = [t for t in lo[0].data if "threshold" in (t.name or "")]
    thr_hi = [t for t in hi[0].data if "threshold" in (t.name or "")]
    assert thr and all(max(b.y) >= max(a.y) for a, b in zip(thr, thr_hi, strict=True))


def test_exports_csv_html_and_images(actx, env):
    data = store_of(env.params)
    digest = actx.svc.setup_digest(env.params)  # the set's one name
    csv, note = exports.export_figure(actx.svc, {"figure": "coherence", "fmt": "csv"}, 1, data)
    assert csv["type"] == "text/csv" and csv["filename"] == export_name("coherence", digest, "csv")
    table = pd.read_csv(io.StringIO(csv["content"]))
    assert len(table) > 10 and note.startswith("Saved")
    html, _ = exports.export_figure(actx.svc, {"figure": "replay-summary", "fmt": "html"}, 1, data)
    assert html["type"] == "text/html" and "<html" in html["content"][:500]
    png, _ = exports.export_figure(actx.svc, {"figure": "separability", "fmt": "png"}, 1, data,
                                   image=lambda fig, fmt: b"\x89PNG fake " + fmt.encode())
    assert png["type"] == "image/png" and base64.b64decode(png["content"]).startswith(b"\x89PNG")
    none, note = exports.export_figure(actx.svc, {"figure": "separability", "fmt": "svg"}, 1, data,
                                       image=lambda fig, fmt: None)
    assert none is no_update and "camera button" in note
    with pytest.raises(PreventUpdate):
        exports.export_figure(actx.svc, {"figure": "nope", "fmt": "csv"}, 1, data)
    with pytest.raises(PreventUpdate):
        exports.export_figure(actx.svc, {"figure": "coherence", "fmt": "csv"}, 0, data)


def test_every_figure_id_is_in_the_layout_once(actx):
    text = json.dumps(layout.shell(actx).to_plotly_json(), default=lambda o: o.to_plotly_json())
    for name in ids.FIGURES:
        assert text.count(f'"{ids.graph(name)}"') == 1, name
    for name in PANEL_ORDER:
        assert text.count(json.dumps(ids.param(name))[1:-1]) >= 1, name


# ----------------------------------------------------------------------------- jobs through the callbacks
def test_run_rejects_invalid_parameters_and_starts_nothing(actx):
    vals, mode = panel_of({**default_values(), "p_lim": 2.0})
    request, msg = run.request_job(actx, Ids.RUN, vals, ID_LIST, mode, READY)
    assert request is no_update and "p_lim: 2 is not accepted" in msg.children
    assert actx.records.active() == []


def test_run_job_limit_progress_and_store_version(actx, env):
    params = dataclasses.replace(env.params, p_lim=0.7)
    vals, mode = panel_of(values_of(params))
    request, msg = run.request_job(actx, Ids.RUN, vals, ID_LIST, mode, READY)
    assert request["kind"] == "closed_loop" and "8 of 8" in msg
    refused, msg2 = run.request_job(actx, Ids.RUN, vals, ID_LIST, mode, READY)
    assert refused is no_update and "already running" in msg2.children
    version = actx.records.store_version()
    reports = []
    result, outcome = run.job_body(actx, reports.append, request)
    assert result["state"] == "done" and result["computed"] == 8
    assert float(reports[-1][0]) == pytest.approx(8.0) and reports[-1][1] == "8"
    rec = actx.records.read(request["job"])
    assert rec["state"] == "done" and rec["done"] == 8 and rec["result"]["setup"] == result["setup"]
    lines, _, new_version = run.watch_jobs(actx, request, READY, version)
    assert new_version > version and lines == []
    again, msg3 = run.request_job(actx, Ids.RUN, vals, ID_LIST, mode, READY)
    assert again is no_update and "already in the store" in msg3
    assert "stored" in str(preview.closed_loop_status(actx.svc, store_of(params), READY))


def test_first_use_requests_a_baseline_build_once(env, tmp_path):
    svc = Services(tmp_path / "empty", str(env.set_file), threshold_set=str(env.thr_file))
    records = JobRecords(tmp_path / "status")
    ctx = AppContext(svc, records, AppSettings(warm_up=False), "first")
    state = {"ready": False, "missing": 8, "total": 8}
    request, msg = run.request_job(ctx, None, [], [], None, state)
    assert request["kind"] == "baseline" and "12 missing baseline runs" in msg
    assert "8 of the case set" in msg and "4 of its held-out threshold set" in msg
    with pytest.raises(PreventUpdate):  # this page's own build: nothing to say
        run.request_job(ctx, Ids.BASELINE, [], [], None, {**state, "missing": 4}, current=request)
    again, msg2 = run.request_job(ctx, None, [], [], None, state)  # another page opened meanwhile
    assert again is no_update and "another page" in msg2
    assert run.first_use_banner(state) is not None and run.first_use_banner(READY) is None


def test_job_error_shows_the_first_line():
    err = Exception("An error occurred inside a background callback: boom\nTraceback ...")
    out = run.job_error(err)
    assert out[0] is no_update and out[1].children.startswith("Job failed: boom")


# ----------------------------------------------------------------------------- job records
def _hold(root: str, job_id: str) -> None:
    """A worker: mark the job running, then wait to be killed."""
    JobRecords(root).start(job_id)
    time.sleep(60)


def _started_worker(records: JobRecords, job_id: str):
    proc = multiprocessing.get_context("fork").Process(target=_hold, args=(str(records.root), job_id))
    proc.start()
    deadline = time.time() + 10
    while (records.read(job_id) or {}).get("state") != "running":
        assert time.time() < deadline
        time.sleep(0.05)
    return proc


def test_a_killed_worker_shows_as_failed_not_cancelled(tmp_path, monkeypatch):
    monkeypatch.setattr(jobs, "DEAD_GRACE_S", 0.2)
    records = JobRecords(tmp_path / "status")
    rec = records.create("closed_loop")
    proc = _started_worker(records, rec["id"])
    assert records.check(rec["id"])["state"] == "running"
    os.kill(proc.pid, signal.SIGKILL)
    proc.join(5)
    assert records.check(rec["id"])["state"] == "running"  # first sight of the dead pid: grace
    time.sleep(0.3)
    checked = records.check(rec["id"])
    assert checked["state"] == "failed" and "ended without a result" in checked["message"]
    assert records.active() == []


def test_a_cancelled_and_killed_worker_shows_as_cancelled(tmp_path):
    records = JobRecords(tmp_path / "status")
    rec = records.create("closed_loop")
    proc = _started_worker(records, rec["id"])
    records.request_cancel(rec["id"])
    os.kill(proc.pid, signal.SIGKILL)  # what Dash's cancel does
    proc.join(5)
    assert records.check(rec["id"])["state"] == "cancelled"


def test_the_job_limit_counts_only_live_jobs(tmp_path, monkeypatch):
    monkeypatch.setattr(jobs, "DEAD_GRACE_S", 0.0)
    records = JobRecords(tmp_path / "status", max_jobs=1)
    rec = records.create("closed_loop")
    proc = _started_worker(records, rec["id"])
    with pytest.raises(JobRefused, match="at most 1 job at a time"):
        records.create("closed_loop")
    os.kill(proc.pid, signal.SIGKILL)
    proc.join(5)
    records.check(rec["id"])  # sees it dead
    assert records.create("closed_loop")["state"] == "queued"  # the dead one no longer counts


def test_cooperative_cancel_and_wall_clock_limit(tmp_path):
    records = JobRecords(tmp_path / "status", timeout_s=600)

    def work(progress):
        for k in range(200):
            progress(k / 10, 20)
            time.sleep(0.01)
        return {"computed": 20}

    rec = records.create("closed_loop")
    records.update(rec["id"], cancel_requested=True)
    assert run_job(records, rec["id"], work, report_every_s=0.0)["state"] == "cancelled"
    assert records.read(rec["id"])["state"] == "cancelled"

    short = JobRecords(tmp_path / "status2", timeout_s=0.3)
    rec = short.create("closed_loop")
    with pytest.raises(JobFailed, match="wall-clock limit of 0 s"):
        run_job(short, rec["id"], work)
    assert short.read(rec["id"])["state"] == "timeout"

    rec = records.create("closed_loop")
    assert run_job(records, rec["id"], work) == {"job": rec["id"], "state": "done", "computed": 20}


@pytest.mark.parametrize("block", ["sleep", "lock"])
def test_the_wall_clock_limit_stops_a_job_that_never_reports(tmp_path, block):
    """The cause of the fresh-clone failure: a job whose first progress report comes late (pool
    workers compiling numba kernels on a cold cache) ran past its limit until the page's watchdog
    killed it, leaving the Dash job without a result. The heartbeat now ends it at the limit,
    wherever the work is blocked (a sleep, a wait on a lock or a future)."""
    records = JobRecords(tmp_path / "status", timeout_s=1)
    rec = records.create("closed_loop")

    def work(progress):
        if block == "sleep":
            time.sleep(8)
        else:
            threading.Event().wait(8)
        return {"computed": 1}

    t0 = time.perf_counter()
    with pytest.raises(JobFailed, match="wall-clock limit of 1 s was reached"):
        run_job(records, rec["id"], work)
    assert time.perf_counter() - t0 < 4.0
    assert records.read(rec["id"])["state"] == "timeout"
    time.sleep(1.5)  # no late alarm after the job ended (SIGALRM's default would end pytest)


def test_a_failing_job_records_its_error(tmp_path):
    records = JobRecords(tmp_path / "status")
    rec = records.create("closed_loop")

    def work(progress):
        raise RuntimeError("singular matrix")

    with pytest.raises(RuntimeError):
        run_job(records, rec["id"], work)
    assert records.read(rec["id"])["message"] == "RuntimeError: singular matrix"


def test_job_ids_never_become_paths(tmp_path):
    records = JobRecords(tmp_path / "status")
    assert records.read("../../etc/passwd") is None
    with pytest.raises(ValueError):
        records._path("0" * 31 + "/")


# ----------------------------------------------------------------------------- settings, CLI, serving
def test_settings_refuse_debug_off_loopback_and_ignore_host_env(monkeypatch):
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")
    with pytest.raises(SettingsError, match="--debug: refused with --host 0.0.0.0"):
        AppSettings(host="0.0.0.0", debug=True)
    monkeypatch.setenv("HOST", "0.0.0.0")
    monkeypatch.setenv("TLAC_APP_MAX_JOBS", "3")
    s = AppSettings.from_env()
    assert s.host == "127.0.0.1" and not s.debug and s.max_jobs == 3 and s.manager_kind == "diskcache"
    monkeypatch.setenv("TLAC_APP_MAX_JOBS", "zero")
    with pytest.raises(SettingsError, match="TLAC_APP_MAX_JOBS"):
        AppSettings.from_env()


def test_tlac_app_refuses_debug_on_a_public_host(capsys):
    assert tlac_main(["app", "--host", "0.0.0.0", "--debug"]) == 2
    assert "--debug: refused" in capsys.readouterr().err


def test_tlac_app_parser_defaults():
    from tlac_core.cli import build_parser

    args = build_parser().parse_args(["app"])
    assert (args.host, args.port, args.debug, args.cache_dir, args.case_set) == ("127.0.0.1", 8050, False, None, None)


def test_create_app_serving_settings(env):
    from app.main import create_app

    app = create_app(AppSettings(cache_dir=env.cache, case_set=str(env.set_file),
                                 threshold_set=str(env.thr_file), warm_up=False))
    client = app.server.test_client()
    r = client.get("/")
    csp = r.headers["Content-Security-Policy"]
    script_src = next(d for d in csp.split("; ") if d.startswith("script-src"))
    assert "'unsafe-inline'" not in script_src and "'unsafe-eval'" not in script_src and "'sha256-" in script_src
    assert "frame-ancestors 'none'" in csp and r.headers["X-Content-Type-Options"] == "nosniff"
    big = client.post("/_dash-update-component", data=b"x" * (2 * 1024 * 1024), content_type="application/json")
    assert big.status_code == 413
    assert client.get("/", headers={"Host": "evil.example"}).status_code == 400
    assert not app.server.debug
    jobs_root = env.cache / "jobs"
    for d in (jobs_root, jobs_root / "dash", jobs_root / "status"):
        assert stat.S_IMODE(d.stat().st_mode) == 0o700, d


def _layout_components(root) -> list:
    return [root, *(c for c in root._traverse() if hasattr(c, "_prop_names"))]


def _matches(pattern: dict, component_id) -> bool:
    wild = (["ALL"], ["MATCH"], ["ALLSMALLER"])
    return (isinstance(component_id, dict) and component_id.keys() == pattern.keys()
            and all(v in wild or component_id[k] == v for k, v in pattern.items()))


def test_every_callback_names_components_and_properties_of_the_layout(env):
    """Dash's check of the callbacks against the layout, which the served app leaves out outside
    debug: every output, input and state names a component of the page (a pattern id: any it
    matches) and a property that component has; no id twice (Dash's validate_layout)."""
    from dash import _validate
    from dash._utils import split_callback_id

    from app.main import create_app

    app = create_app(AppSettings(cache_dir=env.cache, case_set=str(env.set_file),
                                 threshold_set=str(env.thr_file), warm_up=False))
    assert "validation_layout" not in app._config()  # the page does not carry the layout twice
    page = app.layout()
    _validate.validate_layout(app.layout, page)
    components = _layout_components(page)
    checked = 0
    for key, cb in app.callback_map.items():
        outputs = split_callback_id(key)
        for dep in [*(outputs if isinstance(outputs, list) else [outputs]), *cb["inputs"], *cb["state"]]:
            raw, prop = dep["id"], dep["property"].split("@")[0]
            wanted = json.loads(raw) if raw.startswith("{") else raw
            found = [c for c in components if (_matches(wanted, getattr(c, "id", None)) if isinstance(wanted, dict)
                                               else getattr(c, "id", None) == wanted)]
            # a pattern may match none: the components it names come from callbacks (case lists)
            assert found or isinstance(wanted, dict), f"callback {key[:80]}: no component {raw} in the layout"
            assert all(prop in c._prop_names for c in found), f"callback {key[:80]}: {raw} has no property {prop}"
            checked += 1
    assert checked > 100


def test_debug_keeps_dashs_own_callback_check(env):
    from app.main import create_app

    app = create_app(AppSettings(cache_dir=env.cache, case_set=str(env.set_file),
                                 threshold_set=str(env.thr_file), warm_up=False, debug=True))
    assert not app.config.suppress_callback_exceptions and "validation_layout" in app._config()


def test_celery_is_optional_and_named_when_missing(tmp_path):
    settings = AppSettings(celery_broker="redis://127.0.0.1:6390/0", warm_up=False)
    assert settings.manager_kind == "celery"
    try:
        import celery  # noqa: F401
    except ImportError:
        with pytest.raises(RuntimeError, match=r"pip install 'tlac\[celery\]'"):
            jobs.make_manager(settings, tmp_path)
    else:
        manager, celery_app = jobs.make_manager(settings, tmp_path)
        assert type(manager).__name__ == "CeleryManager" and celery_app.conf.task_serializer == "json"


def test_wsgi_server_is_built_from_the_environment(env, monkeypatch):
    import app.main as main

    monkeypatch.setenv("TLAC_CACHE_DIR", str(env.cache))
    monkeypatch.setenv("TLAC_APP_SET", str(env.set_file))
    monkeypatch.setenv("TLAC_APP_WARM_UP", "0")
    monkeypatch.setattr(main, "_LAZY", {})
    server = main.server
    assert server.test_client().get("/").status_code == 200
    assert main.celery_app is None  # the built-in manager unless a broker is configured
    assert main.app.tlac_services.case_set.name == "small"
