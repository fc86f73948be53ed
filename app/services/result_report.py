"""The result strip's report, computed once per parameter set and read by the page.

The strip shows the evaluated report of a set's closed-loop runs (tlac_core's tlac_report with
its 90 % paired-seed bootstrap intervals, ``n_boot`` resamples: 10-40 s on this 2-core machine).
It is computed once per set, after the runs, in a report process of the server
(:func:`request_report`, started by the page's first look at a set whose runs are all stored,
however they were made: a Run job, ``tlac simulate`` on the command line, an older app), and
stored as JSON under ``<store>/reports/``; the page polls until it is there and from then on only
reads it (:func:`read_report`). The Run job itself ends when the runs are stored, so it takes as
long as ``tlac simulate`` of the same set. The file name holds everything the report depends on
(the TLAC setup, the baseline setup, the case set, the threshold seeds, ``n_boot``), so a file is
never read for another set; a store that cannot be written keeps reports in this process only.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import threading
import uuid
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from app.services.errors import BaselineMissing
from tlac_core.schema import ConfigError
from tlac_core.simulation.runner import process_pool
from tlac_core.store import StoreError

__all__ = ["REPORT_DIR", "report_file", "read_report", "finish_report", "request_report", "wait_for_reports",
           "READY", "COMPUTING", "NOT_RUN", "FAILED"]

log = logging.getLogger("tlac.app")

REPORT_DIR = "reports"
FORMAT = 1  #: bump when the stored report's meaning changes
READY, COMPUTING, NOT_RUN, FAILED = "ready", "computing", "not run", "failed"

_lock = threading.Lock()
_threads: dict[str, threading.Thread] = {}
_pool: ProcessPoolExecutor | None = None
started: list[str] = []  #: the report files whose computation this process started, in order
_memory: dict[str, dict] = {}  #: reports of a store that cannot be written, per file name
_failed: dict[str, str] = {}  #: why a background computation failed (not retried in this process)


def report_file(svc, params, mode: str) -> Path:
    """The report file of ``params`` with thresholds ``mode`` (whether or not it exists)."""
    setup = svc.setup_digest(params, mode)
    spec = {"format": FORMAT, "setup": setup, "baseline": svc.setup.digest, "cases": svc.case_labels(),
            "threshold_mode": mode, "threshold_seeds": svc.threshold_seeds(mode), "n_boot": svc.n_boot,
            "turbine_class": svc.case_set.turbine_class}
    digest = hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]
    return Path(svc.cache_dir) / REPORT_DIR / f"{setup}-{digest}.json"


def read_report(svc, params, mode: str) -> dict | None:
    """The stored report of ``params`` (None when it was not computed yet); cheap."""
    path = report_file(svc, params, mode)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return _memory.get(path.name)
    except (OSError, ValueError) as err:  # a damaged file is computed again
        log.warning("result report %s unreadable (%s)", path, err)
        return None


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")


def finish_report(svc, params, mode: str) -> dict | None:
    """Compute the report of the stored closed-loop runs of ``params`` and store it; None when
    the runs are not all stored."""
    report = svc.report(params, mode, intervals=True)
    if report is None:
        return None
    path = report_file(svc, params, mode)
    text = json.dumps(report, default=_plain, sort_keys=True)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as err:  # a read-only store: this process keeps it
        log.warning("result report not stored at %s (%s); kept in memory", path, err)
        _memory[path.name] = json.loads(text)
    return json.loads(text)  # exactly what a reader of the file gets


def _compute(init: tuple, params, mode: str) -> tuple[str, object]:
    """Task of the report process: ("ok", the report or None) of ``params`` from services built
    as the server's were (``init``: Services.init_args), or ("failed", why)."""
    from app.services.data import Services

    cache_dir, case_set, threshold_set, n_boot = init
    try:
        svc = Services(cache_dir, case_set, threshold_set=threshold_set, n_boot=n_boot)
        return "ok", finish_report(svc, params, mode)
    except (BaselineMissing, ConfigError, StoreError) as err:
        return "failed", str(err)


def _report_process() -> ProcessPoolExecutor:
    """The one process (spawned on first use) that computes reports, one after another: the
    bootstrap holds the GIL for tens of seconds, which in a server thread stalled the page's
    callbacks (History took over 30 s after two Runs)."""
    global _pool
    with _lock:
        if _pool is None:
            _pool = process_pool(1)  # (its worker ends when the server is killed)
        return _pool


def request_report(svc, params, mode: str) -> tuple[str, str]:
    """(state, detail): READY when the report is stored; NOT_RUN when the closed-loop runs are
    not all stored; FAILED (detail: why) when its computation failed in this process; else
    COMPUTING, with one background computation per report started (in the report process,
    watched by a thread of this one)."""
    if read_report(svc, params, mode) is not None:
        return READY, ""
    if svc.closed_loop_status(params, mode)[0]:
        return NOT_RUN, ""
    path = report_file(svc, params, mode)
    name = path.name
    if name in _failed:
        return FAILED, _failed[name]

    def work():
        try:
            state, value = _report_process().submit(_compute, svc.init_args, params, mode).result()
            if state == "failed":
                _failed[name] = str(value)
            elif value is not None and not path.is_file():  # a read-only store: keep it here
                _memory[name] = value
        except Exception as err:  # a bug or a killed process: say so on the page instead of computing forever
            log.exception("result report %s failed", name)
            _failed[name] = f"{type(err).__name__}: {err}"
        finally:
            with _lock:
                _threads.pop(name, None)

    with _lock:
        if name not in _threads:
            started.append(name)
            _threads[name] = threading.Thread(target=work, name=f"tlac-report-{name[:12]}", daemon=True)
            _threads[name].start()
    return COMPUTING, ""


def wait_for_reports(timeout: float | None = None) -> None:
    """Wait for the background computations under way (tests, shutdown)."""
    with _lock:
        threads = list(_threads.values())
    for t in threads:
        t.join(timeout)
