"""Several processes writing at once (reliability.md 6.1, 6.3): same key, and 4 x 25 keys."""

from __future__ import annotations

import os

from store_helpers import assert_intact, spawn, wait_for

from tlac_core.store import Store, key_for


def _run_writers(store: Store, tmp_path, key_lists: list[list[str]]) -> list[tuple[str, bool]]:
    start = tmp_path / "start"
    procs, readies = [], []
    for i, keys in enumerate(key_lists):
        ready = tmp_path / f"ready{i}"
        procs.append(spawn("write", str(store.root), str(ready), str(start), *keys))
        readies.append(ready)
    try:
        for ready, proc in zip(readies, procs, strict=True):
            wait_for(ready, proc)
        start.touch()  # release them together
        results = []
        for proc in procs:
            out, err = proc.communicate(timeout=60)
            assert proc.returncode == 0, err
            results += [(line.split()[0], line.split()[1] == "True") for line in out.splitlines()]
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return results


def test_two_processes_writing_the_same_key_leave_one_valid_entry(store, tmp_path):
    k = key_for({"race": 1})
    results = _run_writers(store, tmp_path, [[k], [k]])
    assert sorted(r[1] for r in results) == [False, True]  # exactly one committed
    assert store.keys() == [k]
    assert sorted(os.listdir(store.path_of(k))) == ["data.npz", "meta.json"]
    assert_intact(store, [k])
    assert os.listdir(store.root / "tmp") == [] and os.listdir(store.root / "quarantine") == []
    assert [r["key"] for r in store.entries()] == [k]


def test_four_processes_by_25_keys_all_present_verified_and_indexed(store, tmp_path):
    keys = [key_for({"batch": i}) for i in range(100)]
    results = _run_writers(store, tmp_path, [keys[i::4] for i in range(4)])
    assert sorted(r[0] for r in results) == sorted(keys) and all(r[1] for r in results)
    # the manifest itself lost no row (updates are appended or rewritten under flock)
    rows, ok = store._manifest.load()
    assert ok and sorted(rows) == sorted(keys)
    assert_intact(Store(store.root), keys)
    assert sorted(r["key"] for r in store.entries()) == sorted(keys)
    assert os.listdir(store.root / "tmp") == [] and os.listdir(store.root / "quarantine") == []


def _winner_commits_first(monkeypatch, store: Store, key: str, corrupt: bool) -> None:
    """At our 'before_rename' point another writer commits the same key (optionally corrupt)."""
    from store_helpers import arrays_for

    from tlac_core.store import store as store_module

    def other_writer(_tmp):
        store_module._HOOKS.pop("before_rename")
        other = Store(store.root)
        assert other.put(key, arrays_for(key), summary={"who": "winner"}) is True
        if corrupt:
            (other.path_of(key) / "data.npz").write_bytes(b"PK garbage")

    monkeypatch.setitem(store_module._HOOKS, "before_rename", other_writer)


def test_losing_the_rename_race_verifies_the_winner_and_discards_ours(store, monkeypatch):
    from store_helpers import arrays_for

    k = key_for({"lost-race": 1})
    _winner_commits_first(monkeypatch, store, k, corrupt=False)
    assert store.put(k, arrays_for(k), summary={"who": "loser"}) is False
    assert store.get(k).summary == {"who": "winner"}
    assert os.listdir(store.root / "tmp") == [] and store.quarantined() == []


def test_a_corrupt_winner_is_quarantined_and_ours_committed(store, monkeypatch):
    from store_helpers import arrays_for

    k = key_for({"lost-race": 2})
    _winner_commits_first(monkeypatch, store, k, corrupt=True)
    assert store.put(k, arrays_for(k), summary={"who": "second"}) is True
    assert store.get(k).summary == {"who": "second"} and len(store.quarantined()) == 1
    assert_intact(store, [k])
