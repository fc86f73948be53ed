"""Set snapshots (tlac_core/workflow/snapshots.py): a set loaded through its snapshot equals the
set loaded entry by entry from the store (the verified source), and a snapshot that no longer
matches the store (a corrupt file, an entry gone) is never served."""

import numpy as np
import pytest

from tlac_core.config import Case
from tlac_core.schema import ConfigError
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.runs import load_runs
from tlac_core.workflow.snapshots import snapshot_path

SETUP = default_setup()
CASES = [Case(model=m, wind_speed=u, seed=s, duration=20.0, transient=5.0)
         for m in ("NTM", "ETM") for u in (10.0, 14.0) for s in (1, 2)]
UNITS = {"rotor_speed": ["rad/s", "rotor speed"], "tower_base_fa": ["N m", "tower-bottom fore-aft moment"]}


def _store(tmp_path) -> Store:
    """Synthetic runs (cheap), each with its own numbers, put under the keys a real run has."""
    store = Store(tmp_path / "store")
    t = np.arange(201) * 0.1
    for i, c in enumerate(CASES):
        rng = np.random.default_rng(i)
        arrays = {"time": t, "rotor_speed": rng.normal(1.0, 0.1, t.size).astype(np.float32),
                  "tower_base_fa": rng.normal(1e8, 1e7, t.size).astype(np.float32)}
        store.put(store.key_for(SETUP.key_spec(c)), arrays, meta={"units": UNITS})
    return store


def _by_entry(store):
    """The set read entry by entry, without load_runs (the independent expectation)."""
    return {name: np.stack([store.get(store.key_for(SETUP.key_spec(c))).arrays[name] for c in CASES])
            for name in UNITS}


def _keys(store):
    return [store.key_for(SETUP.key_spec(c)) for c in CASES]


def test_a_set_read_again_comes_from_its_snapshot_with_the_same_numbers(tmp_path):
    store = _store(tmp_path)
    first = load_runs(store, SETUP, CASES)
    path = snapshot_path(store.root, _keys(store))
    assert path.with_suffix(".npy").exists()
    store.get = lambda key: pytest.fail("an entry was read: the snapshot was not used")
    second = load_runs(store, SETUP, CASES)
    expected = first.channels
    for name in UNITS:
        assert np.array_equal(second[name], expected[name])
        assert second[name].dtype == np.float32
    assert second.units == {k: tuple(v) for k, v in UNITS.items()}
    assert list(second.cases["label"]) == [c.label for c in CASES]
    assert np.array_equal(second.time, first.time)


def test_a_snapshot_is_mapped_read_only_and_survives_its_replacement(tmp_path):
    """The channels are read-only views of the mapped file (no copy into fresh memory), and a set
    loaded before its snapshot is rewritten keeps its numbers (the rename leaves the mapped file)."""
    store = _store(tmp_path)
    load_runs(store, SETUP, CASES)
    second = load_runs(store, SETUP, CASES)
    expected = _by_entry(store)
    for name in UNITS:
        a = second[name]
        assert isinstance(a.base, np.memmap) or isinstance(getattr(a.base, "base", None), np.memmap), name
        assert not a.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            a[0, 0] = 0.0
    path = snapshot_path(store.root, _keys(store)).with_suffix(".npy")
    path.unlink()
    load_runs(store, SETUP, CASES)  # writes a fresh snapshot under the same name
    for name in UNITS:
        assert np.array_equal(second[name], expected[name])


def test_the_first_load_equals_the_entries(tmp_path):
    store = _store(tmp_path)
    data = load_runs(store, SETUP, CASES)
    for name, v in _by_entry(store).items():
        assert np.array_equal(data[name], v)


def test_a_corrupt_snapshot_is_not_served(tmp_path):
    store = _store(tmp_path)
    load_runs(store, SETUP, CASES)
    npy = snapshot_path(store.root, _keys(store)).with_suffix(".npy")
    raw = bytearray(npy.read_bytes())
    raw[-3] ^= 0xFF  # one byte of the last case's data
    npy.write_bytes(bytes(raw))
    data = load_runs(store, SETUP, CASES)
    for name, v in _by_entry(store).items():
        assert np.array_equal(data[name], v)
    assert npy.read_bytes() != bytes(raw)  # rewritten from the entries


