"""Runner under faults: a killed worker, a time limit, a task executed twice (slow, short runs)."""

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case
from tlac_core.simulation.runner import _batch_task, run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store

pytestmark = pytest.mark.slow

SETUP = default_setup(box=BoxConfig(nx=2048))


def _cases(n, duration=60.0):
    return [Case(model="NTM", wind_speed=10.0 + i % 3, seed=1 + i // 3, duration=duration, transient=10.0)
            for i in range(n)]


def test_killed_worker_fails_clearly_and_a_rerun_completes_the_rest(tmp_path):
    store, cache = Store(tmp_path / "s"), tmp_path / "c"
    cases = _cases(6, duration=150.0)
    run_cases([c.replace(duration=12.0) for c in cases], SETUP, Store(tmp_path / "warm"), cache_dir=cache)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as ex:
        ex.submit(time.sleep, 0).result()  # workers up

        def kill_one():  # once the first batch is stored, kill a worker in the middle of its next
            deadline = time.time() + 120
            while not any(store.contains(store.key_for(SETUP.key_spec(c))) for c in cases):
                if time.time() > deadline:
                    return
                time.sleep(0.05)
            time.sleep(0.5)
            os.kill(next(iter(ex._processes)), signal.SIGKILL)

        threading.Thread(target=kill_one, daemon=True).start()
        with pytest.raises(BrokenProcessPool):
            run_cases(cases, SETUP, store, executor=ex, cache_dir=cache, batch_size=1)
    before = sum(store.contains(store.key_for(SETUP.key_spec(c))) for c in cases)
    again = run_cases(cases, SETUP, store, cache_dir=cache, batch_size=1)
    assert 1 <= before < 6
    assert again.computed == 6 - before and again.from_store == before
    assert all(store.get(k) is not None for k in again.keys)


def test_time_limit_stops_the_run_and_keeps_finished_batches(tmp_path):
    store, cache = Store(tmp_path / "s"), tmp_path / "c"
    cases = _cases(3, duration=40.0)
    run_cases(cases[:1], SETUP, store, cache_dir=cache)
    t0 = time.perf_counter()
    with pytest.raises(TimeoutError, match="time limit"):
        run_cases(cases, SETUP, store, cache_dir=cache, batch_size=1, time_limit=0.5)
    assert time.perf_counter() - t0 < 10
    assert store.contains(store.key_for(SETUP.key_spec(cases[0])))


def test_a_task_executed_twice_stores_one_identical_result(tmp_path):
    """As after a Dask worker loss: the same batch computed twice; the second put is a no-op."""
    store, cache = Store(tmp_path / "s"), tmp_path / "c"
    case = _cases(1, duration=30.0)[0]
    key = store.key_for(SETUP.key_spec(case))
    first, units, _, _ = _batch_task(SETUP, [case], str(cache))
    second, _, _, _ = _batch_task(SETUP, [case], str(cache))
    assert store.put(key, first[0], meta={"units": units}) is True
    assert store.put(key, second[0], meta={"units": units}) is False
    stored = store.get(key)
    for name, value in first[0].items():
        assert np.array_equal(stored[name], value) and np.array_equal(second[0][name], value)
    assert len([k for k in store.keys() if k == key]) == 1
