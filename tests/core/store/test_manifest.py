"""The manifest's two files: an update appends its own rows to manifest.log instead of rewriting
every row of manifest.json, the log is folded in once it outgrows the rows file, and readers
without the lock see every row across a fold and skip a line cut short by a kill."""

from __future__ import annotations

import json

from store_helpers import arrays_for

from tlac_core.store import Store, key_for
from tlac_core.store import manifest as manifest_module


def _row(i: int) -> dict:
    return {"created_utc": f"2026-12-18T00:00:{i % 60:02d}Z", "size": 100 + i, "summary": {"seed": i}}


def _big(store: Store, n: int) -> dict:
    """``n`` rows written as the rows file (as a store of ``n`` entries would have them)."""
    rows = {key_for({"row": i}): _row(i) for i in range(n)}
    store._manifest.rewrite(rows)
    return rows


def test_a_put_appends_its_rows_and_leaves_the_rows_file_alone(store, monkeypatch):
    rows = _big(store, 3000)
    m, log = store.root / "manifest.json", store.root / "manifest.log"
    before = m.stat()
    saves = []
    real = manifest_module.Manifest.save
    monkeypatch.setattr(manifest_module.Manifest, "save", lambda self, r: saves.append(len(r)) or real(self, r))
    new = [key_for({"new": i}) for i in range(3)]
    for k in new:
        assert store.put(k, arrays_for(k), summary={"seed": k[:4]}) is True
    assert saves == [] and m.stat().st_mtime_ns == before.st_mtime_ns and m.stat().st_ino == before.st_ino
    lines = [json.loads(line) for line in log.read_bytes().splitlines()]
    assert [list(c["add"]) for c in lines] == [[k] for k in new] and all(c["drop"] == [] for c in lines)
    loaded, ok = store._manifest.load()
    assert ok and loaded.keys() == rows.keys() | set(new) and loaded[new[1]]["summary"] == {"seed": new[1][:4]}
    assert store.delete(new[0]) and new[0] not in store._manifest.load()[0]  # a drop is a line too
    assert saves == []


def test_the_log_is_folded_into_the_rows_file_once_it_outgrows_it(store, monkeypatch):
    monkeypatch.setattr(manifest_module, "_LOG_MIN", 0)
    _big(store, 4)
    m, log = store.root / "manifest.json", store.root / "manifest.log"
    keys = []
    while not keys or log.stat().st_size > 0:
        k = key_for({"grow": len(keys)})
        store.put(k, arrays_for(k))
        keys.append(k)
        assert len(keys) < 50, "never folded"
    assert 2 <= len(keys)  # appended until the log was larger than the rows file, then folded
    rows = json.loads(m.read_text())["rows"]
    assert set(keys) <= rows.keys() and len(rows) == 4 + len(keys)
    assert store._manifest.load() == (rows, True)


def test_a_reader_sees_every_row_when_a_fold_happens_between_its_two_reads(store, monkeypatch):
    """The log is read first: a fold replaces the rows file before it empties the log."""
    _big(store, 5)
    k = key_for({"late": 1})
    store.put(k, arrays_for(k))
    full, ok = store._manifest.load()
    assert ok and k in full
    real = manifest_module.read_limited
    reads = []

    def read_then_fold(path, limit):
        data = real(path, limit)
        if not reads:  # a writer folds the log right after this reader's first read
            store._manifest.rewrite(full)
        reads.append(path.name)
        return data

    monkeypatch.setattr(manifest_module, "read_limited", read_then_fold)
    assert store._manifest.load() == (full, True)
    assert reads == ["manifest.log", "manifest.json"]


def test_a_line_cut_short_by_a_kill_is_skipped(store):
    rows = _big(store, 2)
    keys = [key_for({"cut": i}) for i in range(2)]
    for k in keys:
        store.put(k, arrays_for(k))
    log = store.root / "manifest.log"
    data = log.read_bytes()
    log.write_bytes(data[:-20])  # the second append's line, cut
    loaded, ok = store._manifest.load()
    assert ok and loaded.keys() == rows.keys() | {keys[0]}
    assert {r["key"] for r in store.entries()} == {keys[0], keys[1]}  # the listing finds the object
    k = key_for({"after": 1})
    store.put(k, arrays_for(k))  # appends after the cut line: that line is now in the middle
    loaded, ok = store._manifest.load()
    assert ok and {keys[1], k} <= loaded.keys()
