"""Background jobs: the Dash background-callback manager and the job records the page trusts.

Dash's background callbacks are only the plumbing that starts a job and polls it. What a job
computes goes to the tlac_core store (through services); what the page believes about a job
comes from a small JSON record per job, written atomically under ``<jobs dir>/status/``:

``state``      queued -> running -> done | failed | cancelled | timeout
``pid``        the worker's process id and ``pid_started`` its creation time (PID reuse check)
``heartbeat``  refreshed every second by a thread of the worker
``done/total`` cases finished / in all (the same numbers the progress bar shows); fractions of
               cases come from inside the simulation (the runner's per-step reports)
``first_progress`` [time, done] of the last report before the cases moved (the page's ETA is
               measured from it: the workers' start-up is not taken for the simulation's rate)

Why: a worker killed mid-run (OOM, ``kill -9``) writes nothing, and Dash shows that exactly
like a cancel (no update). :meth:`JobRecords.check`, polled by the page, sees a "running" job
whose process is gone and marks it *failed* (unless Cancel was pressed, then *cancelled*).

Limits: :meth:`JobRecords.create` refuses a job while ``max_jobs`` others are active (a file
lock makes the check-and-create atomic across threads and processes); every job has a
wall-clock limit, enforced in the worker (the progress callback raises) and, for a worker that
stops reporting, by the poller (it kills the process after a grace period).

Managers: a :class:`dash.DiskcacheManager` (one forked process per job) on a diskcache in an
owner-only (0700) directory, or a :class:`dash.CeleryManager` when a broker URL is configured
(celery is imported only then). The Dash cache is never the results store.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import os
import re
import signal
import socket
import tempfile
import threading
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import psutil

__all__ = ["JobRecords", "JobRefused", "JobTaken", "JobCancelled", "JobTimeout", "JobFailed", "make_manager",
           "jobs_dir", "run_job", "ACTIVE", "TERMINAL"]

log = logging.getLogger("tlac.app.jobs")

ACTIVE = ("queued", "running")
TERMINAL = ("done", "failed", "cancelled", "timeout")
_ID = re.compile(r"[0-9a-f]{32}")

#: A running job whose process is gone is declared failed after this many seconds (time for a
#: Cancel that killed it to be recorded first).
DEAD_GRACE_S = 2.0
#: A job not started by a worker within this time is failed (no worker, broker down).
QUEUE_TIMEOUT_S = 120.0
#: Without a local process to look at (Celery on another host), a heartbeat older than this
#: means the worker is gone.
HEARTBEAT_STALE_S = 30.0
#: The poller kills a job this long after its wall-clock limit (the worker did not stop itself).
TIMEOUT_GRACE_S = 10.0
#: Finished records older than this are removed when the app starts.
KEEP_RECORDS_S = 7 * 86400.0


class JobRefused(Exception):
    """A job was not started (another is running, or the input is invalid); the text says why."""


class JobTaken(Exception):
    """The job was started before (by an earlier call of the same request); nothing to do."""


class JobCancelled(Exception):
    """Raised inside a worker when Cancel was pressed (cooperative stop)."""


class JobTimeout(Exception):
    """Raised inside a worker when the job's wall-clock limit is reached."""


class JobFailed(Exception):
    """The job could not finish; the text says why."""


def _owner_only_dir(path: Path) -> Path:
    """``path`` created (or checked) as a directory only its owner can enter (mode 0700)."""
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = path.stat()
    if st.st_uid != os.getuid():
        raise PermissionError(f"{path} belongs to another user; the job cache must be owner-only")
    if st.st_mode & 0o077:
        os.chmod(path, 0o700)
    return path


def jobs_dir(cache_dir: Path) -> Path:
    """The owner-only job directory ``<cache_dir>/jobs`` (a private temporary one when the
    cache dir is not writable, e.g. a read-only shipped store)."""
    try:
        return _owner_only_dir(Path(cache_dir) / "jobs")
    except OSError as exc:
        tmp = Path(tempfile.mkdtemp(prefix="tlac-app-jobs-"))
        log.warning("job directory under %s not usable (%s); using %s", cache_dir, exc, tmp)
        return tmp


