"""Fixtures of the dashboard tests: a small case set whose baseline runs are built once per
session into a temporary store, clones of that store per test module (results written by one
module never leak into another), the live ``tlac app`` server for the browser tests, and the
Playwright launch arguments for Debian's Chromium (no ``playwright install``).

The small set: NTM and ETM at 12 and 14 m/s, seeds 1 and 2, direction 0, 200 s with a 50 s
transient (8 cases, about 10 s to build with the turbulence boxes); its held-out threshold set
the same with seed 101 only (4 cases, the app's default thresholds are fitted on them); TLAC
parameters with a 30 s short and 120 s long buffer so both buffers fill within the runs.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from types import SimpleNamespace

import pytest

from tests.support import stop_process_tree
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import dump_toml
from tlac_core.simulation.cases import CaseSet
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.runs import ensure_runs

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run"]

SMALL_SET = CaseSet(name="small", models=("NTM", "ETM"), wind_speeds=(12.0, 14.0), seeds=(1, 2),
                    directions=(0.0,), duration=200.0, transient=50.0)
#: the held-out threshold set of the app tests (seeds disjoint from SMALL_SET's)
SMALL_THRESHOLD_SET = CaseSet(name="small-threshold", models=("NTM", "ETM"), wind_speeds=(12.0, 14.0), seeds=(101,),
                              directions=(0.0,), duration=200.0, transient=50.0)
#: TLAC parameters whose buffers fill within the small set's 150 s of post-transient time
PARAMS = TlacParams(t_bs=30.0, t_bl=120.0)


@pytest.fixture(scope="session")
def small_env(tmp_path_factory):
    """A store with the baseline runs of SMALL_SET and SMALL_THRESHOLD_SET (built once), and the
    sets' TOML files (the threshold set's is found by :func:`threshold_file_of`)."""
    root = tmp_path_factory.mktemp("tlac-app")
    cache = root / "cache"
    set_file = root / "small.toml"
    set_file.write_text(dump_toml(SMALL_SET), encoding="utf-8")
    thr_file = threshold_file_of(set_file)
    thr_file.write_text(dump_toml(SMALL_THRESHOLD_SET), encoding="utf-8")
    store = Store(cache)
    ensure_runs(store, default_setup(), SMALL_THRESHOLD_SET.cases(), cache_dir=cache)
    ensure_runs(store, default_setup(), SMALL_SET.cases(), cache_dir=cache)
    return SimpleNamespace(root=root, cache=cache, set_file=set_file, thr_file=thr_file, case_set=SMALL_SET,
                           threshold_set=SMALL_THRESHOLD_SET, params=PARAMS)


def threshold_file_of(set_file: Path) -> Path:
    """The held-out threshold set's TOML next to a case set's (``small.toml``: ``small-threshold.toml``)."""
    return Path(set_file).with_name(f"{Path(set_file).stem}-threshold.toml")


def clone_store(src: Path, dst: Path) -> Path:
    """A copy of the store at ``src`` (its entries), sharing the turbulence-box and table caches."""
    dst.mkdir(parents=True)
    for name in ("FORMAT", "manifest.json", "manifest.log"):
        if (src / name).exists():
            shutil.copy2(src / name, dst / name)
    shutil.copytree(src / "objects", dst / "objects")
    for name in ("wind", "tables"):
        if (src / name).exists():
            os.symlink(src / name, dst / name)
    return dst


@pytest.fixture(scope="module")
def env(small_env, tmp_path_factory):
    """This module's own copy of the small store (baseline runs only, at the start)."""
    cache = clone_store(small_env.cache, tmp_path_factory.mktemp("store") / "cache")
    return SimpleNamespace(**{**vars(small_env), "cache": cache})


@pytest.fixture
def fresh_store(env, tmp_path):
    """A test's own copy of the module's store."""
    return clone_store(env.cache, tmp_path / "fresh-cache")


# ----------------------------------------------------------------------------- live server
@pytest.fixture(scope="module")
def actx(env, tmp_path_factory):
    """The app's context on the small store (services, job records, settings), without a server."""
    from app.jobs import JobRecords
    from app.services import Services
    from app.settings import AppSettings
    from app.views import AppContext

    svc = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)
    records = JobRecords(tmp_path_factory.mktemp("jobs") / "status", max_jobs=1, timeout_s=600)
    settings = AppSettings(cache_dir=env.cache, case_set=str(env.set_file), threshold_set=str(env.thr_file),
                           warm_up=False)
    return AppContext(svc=svc, records=records, settings=settings, uid="test")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_app(cache: Path, set_file: Path, log: Path, *extra: str, timeout: float = 60.0):
    """``tlac app`` as a subprocess on a free loopback port; returns (process, url)."""
    port = free_port()
    env = {**os.environ, "BROWSER_PATH": CHROMIUM, "CHOREO_PROXY_SERVER": "http://127.0.0.1:9"}
    env.pop("TLAC_CACHE_DIR", None)
    # this checkout's code (``python -m`` from its root), not whatever the ``tlac`` script of the
    # environment was installed from (another worktree's, with an editable install)
    tlac = [sys.executable, "-m", "tlac_core.cli"]
    cmd = [*tlac, "app", "--host", "127.0.0.1", "--port", str(port), "--cache-dir", str(cache),
           "--set", str(set_file), "--threshold-set", str(threshold_file_of(set_file)), *extra]
    out = open(log, "w")  # noqa: SIM115 - closed with the process
    proc = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT, cwd=Path(__file__).resolve().parents[2])
    url, deadline = f"http://127.0.0.1:{port}/", time.time() + timeout
    while True:
        try:
            urllib.request.urlopen(url, timeout=1).read()
            return proc, url
        except OSError:
            if time.time() > deadline or proc.poll() is not None:
                stop_app(proc)
                raise RuntimeError(f"tlac app did not start:\n{log.read_text()}") from None
            time.sleep(0.2)


stop_app = stop_process_tree


@pytest.fixture
def start_server():
    """Start ``tlac app`` servers in a test: ``start_server(cache, set_file, log) -> url``;
    all are stopped (with their children) at the end of the test."""
    started = []

    def start(cache: Path, set_file: Path, log: Path, *extra: str) -> str:
        proc, url = start_app(cache, set_file, log, *extra)
        started.append(proc)
        return url

    yield start
    for proc in started:
        stop_app(proc)


@pytest.fixture(scope="module")
def live_app(env, tmp_path_factory):
    """``tlac app`` on this module's store; yields (url, cache dir)."""
    log = tmp_path_factory.mktemp("log") / "server.log"
    proc, url = start_app(env.cache, env.set_file, log)
    try:
        yield SimpleNamespace(url=url, cache=env.cache, log=log, proc=proc)
    finally:
        stop_app(proc)


# ----------------------------------------------------------------------------- playwright
@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    if not Path(CHROMIUM).exists():
        pytest.skip(f"browser tests need Debian's Chromium at {CHROMIUM} (apt-get install chromium)")
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "headless": True, "args": CHROMIUM_FLAGS}


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args):
    return {**browser_context_args, "viewport": {"width": 1500, "height": 1000}, "accept_downloads": True}
