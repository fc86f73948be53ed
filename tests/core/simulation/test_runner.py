"""Closed-loop runs through the runner and the store: ETM robustness, determinism, executors.

Slow tests: turbulence boxes are generated into a temporary cache (a 700 s reference-length box
for the ETM run takes ~5 s; the executor comparison uses a short 2,048-point box).
"""

import dataclasses
import errno
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from tests.support import FullDiskStore
from tlac_core.config import BoxConfig, Case
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.simulation.runner import run_case_sets, run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.simulation.tlac_setup import TlacSetup
from tlac_core.store import Store, StoreError

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def setup():
    return default_setup()


def test_etm_14_mps_700_s_is_robust_and_deterministic(tmp_path, setup):
    """ETM at 14 m/s for 700 s: finite, rotor speed within 15 % of rated, pitch within its
    limits; the same case twice gives bit-identical stored channels."""
    case = Case(model="ETM", wind_speed=14.0, seed=3, direction=math.radians(8.0))
    a, b = Store(tmp_path / "a"), Store(tmp_path / "b")
    cache = tmp_path / "cache"
    sa = run_cases([case], setup, a, cache_dir=cache)
    sb = run_cases([case], setup, b, cache_dir=cache)
    ea, eb = a.get(sa.keys[0]), b.get(sb.keys[0])
    assert sa.keys == sb.keys and sa.computed == 1
    omega = ea["rotor_speed"]
    rated = setup.controller.rated_speed
    assert np.all(np.isfinite(omega)) and np.all(np.abs(omega / rated - 1) < 0.15)
    pitch = ea["pitch"]
    assert pitch.min() >= setup.turbine.pitch_servo.min_angle - 1e-9
    assert pitch.max() <= setup.controller.max_pitch + 1e-9
    for name in ea.names:
        assert np.array_equal(ea[name], eb[name]), name
    assert ea.record["payload"]["sha256"] == eb.record["payload"]["sha256"]
    # the stored azimuth is wrapped after decimation: every step advances by Omega dt
    az = ea["azimuth"].astype(float)
    assert np.all((az >= 0) & (az < 2 * np.pi))
    step = np.mod(np.diff(az), 2 * np.pi)
    np.testing.assert_allclose(step, 0.5 * (omega[1:] + omega[:-1]) * 0.1, atol=2e-3)
    # the stored channels carry units and signs
    assert "downwind" in ea.meta["units"]["tower_base_fa"][1]


SHORT_BOX = BoxConfig(nx=2048)


def _short_cases():
    return [Case(model=m, wind_speed=u, seed=s, duration=40.0, transient=10.0)
            for m, u, s in (("NTM", 10.0, 1), ("ETM", 14.0, 2), ("NTM", 12.0, 2))]


def _channels(store, keys):
    return [dict(store.get(k).arrays) for k in keys]


def test_in_process_process_pool_and_dask_agree_bit_for_bit(tmp_path, monkeypatch):
    """The same stored channels on every executor; a pool's workers put their batches, Dask's
    encode theirs (the store's encoder): the parent encodes none."""
    from tlac_core.store import payload

    encoded = []
    real = payload.encode_npz
    monkeypatch.setattr(payload, "encode_npz", lambda *a, **k: encoded.append(1) or real(*a, **k))
    setup = default_setup(box=SHORT_BOX)
    cache = tmp_path / "cache"
    cases = _short_cases()
    local = Store(tmp_path / "local")
    s_local = run_cases(cases, setup, local, cache_dir=cache, batch_size=2)
    assert len(encoded) == 3
    pool_store = Store(tmp_path / "pool")
    with _spawn_pool(2) as ex:
        s_pool = run_cases(cases, setup, pool_store, executor=ex, cache_dir=cache, batch_size=2)
    assert len(encoded) == 3
    distributed = pytest.importorskip("distributed")
    dask_store = Store(tmp_path / "dask")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        s_dask = run_cases(cases, setup, dask_store, executor=client.get_executor(), cache_dir=cache, batch_size=2)
    assert len(encoded) == 3
    assert s_local.keys == s_pool.keys == s_dask.keys
    for a, b, c in zip(_channels(local, s_local.keys), _channels(pool_store, s_pool.keys),
                       _channels(dask_store, s_dask.keys), strict=True):
        for name in a:
            assert np.array_equal(a[name], b[name]) and np.array_equal(a[name], c[name]), name


def _spawn_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


