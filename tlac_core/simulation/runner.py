"""Run cases on any ``concurrent.futures.Executor`` and keep their results in a store.

Cases already in the store are not recomputed. The missing ones are dealt into batches of at
most a fixed size in a fixed order (so the numbers do not depend on the executor: in-process, a
process pool, or Dask's ``Client.get_executor()``; a case's numbers do not depend on its batch
either), each batch runs as one task, and each finished case is written into the store
(idempotent: a task executed twice stores one result): by the task itself on a process pool of
this host, else by the parent process. Where the store is at hand (in-process, a pool of this
host), a baseline batch keeps its checkpoints and a TLAC batch resumes from its baseline runs'
(tlac_core/simulation/warm_start.py).

:func:`run_case_sets` runs several setups' case lists as one run over (setup x case): setups of
one :attr:`~tlac_core.simulation.setup.Setup.batch_key` (TLAC parameter sets on one baseline)
share batches, each case with its own setup's supervisor parameters and stored under its own
setup's key, so every entry is the one a separate run of that setup stores.

The store is passed in (any object with ``key_for``, ``keys_varying``, ``contains``, ``get``,
``put_many``, and optionally ``encoder``, a picklable function whose results ``put_many`` takes in
place of the arrays, and ``process_safe``, true when a pickled copy of it in another process of
this host puts into the same store; see tlac_core.store), so this layer never imports it.

Progress on an executor: each task writes its batch's time-step progress into a small file of a
private temporary directory (at most every :data:`TASK_REPORT_S`), and the parent, while it waits
for the batch it stores next, adds the running batches' fractions to the finished cases (every
:data:`POLL_S`). A task on another host (Dask) cannot reach that directory: it reports nothing
and the progress moves per finished batch, as before.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import contextlib
import itertools
import math
import multiprocessing
import os
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from tlac_core import _jit
from tlac_core.config import Case
from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError, to_dict
from tlac_core.simulation.batch import run_batch
from tlac_core.simulation.result import SimulationResult
from tlac_core.simulation.setup import Setup

__all__ = ["run_batch", "run_cases", "run_case_sets", "run_keys", "process_pool", "RunSummary", "DEFAULT_BATCH"]

#: Cases per task. Fixed, so that every executor runs the same batches.
DEFAULT_BATCH = 18

#: progress callback (cases done, cases in all); raising from it stops the run
CaseProgress = Callable[[float, int], None]

#: a task rewrites its progress file at most this often [s]
TASK_REPORT_S = 0.5
#: the parent reads the progress files this often while a batch runs [s]
POLL_S = 0.5


class _FileProgress:
    """Engine progress ``(steps done, steps)`` written as ``"done steps"`` into ``path`` (atomic
    rename, throttled); the first failure to write ends the reporting, never the task."""

    def __init__(self, path: str, every_s: float = TASK_REPORT_S):
        self.path, self.every_s, self.last, self.broken = path, every_s, -math.inf, False

    def __call__(self, k: int, n: int) -> None:
        now = time.monotonic()
        if self.broken or (now - self.last < self.every_s and k < n):
            return
        self.last = now
        tmp = f"{self.path}.{os.getpid()}.tmp"
        try:
            with open(tmp, "w", encoding="ascii") as fh:
                fh.write(f"{int(k)} {int(n)}")
            os.replace(tmp, self.path)
        except OSError:
            self.broken = True


def _read_fraction(path: str) -> float:
    """The fraction of its steps a task has reported in ``path`` (0 before its first report)."""
    try:
        with open(path, encoding="ascii") as fh:
            k, n = (int(v) for v in fh.read().split())
    except (OSError, ValueError):
        return 0.0
    return min(max(k / n, 0.0), 1.0) if n > 0 else 0.0


def _worker_ready() -> None:
    """Pool initializer. Unpickling it in a new process imports this module, the engine and the
    kernels' modules, and it imports numba (see :func:`process_pool`; tlac_core defers numba to
    its first kernel call, :mod:`tlac_core._jit`); and a watchdog ends the worker once its parent
    is gone (the pool of a killed job, e.g. a dashboard Cancel, would otherwise stay, idle, for ever).
    At the pool's shutdown the worker ends without the interpreter's teardown (:func:`_exit_now`).

    It also calls a compiled kernel: numba's first load of one initialises its lowering registries
    (about 0.6 s, scipy.linalg's import from its BLAS check among it), which the first batch
    would otherwise spend after its submit, and a TLAC run's parent fits its thresholds for a
    second or two before it submits."""
    _jit.activate()
    from tlac_core._hermite import hermite

    hermite(0.0, 0.0, 1.0, 0.0, 0.5)
    atexit.register(_exit_now)  # after numba's own handlers: it runs first, and they never do
    spawner = multiprocessing.parent_process()  # its pid was recorded at the spawn (the parent may be gone now)
    parent = spawner.pid if spawner is not None else os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, name="tlac-parent-watch", daemon=True).start()


def _exit_now() -> None:
    """A worker's exit once its pool has shut it down (an atexit handler): stdio flushed, then
    ``os._exit``. The teardown it skips (every module and object of numba, llvmlite and numpy
    freed; their exit handlers) took 0.25-0.5 s per worker, and the pool's shutdown, the end of
    every command, waits for its workers. A worker holds nothing to save at that point: its
    results are stored (each entry fsynced and renamed into place by its put) or back in the
    parent, and its progress files are written whole when reported."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(0)


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes, started now: each imports the simulation and numba
    (about 0.8 s) while the caller still sets up its run, instead of after its first submit."""
    ex = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=_worker_ready)
    for _ in range(workers):  # one process is spawned per submit that finds no idle worker
        ex.submit(int)
    return ex


def _batch_task(setup: Setup, cases: list[Case], cache_dir: str,
                setups: list[Setup] | None = None, progress_file: str | None = None,
                encoder: Callable[[dict], Any] | None = None, store=None,
                keys: list[str] | None = None,
                warm_keys: list[str] | None = None) -> tuple[list | None, dict, float, float]:
    """Executor task: run one batch, return per-case arrays (each passed through ``encoder``, the
    store's, when given), units, the wall time and the turbine-seconds resumed from baseline
    runs; with ``progress_file`` its step progress goes there (see the module docstring). With
    ``store`` (a store on this host) and the cases' ``keys``, the task puts the batch itself and
    returns None for the arrays; and a baseline batch keeps its checkpoints, a TLAC batch with its
    baseline runs' ``warm_keys`` resumes from theirs."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core per task
    res = _run_warm(setup, cases, cache_dir, _FileProgress(progress_file) if progress_file else None, setups, store,
                    keys, warm_keys)
    per_case = [{"time": res.time, **{k: v[i] for k, v in res.channels.items()}} for i in range(len(cases))]
    units = {k: list(v) for k, v in res.units.items()}
    if store is not None:
        store.put_many(_entries(list(zip(setups or [setup] * len(cases), cases, strict=True)), keys, per_case, units))
        return None, units, res.wall_time, res.resumed_steps * setup.sim.dt
    if encoder is not None:
        per_case = [encoder(arrays) for arrays in per_case]
    return per_case, units, res.wall_time, res.resumed_steps * setup.sim.dt


def _run_warm(setup, cases, cache, progress, setups, store, keys, warm_keys) -> SimulationResult:
    """:func:`run_batch` with warm starts where the store and the cache are at hand
    (tlac_core/simulation/warm_start.py): a baseline batch keeps its checkpoints under ``keys``;
    a TLAC batch whose cases' baseline runs (``warm_keys``) all have them resumes from them."""
    from tlac_core.simulation import warm_start

    capture = store is not None and keys is not None and _captures(setup)
    warm = None
    if store is not None and warm_keys is not None:
        checkpoints = [warm_start.load(cache, k) for k in warm_keys]
        if all(c is not None for c in checkpoints) and warm_start.compatible(checkpoints):
            def baseline_of(i: int):
                entry = store.get(warm_keys[i])
                names = {str(n) for n in checkpoints[i]["rec_names"]}
                return entry.arrays if entry is not None and names <= set(entry.arrays) else None
            warm = (checkpoints, baseline_of)
    res = run_batch(setup, cases, cache, progress, setups=setups, capture=capture, warm=warm)
    if capture:
        for key, arrays in zip(keys, res.checkpoints, strict=True):
            if arrays is not None:
                warm_start.save(cache, key, arrays)
    return res


def _captures(setup: Setup) -> bool:
    """True for the runs TLAC runs warm-start from: the compiled baseline composition."""
    from tlac_core.simulation.tlac_setup import TlacSetup

    return not isinstance(setup, TlacSetup) and setup.controller_stage == "baseline" and setup.compiled_stages


def _warm_keys(store, items: list[tuple[Setup, Case]], b: list[int]) -> list[str] | None:
    """The store keys of the baseline runs a TLAC batch ``b`` of ``items`` follows (None for other batches)."""
    from tlac_core.simulation.tlac_setup import TlacSetup

    if not all(isinstance(items[i][0], TlacSetup) and items[i][0].compiled_stages for i in b):
        return None
    out = [""] * len(b)
    by_setup: dict[int, list[int]] = {}
    for j, i in enumerate(b):
        by_setup.setdefault(id(items[i][0]), []).append(j)
    for js in by_setup.values():
        base = items[b[js[0]]][0].baseline
        for j, key in zip(js, run_keys(store, base, [items[b[j]][1] for j in js]), strict=True):
            out[j] = key
    return out


def _entries(pairs: list[tuple[Setup, Case]], keys: list[str], per_case: list, units: dict) -> list[tuple]:
    """The store's ``put_many`` entries ``(key, arrays, meta, summary, spec)`` of a batch's
    (setup, case) pairs."""
    entries = []
    for (setup, case), key, arrays in zip(pairs, keys, per_case, strict=True):
        # the setup's cached descriptor, not copies: put only encodes meta and spec
        spec = setup.key_spec(case, fresh=False)
        meta, summary = _meta(setup, case, units, spec)
        entries.append((key, arrays, meta, summary, spec))
    return entries


@dataclass
class RunSummary:
    """What :func:`run_cases` did."""

    cases: int
    computed: int
    from_store: int
    wall_s: float
    keys: list[str] = field(default_factory=list)  #: store key of every case, in input order
    simulated_s: float = 0.0  #: simulated turbine-seconds of the computed cases
    #: of those, the turbine-seconds a warm start took from baseline runs (tlac_core/simulation/warm_start.py)
    resumed_s: float = 0.0

    @property
    def turbine_s_per_wall_s(self) -> float:
        return self.simulated_s / self.wall_s if self.wall_s > 0 else math.inf

    def as_dict(self) -> dict[str, Any]:
        return {"cases": self.cases, "computed": self.computed, "from_store": self.from_store,
                "wall_s": round(self.wall_s, 3), "turbine_s_per_wall_s": round(self.turbine_s_per_wall_s, 1),
                "resumed_s": round(self.resumed_s, 1)}


def _meta(setup: Setup, case: Case, units: dict, spec: dict) -> tuple[dict, dict]:
    meta = {"units": units, "case": to_dict(case), "setup": spec["setup"], "dlc": case.dlc}
    summary = {
        "kind": "run", "controller": setup.controller_name, "setup": setup.digest, "model": case.model,
        "dlc": case.dlc, "wind_speed": case.wind_speed, "seed": case.seed,
        "direction_deg": round(math.degrees(case.direction), 6), "turbulence_class": case.turbulence_class,
        "duration": case.duration, "label": case.label,
    }
    return meta, summary


def run_cases(
    cases: Sequence[Case],
    setup: Setup,
    store,
    *,
    executor: Executor | None = None,
    cache_dir: str | os.PathLike | None = None,
    batch_size: int = DEFAULT_BATCH,
    progress: CaseProgress | None = None,
    time_limit: float | None = None,
) -> RunSummary:
    """Make sure every case of ``cases`` run with ``setup`` is in ``store``; compute the
    missing ones in batches on ``executor`` (default: in this process).

    Finished batches are stored as they complete, so an interrupted run (a killed worker:
    ``BrokenProcessPool``; ``time_limit`` [s] exceeded: ``TimeoutError``; a progress callback
    that raises) keeps them and a rerun computes only the rest.
    """
    cases = list(cases)
    if not cases:
        raise ConfigError("cases", 0, "at least one case")
    return _run_items([(setup, c) for c in cases], store, executor, cache_dir, batch_size, progress, time_limit)


def run_keys(store, setup: Setup, cases: Sequence[Case]) -> list[str]:
    """The keys of ``cases`` run with ``setup`` in ``store``: ``store.key_for(setup.key_spec(c))``
    of each, with the setup's part encoded once (a key costs a millisecond otherwise)."""
    return store.keys_varying(*setup.key_specs(cases))


def run_case_sets(
    jobs: Sequence[tuple[Setup, Sequence[Case]]],
    store,
    *,
    executor: Executor | None = None,
    cache_dir: str | os.PathLike | None = None,
    batch_size: int = DEFAULT_BATCH,
    progress: CaseProgress | None = None,
    time_limit: float | None = None,
) -> RunSummary:
    """:func:`run_cases` for several (setup, cases) jobs at once, as one run over (setup x case):
    the missing (setup, case) pairs of one batch key and duration are cut into shared batches in
    job order. Each pair is stored under ``setup.key_spec(case)``, what a separate
    :func:`run_cases` of that setup stores. The summary's keys are in job order."""
    items = [(setup, c) for setup, cases in jobs for c in cases]
    if not items:
        raise ConfigError("jobs", len(jobs), "at least one (setup, cases) job with a case")
    return _run_items(items, store, executor, cache_dir, batch_size, progress, time_limit)


def _run_items(items: list[tuple[Setup, Case]], store, executor, cache_dir, batch_size, progress,
               time_limit) -> RunSummary:
    started = time.perf_counter()

    def remaining() -> float | None:
        if time_limit is None:
            return None
        left = time_limit - (time.perf_counter() - started)
        if left <= 0:
            raise TimeoutError(f"the run exceeded its time limit of {time_limit:g} s")
        return left

    if batch_size < 1:
        raise ConfigError("batch_size", batch_size, ">= 1")
    cache = str(resolve_cache_dir(cache_dir if cache_dir is not None else getattr(store, "root", None)))
    for setup, c in items:  # fail before any work when a box cannot cover a case (deterministic cases need none)
        if not c.deterministic:
            setup.box.check_covers(c.wind_speed, c.duration, setup.turbine.rotor_diameter)
    by_setup: dict[int, list[int]] = {}
    for i, (setup, _) in enumerate(items):
        by_setup.setdefault(id(setup), []).append(i)
    keys = [""] * len(items)
    for idx in by_setup.values():
        for i, key in zip(idx, run_keys(store, items[idx[0]][0], [items[i][1] for i in idx]), strict=True):
            keys[i] = key
    # a stored case is checked (a corrupt one quarantined and run again), not decoded: a get was a
    # tenth of a second per 10 stored runs, twice over when the caller then loads them
    todo = [i for i, k in enumerate(keys) if not store.contains(k) or not store.verify(k)]
    todo_unique = list(dict.fromkeys(keys[i] for i in todo))  # the same case twice runs once
    first = {k: i for i, k in reversed(list(enumerate(keys)))}
    missing = [first[k] for k in todo_unique]
    groups: dict[tuple[str, float], list[int]] = {}
    for i in missing:
        setup, c = items[i]
        groups.setdefault((setup.batch_key, c.duration), []).append(i)
    # one case under several setups goes into one batch, where its twins share the plant's work
    # while their stages demand the same (tlac_core.simulation.compiled_loop)
    rank: dict[Case, int] = {}
    for i in missing:
        rank.setdefault(items[i][1], len(rank))
    batches = [b for idx in groups.values() for b in _deal(idx, [rank[items[i][1]] for i in idx], batch_size)]
    total = len(items)
    done_before = total - len(missing)
    if progress is not None:
        progress(done_before, total)
    with contextlib.ExitStack() as stack:
        report_dir = None
        if executor is not None and progress is not None and batches:
            report_dir = stack.enter_context(tempfile.TemporaryDirectory(prefix="tlac-progress-",
                                                                         ignore_cleanup_errors=True))
        files = [None if report_dir is None else os.path.join(report_dir, f"batch-{n_b}")
                 for n_b in range(len(batches))]
        futures = None
        if executor is not None:
            # A pool's worker on this host puts its batch into the store itself: the parent then
            # receives no arrays (a batch of 18 was 41 MB pickled) and writes none; two batches
            # ending together were stored one after the other. Elsewhere (Dask) each worker
            # encodes its results as the store's puts would, so the parent only writes bytes.
            here = store if isinstance(executor, ProcessPoolExecutor) and getattr(store, "process_safe", False) \
                else None
            encoder = None if here is not None else getattr(store, "encoder", None)
            futures = []
            for n_b, b in enumerate(batches):
                lead, batch_cases, mixed = _task_args(items, b)
                futures.append(executor.submit(_batch_task, lead, batch_cases, cache, mixed, files[n_b], encoder, here,
                                               None if here is None else [keys[i] for i in b],
                                               None if here is None else _warm_keys(store, items, b)))
        simulated, resumed = _run_batches(items, batches, keys, store, cache, futures, files, done_before, total,
                                          progress, remaining)
    return RunSummary(total, len(missing), done_before, time.perf_counter() - started, keys, simulated, resumed)


def _deal(idx: list[int], ranks: list[int], batch_size: int) -> list[list[int]]:
    """``idx`` (item ``idx[j]`` of case rank ``ranks[j]``) dealt into the fewest batches of at
    most ``batch_size``, their sizes within one: the cases go round the batches in turn, each
    case's items next to each other (its twins). Neighbouring cases are often alike (an NTM
    block, then an ETM block, whose cases derate sooner, so that a warm start saves them less);
    dealt, they spread over the batches, which the pool's workers then finish at about the same
    time."""
    n_b = -(-len(idx) // batch_size)
    pos: dict[int, int] = {}
    for r in sorted(ranks):
        pos.setdefault(r, len(pos))
    rank_of = dict(zip(idx, ranks, strict=True))
    order = sorted(idx, key=lambda i: (pos[rank_of[i]] % n_b, pos[rank_of[i]], i))
    sizes = [len(idx) // n_b + (b < len(idx) % n_b) for b in range(n_b)]
    ends = itertools.accumulate(sizes)
    return [order[e - n:e] for n, e in zip(sizes, ends, strict=True)]


def _task_args(items: list[tuple[Setup, Case]], b: list[int]) -> tuple:
    """(lead setup, the batch's cases, per-case setups or None when all share the lead's)."""
    setups = [items[i][0] for i in b]
    mixed = None if all(s.digest == setups[0].digest for s in setups) else setups
    return setups[0], [items[i][1] for i in b], mixed


def _wait_reporting(futures: list, n_b: int, files: list, batches: list, done: int, total: int,
                    progress: CaseProgress | None, remaining: Callable[[], float | None]):
    """The result of ``futures[n_b]``; meanwhile the running batches' progress files are added
    to ``done`` and reported every :data:`POLL_S` (``remaining()`` raises at the time limit)."""
    future = futures[n_b]
    if progress is None or files[n_b] is None:
        return future.result(timeout=remaining())
    while True:
        left = remaining()
        finished, _ = concurrent.futures.wait([future], timeout=POLL_S if left is None else min(POLL_S, left))
        if finished:
            return future.result()
        partial = sum(len(b) * (1.0 if f.done() else _read_fraction(files[j]))
                      for j, (b, f) in enumerate(zip(batches, futures, strict=True)) if j >= n_b)
        progress(done + partial, total)


def _run_batches(items, batches, keys, store, cache, futures, files, done_before, total, progress,
                 remaining) -> tuple[float, float]:
    """Run (or wait for) ``batches`` in order, store every case, report; returns the simulated time
    and the part of it resumed from baseline runs [s]."""
    simulated = resumed = 0.0
    done = done_before
    for n_b, b in enumerate(batches):
        if futures is None:
            def step_progress(k, n, done=done, size=len(b)):  # noqa: B008 - bound per batch
                remaining()
                if progress is not None:
                    progress(done + size * k / n, total)
            lead, batch_cases, mixed = _task_args(items, b)
            res = _run_warm(lead, batch_cases, cache, step_progress, mixed, store, [keys[i] for i in b],
                            _warm_keys(store, items, b))
            per_case = [{"time": res.time, **{k: v[j] for k, v in res.channels.items()}} for j in range(len(b))]
            units = {k: list(v) for k, v in res.units.items()}
            resumed += res.resumed_steps * lead.sim.dt
        else:
            try:
                per_case, units, _, took = _wait_reporting(futures, n_b, files, batches, done, total, progress,
                                                           remaining)
            except BaseException:
                for f in futures[n_b:]:
                    f.cancel()
                raise
            resumed += took
        if per_case is not None:  # None: the task put its batch (one manifest update, either way)
            store.put_many(_entries([items[i] for i in b], [keys[i] for i in b], per_case, units))
        simulated += sum(items[i][1].duration for i in b)
        done += len(b)
        if progress is not None:
            progress(done, total)
    return simulated, resumed