def _now() -> float:
    return time.time()


def _process_started(pid: int) -> float | None:
    try:
        p = psutil.Process(pid)
        if p.status() == psutil.STATUS_ZOMBIE:
            return None
        return p.create_time()
    except (psutil.NoSuchProcess, psutil.AccessDenied, ValueError):
        return None


class JobRecords:
    """The job records of one app (a JSON file per job); see the module docstring."""

    def __init__(self, root: Path, *, max_jobs: int = 1, timeout_s: float = 3600.0):
        self.root = _owner_only_dir(Path(root))
        self.max_jobs = int(max_jobs)
        self.timeout_s = float(timeout_s)
        self.host = socket.gethostname()
        self._lock, self._lock_pid = threading.Lock(), os.getpid()

    # ------------------------------------------------------------------ files
    def _path(self, job_id: str) -> Path:
        if not isinstance(job_id, str) or not _ID.fullmatch(job_id):
            raise ValueError(f"not a job id: {str(job_id)[:40]!r}")
        return self.root / f"{job_id}.json"

    @contextlib.contextmanager
    def _locked(self):
        if self._lock_pid != os.getpid():
            # a forked job process inherits this lock in whatever state a server thread (a page's
            # poll) held it at the fork: held, it would block the job's start() forever (the job
            # stays queued, the page waits for an outcome that never comes)
            self._lock, self._lock_pid = threading.Lock(), os.getpid()
        with self._lock, open(self.root / ".lock", "a+") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def read(self, job_id: str) -> dict | None:
        try:
            return json.loads(self._path(job_id).read_text(encoding="utf-8"))
        except (FileNotFoundError, json.JSONDecodeError, ValueError):
            return None

    def _write(self, rec: dict) -> None:
        path = self._path(rec["id"])
        tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
        tmp.write_text(json.dumps(rec, sort_keys=True), encoding="utf-8")
        os.replace(tmp, path)

    def update(self, job_id: str, **fields) -> dict | None:
        """Merge ``fields`` into the record (a terminal state is never left)."""
        with self._locked():
            rec = self.read(job_id)
            if rec is None:
                return None
            if rec.get("state") in TERMINAL and fields.get("state") not in (None, rec["state"]):
                fields = {k: v for k, v in fields.items() if k not in ("state", "message", "finished")}
            rec.update(fields)
            self._write(rec)
            return rec

    def records(self) -> list[dict]:
        out = []
        for p in self.root.glob("*.json"):
            if _ID.fullmatch(p.stem):
                rec = self.read(p.stem)
                if rec is not None:
                    out.append(rec)
        return sorted(out, key=lambda r: r.get("created", 0.0))

    # ------------------------------------------------------------------ life cycle
    def create(self, kind: str, payload: dict | None = None, *, owner: str = "") -> dict:
        """A new queued job record; raises JobRefused while ``max_jobs`` jobs are active."""
        with self._locked():
            active = [r for r in self.records() if r.get("state") in ACTIVE]
            active = [r for r in (self._checked(r) for r in active) if r.get("state") in ACTIVE]
            if len(active) >= self.max_jobs:
                raise JobRefused(self.refusal(active))
            rec = {"id": uuid.uuid4().hex, "kind": kind, "state": "queued", "created": _now(), "payload": payload or {},
                   "owner": owner, "done": 0.0, "total": 0, "message": "", "cancel_requested": False,
                   "timeout_s": self.timeout_s}
            self._write(rec)
            return rec

    def refusal(self, active: list[dict]) -> str:
        r = active[0]
        what = "building the baseline runs" if r.get("kind") == "baseline" else "a closed-loop run"
        age = _now() - r.get("created", _now())
        progress = f", {r.get('done', 0):.0f}/{r.get('total', 0)} cases" if r.get("total") else ""
        limit = f"at most {self.max_jobs} job{'s' if self.max_jobs > 1 else ''} at a time"
        return (f"Not started: {what} is already running (started {age:.0f} s ago{progress}); this app runs "
                f"{limit}. Press Run again when it has finished (this message clears then); the page that "
                "started it can cancel it.")

    def start(self, job_id: str) -> dict:
        """Mark the queued job running in this process (called by the worker). Only a queued job
        starts: a page reloaded mid-run gets its job request back from session storage, and Dash
        calls the background callback with it again (JobTaken: that second call does nothing)."""
        pid = os.getpid()
        with self._locked():
            rec = self.read(job_id)
            if rec is None:
                raise JobFailed(f"job {job_id[:8]} has no record")
            if rec.get("state") == "cancelled":
                raise JobCancelled()
            if rec.get("state") != "queued":
                raise JobTaken(f"job {job_id[:8]} is {rec.get('state')}")
            rec.update(state="running", pid=pid, pid_started=_process_started(pid), host=self.host, started=_now(),
                       heartbeat=_now())
            self._write(rec)
        return rec

    def finish(self, job_id: str, state: str, message: str = "", **fields) -> dict | None:
        rec = self.update(job_id, state=state, message=message, finished=_now(), **fields)
        if state in ("done", "cancelled", "failed", "timeout"):
            self.touch_store_version()  # a job that stops early still stored the cases it finished
        return rec

    def touch_store_version(self) -> None:
        """Record that the store may hold new runs (pages refresh their views)."""
        tmp = self.root / f".store_version.{uuid.uuid4().hex}.tmp"
        tmp.write_text(repr(_now()), encoding="utf-8")
        os.replace(tmp, self.root / ".store_version")

    def store_version(self) -> float:
        """When a job last ended (0 before any)."""
        try:
            return float((self.root / ".store_version").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return 0.0

    def request_cancel(self, job_id: str) -> dict | None:
        """Cancel pressed: the worker stops at its next progress report (Dash also kills it)."""
        rec = self.update(job_id, cancel_requested=True)
        if rec is not None and rec.get("state") == "queued":
            rec = self.finish(job_id, "cancelled", "cancelled before it started")
        return rec

    # ------------------------------------------------------------------ watching
    def _alive(self, rec: dict) -> bool:
        pid = rec.get("pid")
        if pid and rec.get("host") == self.host:
            started = _process_started(int(pid))
            return started is not None and (rec.get("pid_started") is None
                                            or abs(started - rec["pid_started"]) < 1.0)
        return _now() - float(rec.get("heartbeat") or 0.0) < HEARTBEAT_STALE_S

    def _kill(self, rec: dict) -> None:
        pid = rec.get("pid")
        if not pid or rec.get("host") != self.host:
            return
        started = _process_started(int(pid))
        if started is None or (rec.get("pid_started") and abs(started - rec["pid_started"]) >= 1.0):
            return  # gone, or the pid now names another process
        try:
            proc = psutil.Process(int(pid))
            for child in proc.children(recursive=True):
                child.kill()
            proc.kill()
        except psutil.Error:
            pass

    def _checked(self, rec: dict) -> dict:
        """``rec`` with its state corrected from what can be observed (dead worker, timeout)."""
        state, now = rec.get("state"), _now()
        if state == "queued" and now - rec.get("created", now) > QUEUE_TIMEOUT_S:
            return self._fail(rec, "failed", f"no worker started the job within {QUEUE_TIMEOUT_S:.0f} s")
        if state != "running":
            return rec
        started = float(rec.get("started") or now)
        limit = float(rec.get("timeout_s") or self.timeout_s)
        if not self._alive(rec):
            if rec.get("cancel_requested"):
                return self._fail(rec, "cancelled", "cancelled")
            dead_since = rec.get("dead_since")
            if dead_since is None:
                self._write({**rec, "dead_since": now})
                return {**rec, "dead_since": now}
            if now - dead_since >= DEAD_GRACE_S:
                return self._fail(rec, "failed", "the worker process ended without a result (killed or "
                                  "crashed, e.g. out of memory); cases finished before are kept in the store")
            return rec
        if now - started > limit + TIMEOUT_GRACE_S:
            self._kill(rec)
            return self._fail(rec, "timeout", f"stopped: the wall-clock limit of {limit:.0f} s was reached")
        return rec

    def _fail(self, rec: dict, state: str, message: str) -> dict:
        rec = {**rec, "state": state, "message": message, "finished": _now()}
        self._write(rec)
        self.touch_store_version()
        return rec

    def check(self, job_id: str) -> dict | None:
        """The record of ``job_id`` with dead workers and timeouts detected (the page's poll)."""
        with self._locked():
            rec = self.read(job_id)
            return None if rec is None else self._checked(rec)

    def active(self) -> list[dict]:
        """The active jobs of this app (after checking each)."""
        with self._locked():
            return [r for r in (self._checked(r) for r in self.records() if r.get("state") in ACTIVE)
                    if r.get("state") in ACTIVE]

    def shutdown(self) -> int:
        """The server is stopping: kill the jobs it forked (they would outlive it, keep its port
        busy and never be shown) and record them as failed; returns how many."""
        me, n = os.getpid(), 0
        try:
            children = {p.pid for p in psutil.Process(me).children(recursive=True)}
        except psutil.Error:
            children = set()
        with self._locked():
            for rec in self.records():
                if rec.get("state") == "running" and rec.get("host") == self.host and rec.get("pid") in children:
                    self._kill(rec)
                    self._fail(rec, "failed", "the server stopped while the job ran; finished cases are kept")
                    n += 1
        return n

    def sweep(self, max_age_s: float = KEEP_RECORDS_S) -> int:
        """Remove finished records older than ``max_age_s`` and mark jobs of a previous server
        run that are no longer alive; returns how many were removed."""
        removed = 0
        with self._locked():
            for rec in self.records():
                rec = self._checked(rec) if rec.get("state") in ACTIVE else rec
                if rec.get("state") in TERMINAL and _now() - float(rec.get("finished") or 0) > max_age_s:
                    with contextlib.suppress(OSError):
                        self._path(rec["id"]).unlink()
                        removed += 1
        return removed


class _Heartbeat(threading.Thread):
    """Keeps the record's heartbeat and enforces the wall-clock limit between progress reports:
    at ``deadline`` it signals the main thread (SIGALRM, see run_job), so a job that has not
    reported yet (e.g. pool workers still compiling numba kernels on a cold cache) stops with its
    timeout instead of running on until the page's watchdog kills it without a result. It signals
    the same way when the record says Cancel was pressed (``cancelled`` set): a page reloaded
    mid-run cancels through the record only (Dash's own cancel is bound to the page that started
    the job), and the work may be between progress reports (preparing the supervisor)."""

    def __init__(self, records: JobRecords, job_id: str, interval: float = 1.0, deadline: float | None = None):
        super().__init__(daemon=True, name=f"tlac-job-heartbeat-{job_id[:8]}")
        self.records, self.job_id, self.interval = records, job_id, interval
        self.deadline, self.fired, self.cancelled = deadline, False, False
        self.stop_event = threading.Event()

    def run(self) -> None:
        while not self.stop_event.wait(self.interval):
            rec = None
            with contextlib.suppress(OSError):
                rec = self.records.update(self.job_id, heartbeat=_now())
            if self.deadline is None or self.fired:
                continue
            if rec is not None and rec.get("cancel_requested"):
                self.cancelled = True
            if self.cancelled or _now() > self.deadline:
                self.fired = True
                with contextlib.suppress(OSError, ValueError):
                    signal.pthread_kill(threading.main_thread().ident, signal.SIGALRM)

    def stop(self) -> None:
        self.stop_event.set()


def run_job(records: JobRecords, job_id: str, work: Callable[[Callable[[float, int], None]], dict],
            set_progress: Callable[[tuple], None] | None = None, *, report_every_s: float = 0.25) -> dict:
    """Run ``work(progress)`` as job ``job_id`` (in the worker): mark it running, keep its
    heartbeat, report progress to the record and to ``set_progress((done, total, text))``, stop
    it when Cancel is pressed or the wall-clock limit is reached, and record how it ended.

    Returns ``{"job", "state": "done", ...work's result}`` or ``{"job", "state": "cancelled"}``;
    raises JobFailed (with the reason) for a failure or a timeout."""
    try:
        rec = records.start(job_id)
    except JobCancelled:
        return {"job": job_id, "state": "cancelled"}
    t0 = float(rec["started"])
    limit = float(rec.get("timeout_s") or records.timeout_s)
    in_main = threading.current_thread() is threading.main_thread()
    previous = None
    beat = _Heartbeat(records, job_id, deadline=t0 + limit if in_main else None)
    if in_main:  # the heartbeat's SIGALRM (deadline, cancel) raises wherever the work is

        def on_alarm(_signum, _frame):
            if beat.cancelled:
                raise JobCancelled()
            raise JobTimeout(f"stopped: the wall-clock limit of {limit:.0f} s was reached "
                             "before the job reported progress")
        previous = signal.signal(signal.SIGALRM, on_alarm)
    beat.start()
    last = [0.0]
    first: list = []

    def progress(done: float, total: int) -> None:
        now = _now()
        if now - t0 > limit:
            raise JobTimeout(f"stopped: the wall-clock limit of {limit:.0f} s was reached "
                             f"after {done:.1f} of {total} cases")
        if now - last[0] < report_every_s and done < total:
            return
        last[0] = now
        if not first or done <= first[1]:  # the last report before the cases moved: the ETA's origin
            first[:] = [now, float(done)]
        rec = records.update(job_id, done=float(done), total=int(total), heartbeat=now, first_progress=first)
        if rec is not None and rec.get("cancel_requested"):
            raise JobCancelled()
        if set_progress is not None:
            set_progress((f"{done:.2f}", str(max(int(total), 1)), f"{done:.1f} / {total} cases"))

    try:
        result = work(progress)
    except JobCancelled:
        records.finish(job_id, "cancelled", "cancelled")
        return {"job": job_id, "state": "cancelled"}
    except JobTimeout as exc:
        records.finish(job_id, "timeout", str(exc))
        raise JobFailed(str(exc)) from None
    except BaseException as exc:
        rec = records.read(job_id) or {}
        if rec.get("cancel_requested"):  # e.g. a Celery worker terminated by Cancel
            records.finish(job_id, "cancelled", "cancelled")
            raise
        text = f"{type(exc).__name__}: {exc}" if not str(exc).startswith(type(exc).__name__) else str(exc)
        records.finish(job_id, "failed", text)
        raise
    finally:
        if in_main:
            signal.signal(signal.SIGALRM, signal.SIG_IGN)  # a deadline just missed must not hit what follows
        beat.stop()
        beat.join(timeout=5.0)
        if in_main and not beat.is_alive():
            signal.signal(signal.SIGALRM, previous if previous is not None else signal.SIG_DFL)
    records.finish(job_id, "done", "", result=result)
    return {"job": job_id, "state": "done", **result}


def make_manager(settings, root: Path) -> tuple[Any, Any]:
    """(background-callback manager, celery app or None) for ``settings``."""
    if settings.manager_kind == "celery":
        try:
            from celery import Celery
        except ImportError:
            raise RuntimeError("TLAC_APP_CELERY_BROKER is set but celery is not installed: "
                               "pip install 'tlac[celery]' (or unset it for the built-in manager)") from None
        from dash import CeleryManager

        celery_app = Celery("tlac_app", broker=settings.celery_broker,
                            backend=settings.celery_backend or settings.celery_broker)
        celery_app.conf.update(task_serializer="json", result_serializer="json", accept_content=["json"],
                               result_expires=3600, worker_prefetch_multiplier=1, task_acks_late=False)
        return CeleryManager(celery_app, expire=3600), celery_app
    import diskcache
    from dash import DiskcacheManager

    cache_root = _owner_only_dir(root / "dash")
    try:
        cache = diskcache.Cache(str(cache_root), size_limit=2**30)
        cache.check()  # a damaged cache (copied folder, killed writer) would fail every poll
    except Exception as exc:  # sqlite3.DatabaseError and friends: the cache is only plumbing
        log.warning("job cache %s unusable (%s); starting a new one", cache_root, exc)
        aside = cache_root.with_name(f"dash-broken-{int(_now())}")
        os.replace(cache_root, aside)
        cache = diskcache.Cache(str(_owner_only_dir(root / "dash")), size_limit=2**30)
    return DiskcacheManager(cache, expire=24 * 3600), None