def test_a_pool_worker_puts_its_batch_itself(tmp_path, monkeypatch):
    """On a process pool each worker puts and indexes its own batch, batches that mix a sweep's
    parameter sets included: the parent writes nothing, and the store holds what an in-process
    run stores, under the same keys, bit for bit."""
    base = default_setup(box=SHORT_BOX)
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    low = ThresholdTable(wind_speeds=(8.0, 16.0), mean=(0.004, 0.004), std=(0.002, 0.002),
                         long_mean=(0.004, 0.004), long_std=(0.002, 0.002))
    jobs = [(TlacSetup(**fields, tlac=TlacParams(t_bs=10.0, t_bl=30.0, p_lim=p), thresholds=low, cutoff=0.1),
             _short_cases()[:2]) for p in (0.7, 0.8)]
    cache = tmp_path / "cache"
    local = Store(tmp_path / "local")
    s_local = run_case_sets(jobs, local, cache_dir=cache, batch_size=2)
    puts = []
    real = Store.put_many
    monkeypatch.setattr(Store, "put_many", lambda self, entries: puts.append(len(entries)) or real(self, entries))
    pool = Store(tmp_path / "pool")
    with _spawn_pool(2) as ex:  # two batches, each a case under both sets
        s_pool = run_case_sets(jobs, pool, executor=ex, cache_dir=cache, batch_size=2)
    assert puts == [] and s_pool.computed == 4
    rows, ok = pool._manifest.load()  # indexed by the workers' puts (not by a listing's repair)
    assert ok and sorted(rows) == sorted(s_pool.keys)
    assert s_pool.keys == s_local.keys
    for a, b in zip(_channels(local, s_local.keys), _channels(pool, s_pool.keys), strict=True):
        assert a.keys() == b.keys() and all(np.array_equal(a[name], b[name]) for name in a)


def test_a_store_error_in_a_worker_reaches_the_parent_whole(tmp_path):
    """A worker's failed put ends the run with the store's error, its message and errno intact."""
    store = FullDiskStore(tmp_path / "full")
    with _spawn_pool(1) as ex, pytest.raises(StoreError, match="disk full while writing entry") as err:
        run_cases(_short_cases()[:1], default_setup(box=SHORT_BOX), store, executor=ex, cache_dir=tmp_path / "c")
    assert err.value.errno == errno.ENOSPC and store.keys() == []


def test_stored_cases_are_not_recomputed_and_batching_does_not_change_numbers(tmp_path):
    setup = default_setup(box=SHORT_BOX)
    cache = tmp_path / "cache"
    cases = _short_cases()
    store = Store(tmp_path / "s")
    first = run_cases(cases[:2], setup, store, cache_dir=cache, batch_size=1)
    again = run_cases(cases, setup, store, cache_dir=cache, batch_size=3)
    assert (first.computed, again.computed, again.from_store) == (2, 1, 2)
    other = Store(tmp_path / "o")
    together = run_cases(cases, setup, other, cache_dir=cache, batch_size=3)
    for a, b in zip(_channels(store, again.keys), _channels(other, together.keys), strict=True):
        for name in a:
            assert np.array_equal(a[name], b[name]), name


def test_a_corrupt_stored_case_is_run_again_and_sound_ones_are_checked_not_decoded(tmp_path, monkeypatch):
    from tlac_core.store import reader

    setup = default_setup(box=SHORT_BOX)
    cache = tmp_path / "cache"
    cases = _short_cases()[:2]
    store = Store(tmp_path / "s")
    first = run_cases(cases, setup, store, cache_dir=cache)
    before = store.get(first.keys[1]).arrays["thrust"]
    payload = store.path_of(first.keys[1]) / "data.npz"
    data = bytearray(payload.read_bytes())
    data[len(data) // 2] ^= 0xFF  # bit rot in the second case's payload
    payload.write_bytes(bytes(data))
    decoded = []
    real = reader.decode_npz
    monkeypatch.setattr(reader, "decode_npz", lambda *a: decoded.append(1) or real(*a))
    again = run_cases(cases, setup, store, cache_dir=cache)
    assert (again.computed, again.from_store) == (1, 1) and len(store.quarantined()) == 1
    assert decoded == []  # the sound entry was checked (size, sha256), not decoded
    assert np.array_equal(store.get(first.keys[1]).arrays["thrust"], before)  # the same run again
    assert run_cases(cases, setup, store, cache_dir=cache).computed == 0


def test_recorder_kernel_is_centred_and_the_edges_are_exact():
    """Triangular decimation by 2 of a ramp returns the ramp at the output times (zero phase),
    the edge outputs are the exact samples, and a constant stays constant."""
    from tlac_core.simulation.recorder import Recorder

    rec = Recorder(["ramp", "one"], 1, 6, 2)
    for step in range(11):  # output times 0..5 at steps 0, 2, ..., 10
        rec.add(step, np.array([[0.05 * step], [1.0]]))
    out = rec.result()
    np.testing.assert_allclose(out["ramp"][0], 0.1 * np.arange(6), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(out["one"][0], 1.0)