def test_the_checksum_is_checked_on_the_first_read_and_again_when_the_file_changes(tmp_path, monkeypatch):
    import tlac_core.workflow.snapshots as snapshots

    hashed = []
    real = snapshots._sha256
    monkeypatch.setattr(snapshots, "_sha256", lambda a: hashed.append(a.shape) or real(a))
    store = _store(tmp_path)
    load_runs(store, SETUP, CASES)  # entry by entry, the snapshot written (its sum computed)
    assert len(hashed) == 1
    load_runs(store, SETUP, CASES)  # the first read of the snapshot: checked
    assert len(hashed) == 2
    for _ in range(2):  # then trusted while the file is the one checked
        data = load_runs(store, SETUP, CASES)
    assert len(hashed) == 2 and all(np.array_equal(data[n], v) for n, v in _by_entry(store).items())
    npy = snapshot_path(store.root, _keys(store)).with_suffix(".npy")
    raw = bytearray(npy.read_bytes())
    raw[-3] ^= 0xFF
    npy.write_bytes(bytes(raw))  # another file: checked again, and refused
    data = load_runs(store, SETUP, CASES)
    assert len(hashed) >= 3 and all(np.array_equal(data[n], v) for n, v in _by_entry(store).items())


def test_a_snapshot_does_not_hide_an_entry_removed_from_the_store(tmp_path):
    store = _store(tmp_path)
    load_runs(store, SETUP, CASES)
    store.delete(_keys(store)[3])
    with pytest.raises(ConfigError, match="runs"):
        load_runs(store, SETUP, CASES)


def test_only_the_most_recently_used_snapshots_are_kept(tmp_path, monkeypatch):
    import tlac_core.workflow.snapshots as snapshots

    monkeypatch.setattr(snapshots, "MAX_SNAPSHOTS", 2)
    store = _store(tmp_path)
    subsets = [CASES[:2], CASES[2:4], CASES[4:6]]
    for sub in subsets:
        load_runs(store, SETUP, sub)
    paths = [snapshot_path(store.root, [store.key_for(SETUP.key_spec(c)) for c in sub]) for sub in subsets]
    assert [p.with_suffix(".npy").exists() for p in paths] == [False, True, True]
    assert len(list((store.root / "snapshots").glob("*.json"))) == 2


def _no_runner(monkeypatch, calls, refill=lambda: None):
    """ensure_runs' runner replaced by a recorder that stores the missing entries with ``refill``
    (the entries are synthetic: nothing to simulate)."""
    import tlac_core.workflow.runs as runs_module
    from tlac_core.simulation.runner import RunSummary

    def fake(cases, setup, store, **_kw):
        calls.append(len(cases))
        refill()
        keys = _keys(store)
        assert all(store.verify(k) for k in keys)  # what the runner asks of each stored case
        return RunSummary(len(cases), 0, len(cases), 0.0, keys)

    monkeypatch.setattr(runs_module, "run_cases", fake)


def test_ensure_runs_reads_a_set_from_its_snapshot_without_checking_each_entry(tmp_path, monkeypatch):
    from tlac_core.workflow.runs import ensure_runs

    store = _store(tmp_path)
    load_runs(store, SETUP, CASES)  # writes the snapshot
    calls, seen = [], []
    _no_runner(monkeypatch, calls)
    store.verify = lambda key: pytest.fail("an entry was checked: the snapshot was not used")
    data, summary = ensure_runs(store, SETUP, CASES, progress=lambda d, n: seen.append((d, n)))
    assert calls == [] and seen == [(len(CASES), len(CASES))]
    assert (summary.cases, summary.computed, summary.from_store, summary.keys) == (len(CASES), 0, len(CASES),
                                                                                 _keys(store))
    for name, v in _by_entry(store).items():
        assert np.array_equal(data[name], v)


@pytest.mark.parametrize("damage", ["snapshot", "entry gone"])
def test_ensure_runs_goes_through_the_runner_when_the_snapshot_does_not_hold(tmp_path, monkeypatch, damage):
    from tlac_core.workflow.runs import ensure_runs

    store = _store(tmp_path)
    load_runs(store, SETUP, CASES)
    if damage == "snapshot":
        npy = snapshot_path(store.root, _keys(store)).with_suffix(".npy")
        raw = bytearray(npy.read_bytes())
        raw[-3] ^= 0xFF
        npy.write_bytes(bytes(raw))
    else:
        store.delete(_keys(store)[3])
    calls = []
    _no_runner(monkeypatch, calls, refill=lambda: _store(tmp_path))  # the runner stores it again
    data, _ = ensure_runs(store, SETUP, CASES)
    assert calls == [len(CASES)]
    for name, v in _by_entry(store).items():
        assert np.array_equal(data[name], v)
