"""The dashboard's settings: where it serves, which store and case set it shows, job limits.

Built from the ``tlac app`` options (:func:`AppSettings.from_args`) or, for a WSGI server
(``gunicorn 'app.main:server'``) and Celery workers, from the environment
(:func:`AppSettings.from_env`). The environment never moves the server off loopback: only an
explicit ``--host`` does, and debug mode is refused on a non-loopback host.

Environment (all optional):

=========================  =================================================================
``TLAC_CACHE_DIR``         results store and caches (default: the project's ``cached_runs/``)
``TLAC_APP_SET``           ``reference`` or a case-matrix TOML file
``TLAC_APP_THRESHOLD_SET`` case-matrix TOML of the held-out threshold set (default: tlac_core's
                          threshold set of the case set, seeds 101 up, as ``tlac report tlac``)
``TLAC_APP_MAX_JOBS``      closed-loop jobs running at once in this app (default 1)
``TLAC_APP_JOB_TIMEOUT``   wall-clock limit of one job [s] (default 3600)
``TLAC_APP_JOB_WORKERS``   worker processes of one closed-loop job (default: the machine's cores,
                           at most 64: a process pool whose tasks report their time steps; 1: in
                           the job's own process)
``TLAC_APP_CELERY_BROKER`` a Redis URL: run jobs on Celery workers instead of forked processes
``TLAC_APP_CELERY_BACKEND`` result backend URL (default: the broker URL)
``TLAC_APP_WARM_UP``       0: compute nothing ahead at start (default 1: the first view's
                           results, then the other tabs' and the image renderer, in a thread)
``TLAC_APP_SECRET_KEY``    Flask secret (signs Dash's job handles; set it when several
                           server processes share one cache)
=========================  =================================================================
"""

from __future__ import annotations

import dataclasses
import ipaddress
import os
from pathlib import Path

#: Worker processes of a closed-loop job: the machine's cores (as ``tlac simulate``), capped at 64.
DEFAULT_JOB_WORKERS = max(1, min(64, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                                 else os.cpu_count() or 1))

__all__ = ["AppSettings", "SettingsError", "is_loopback", "UPLOAD_MAX_BYTES"]

#: Largest parameter file accepted by the upload control [bytes] (a TLAC TOML is < 1 KiB).
UPLOAD_MAX_BYTES = 64 * 1024
#: Largest HTTP request body the server reads (Flask MAX_CONTENT_LENGTH) [bytes]: callback JSON
#: and the base64 upload (4/3 of the file) fit well inside.
REQUEST_MAX_BYTES = 1024 * 1024


class SettingsError(ValueError):
    """A setting that cannot be used; the message names the option and what is allowed."""


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _int_env(name: str, default: int, lo: int, hi: int) -> int:
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    try:
        value = int(raw)
    except ValueError:
        raise SettingsError(f"{name}: got {raw!r}; allowed: an integer in {lo}..{hi}") from None
    if not lo <= value <= hi:
        raise SettingsError(f"{name}: got {value}; allowed: an integer in {lo}..{hi}")
    return value


@dataclasses.dataclass(frozen=True)
class AppSettings:
    """Everything the app needs to start. ``cache_dir`` None means tlac_core's default."""

    host: str = "127.0.0.1"
    port: int = 8050
    cache_dir: Path | None = None
    case_set: str = "reference"
    threshold_set: str | None = None  #: None: tlac_core's threshold set of ``case_set``
    debug: bool = False
    max_jobs: int = 1
    job_timeout_s: float = 3600.0
    job_workers: int = DEFAULT_JOB_WORKERS
    celery_broker: str | None = None
    celery_backend: str | None = None
    secret_key: str | None = None
    upload_max_bytes: int = UPLOAD_MAX_BYTES
    request_max_bytes: int = REQUEST_MAX_BYTES
    warm_up: bool = True  #: load the baseline runs and the first figures in a thread at start

    def __post_init__(self) -> None:
        if not 1 <= int(self.port) <= 65535:
            raise SettingsError(f"--port: got {self.port}; allowed: an integer in 1..65535")
        if self.debug and not is_loopback(self.host):
            raise SettingsError(f"--debug: refused with --host {self.host}; debug mode (an interactive "
                                "debugger in the browser) is allowed only on a loopback host (127.0.0.1)")
        if not 1 <= int(self.max_jobs) <= 64:
            raise SettingsError(f"--max-jobs: got {self.max_jobs}; allowed: an integer in 1..64")
        if not 1 <= int(self.job_workers) <= 64:
            raise SettingsError(f"--job-workers: got {self.job_workers}; allowed: an integer in 1..64")
        if not 1.0 <= float(self.job_timeout_s) <= 7 * 86400:
            raise SettingsError(f"--job-timeout: got {self.job_timeout_s}; allowed: 1..604800 s")

    @property
    def manager_kind(self) -> str:
        """``celery`` when a broker is configured, else ``diskcache``."""
        return "celery" if self.celery_broker else "diskcache"

    @classmethod
    def from_env(cls, **overrides) -> AppSettings:
        """Settings from the environment (see the module docstring); ``overrides`` win."""
        cache = os.environ.get("TLAC_CACHE_DIR")
        values = dict(
            cache_dir=Path(cache).expanduser() if cache else None,
            case_set=os.environ.get("TLAC_APP_SET") or "reference",
            threshold_set=os.environ.get("TLAC_APP_THRESHOLD_SET") or None,
            max_jobs=_int_env("TLAC_APP_MAX_JOBS", 1, 1, 64),
            job_timeout_s=float(_int_env("TLAC_APP_JOB_TIMEOUT", 3600, 1, 7 * 86400)),
            job_workers=_int_env("TLAC_APP_JOB_WORKERS", DEFAULT_JOB_WORKERS, 1, 64),
            celery_broker=os.environ.get("TLAC_APP_CELERY_BROKER") or None,
            celery_backend=os.environ.get("TLAC_APP_CELERY_BACKEND") or None,
            secret_key=os.environ.get("TLAC_APP_SECRET_KEY") or None,
            warm_up=_int_env("TLAC_APP_WARM_UP", 1, 0, 1) == 1,
        )
        values.update(overrides)
        return cls(**values)

    @classmethod
    def from_args(cls, args) -> AppSettings:
        """Settings from the parsed ``tlac app`` options over the environment."""
        overrides = {"host": args.host, "port": args.port, "debug": bool(args.debug)}
        if args.cache_dir is not None:
            overrides["cache_dir"] = Path(args.cache_dir).expanduser()
        if args.case_set is not None:
            overrides["case_set"] = args.case_set
        if getattr(args, "threshold_set", None) is not None:
            overrides["threshold_set"] = args.threshold_set
        if args.max_jobs is not None:
            overrides["max_jobs"] = args.max_jobs
        if args.job_timeout is not None:
            overrides["job_timeout_s"] = args.job_timeout
        if getattr(args, "job_workers", None) is not None:
            overrides["job_workers"] = args.job_workers
        return cls.from_env(**overrides)
