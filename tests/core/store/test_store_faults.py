"""Faults of reliability.md 6.1: kill -9, corrupt entries, pickles, lost manifest, ENOSPC, read-only."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import pickle  # only to plant a malicious payload; the store never imports it
import shutil
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from store_helpers import arrays_for, assert_intact, spawn, spec_for, tree, wait_for

from tlac_core.store import Store, StoreError, key_for, reader
from tlac_core.store import fsutil as fsutil_module


def _quarantine_reasons(store: Store, key: str) -> list[str]:
    return [q["reason"] for q in store.quarantined() if q["key"] == key]


# ---------------------------------------------------------------- kill -9
def _kill_writer_at(store: Store, key: str, hook: str, tmp_path) -> int:
    """A child writes ``key``, pauses at ``hook`` and is SIGKILLed there; its return code."""
    ready = tmp_path / "ready"
    proc = spawn("pause", str(store.root), key, str(ready), hook)
    try:
        wait_for(ready, proc)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(10)
        proc.stdout.close(), proc.stderr.close()
    return proc.returncode


def test_kill_9_mid_write_leaves_a_miss_and_a_sweepable_orphan(filled, tmp_path):
    store, keys = filled
    k = key_for({"killed": 1})
    assert _kill_writer_at(store, k, "before_rename", tmp_path) == -signal.SIGKILL
    orphans = list((store.root / "tmp").iterdir())
    assert len(orphans) == 1 and (orphans[0] / "data.npz").exists()  # payload was written
    assert store.get(k) is None and not store.contains(k)
    assert Store(store.root).sweep_tmp() == 0 and orphans[0].exists()  # young: maybe a live writer
    old = time.time() - 3600
    for p in [orphans[0], *orphans[0].iterdir()]:
        os.utime(p, (old, old))
    reopened = Store(store.root)  # the startup sweep
    assert list((store.root / "tmp").iterdir()) == []
    assert_intact(reopened, keys)
    assert reopened.put(k, arrays_for(k)) is True and reopened.get(k) is not None


def test_kill_9_between_rename_and_manifest_loses_nothing(filled, tmp_path):
    store, keys = filled
    k = key_for({"killed": 2})
    assert _kill_writer_at(store, k, "before_manifest", tmp_path) == -signal.SIGKILL
    assert k not in store._manifest.load()[0]
    assert k in [r["key"] for r in store.entries()]  # found by reconciling with objects/
    assert k in store._manifest.load()[0]  # and repaired
    assert store.get(k) is not None
    assert store.put(k, arrays_for(k)) is False  # no duplicate work
    assert_intact(store, keys)


# ---------------------------------------------------------------- corrupt entries
def _truncate(d: Path) -> None:
    p = d / "data.npz"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _zero(d: Path) -> None:
    (d / "data.npz").write_bytes(b"")


def _flip(d: Path) -> None:
    p = d / "data.npz"
    b = bytearray(p.read_bytes())
    b[len(b) // 3] ^= 0x10
    p.write_bytes(bytes(b))


def _garbage_payload(d: Path) -> None:
    p = d / "data.npz"
    p.write_bytes(os.urandom(p.stat().st_size))


def _bad_json(d: Path) -> None:
    (d / "meta.json").write_text('{"store_format": 1, "key": ')


def _empty_meta(d: Path) -> None:
    (d / "meta.json").write_bytes(b"")


def _wrong_key(d: Path) -> None:
    rec = json.loads((d / "meta.json").read_text())
    rec["key"] = "0" * 64
    (d / "meta.json").write_text(json.dumps(rec))


def _tampered_spec(d: Path) -> None:
    rec = json.loads((d / "meta.json").read_text())
    rec["spec"]["case"]["seed"] = 99
    (d / "meta.json").write_text(json.dumps(rec))


def _no_meta(d: Path) -> None:
    (d / "meta.json").unlink()


def _no_payload(d: Path) -> None:
    (d / "data.npz").unlink()


def _symlinked_payload(d: Path) -> None:
    (d / "data.npz").unlink()
    os.symlink("/etc/hostname", d / "data.npz")


CORRUPTIONS = {
    "truncated": (_truncate, "truncated"),
    "zero-length": (_zero, "empty"),
    "bit-flip": (_flip, "sha256"),
    "garbage-payload": (_garbage_payload, "sha256"),
    "invalid-meta-json": (_bad_json, "not valid JSON"),
    "empty-meta": (_empty_meta, "empty"),
    "wrong-key-in-meta": (_wrong_key, "names key"),
    "tampered-spec": (_tampered_spec, "spec does not hash"),
    "meta-missing": (_no_meta, "meta.json is missing"),
    "payload-missing": (_no_payload, "data.npz is missing"),
    "payload-symlink": (_symlinked_payload, "not a regular file"),
}


@pytest.mark.parametrize("read", ["get", "verify"])
@pytest.mark.parametrize("name", list(CORRUPTIONS))
def test_corrupt_entry_is_quarantined_and_recomputed(filled, name, read):
    store, keys = filled
    damage, reason = CORRUPTIONS[name]
    k = keys[1]
    damage(store.path_of(k))
    assert getattr(store, read)(k) in (None, False)  # a miss, no exception
    assert not store.contains(k)
    reasons = _quarantine_reasons(store, k)
    assert len(reasons) == 1 and reason in reasons[0], reasons
    q = [p for p in (store.root / "quarantine").iterdir() if p.name.startswith(k)]
    assert len(q) == 1 and (q[0] / "reason.json").exists()
    assert k not in [r["key"] for r in store.entries()]
    assert_intact(store, [keys[0], keys[2]])
    assert store.put(k, arrays_for(k), spec=spec_for(1)) is True  # the recompute path
    assert_intact(store, keys)


def test_verify_checks_an_entry_without_decoding_it(filled, monkeypatch):
    store, keys = filled
    decoded = []
    real = reader.decode_npz
    monkeypatch.setattr(reader, "decode_npz", lambda *a: decoded.append(1) or real(*a))
    assert all(store.verify(k) for k in keys) and decoded == []
    assert store.verify(key_for({"never": "stored"})) is False
    assert store.get(keys[0]) is not None and decoded == [1]


def test_corrupt_entry_is_replaced_by_put_directly(filled):
    store, keys = filled
    _flip(store.path_of(keys[0]))
    assert store.put(keys[0], arrays_for(keys[0])) is True  # put checks, quarantines, rewrites
    assert_intact(store, keys)
    assert len(store.quarantined()) == 1


def test_entry_that_is_a_symlink_is_quarantined(filled, tmp_path):
    store, keys = filled
    elsewhere = tmp_path / "elsewhere"
    shutil.copytree(store.path_of(keys[0]), elsewhere)
    shutil.rmtree(store.path_of(keys[0]))
    os.symlink(elsewhere, store.path_of(keys[0]))
    assert store.get(keys[0]) is None and elsewhere.exists()
    assert "not a directory" in _quarantine_reasons(store, keys[0])[0]


# ---------------------------------------------------------------- planted pickles
class _Trap:
    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def _plant(store: Store, key: str, payload: bytes, arrays: dict) -> Path:
    d = store.path_of(key)
    d.mkdir(parents=True)
    (d / "data.npz").write_bytes(payload)
    rec = {"store_format": 1, "key": key, "created_utc": "2026-01-01T00:00:00Z",
           "payload": {"file": "data.npz", "size": len(payload),
                       "sha256": hashlib.sha256(payload).hexdigest()},
           "arrays": arrays, "spec": None, "summary": {}, "meta": {}}
    (d / "meta.json").write_text(json.dumps(rec))  # a consistent meta: the attacker controls both
    return d


def _armed(payload_loader, marker: Path) -> None:
    """Prove the planted payload really executes code when unpickled (then reset the marker)."""
    payload_loader()
    assert marker.exists()
    marker.unlink()


def test_pickle_named_data_npz_is_never_unpickled(filled, tmp_path):
    store, keys = filled
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Trap(marker))
    _armed(lambda: pickle.loads(payload), marker)
    k = key_for({"evil": 1})
    _plant(store, k, payload, {"x": {"dtype": "<f8", "shape": [1]}})
    assert store.get(k) is None and not marker.exists()
    assert "not an npz" in _quarantine_reasons(store, k)[0]
    assert_intact(store, keys)


@pytest.mark.parametrize("declared", ["|O", "<f8"])
def test_npz_with_object_array_is_never_unpickled(filled, tmp_path, declared):
    store, keys = filled
    marker = tmp_path / "pwned"
    src = tmp_path / "evil.npz"
    np.savez(src, x=np.array([_Trap(marker)], dtype=object))
    payload = src.read_bytes()
    _armed(lambda: np.load(src, allow_pickle=True)["x"], marker)
    k = key_for({"evil": declared})
    _plant(store, k, payload, {"x": {"dtype": declared, "shape": [1]}})
    assert store.get(k) is None and not marker.exists()
    assert _quarantine_reasons(store, k)
    assert store.put(k, {"x": np.zeros(1)}) is True and store.get(k) is not None


# ---------------------------------------------------------------- manifest
@pytest.mark.parametrize("damage", ["delete", "garbage", "truncate", "wrong-shape", "stale-row", "log-garbage",
                                    "log-wrong-shape"])
def test_manifest_is_rebuilt_with_the_same_rows(filled, damage):
    store, keys = filled
    rows = store.entries()
    m, log = store.root / "manifest.json", store.root / "manifest.log"
    assert len(log.read_bytes().splitlines()) == 2  # the first put wrote the rows file, the others the log
    if damage == "log-garbage":
        log.write_bytes(os.urandom(40) + b"\n" + log.read_bytes())
    elif damage == "log-wrong-shape":
        log.write_bytes(b'{"add": [1], "drop": []}\n' + log.read_bytes())
    elif damage == "delete":
        m.unlink()
    elif damage == "garbage":
        m.write_bytes(os.urandom(100))
    elif damage == "truncate":
        m.write_bytes(m.read_bytes()[:20])
    elif damage == "wrong-shape":
        m.write_text(json.dumps({"store_format": 1, "rows": [1, 2]}))
    else:
        doc = json.loads(m.read_text())
        doc["rows"]["f" * 64] = {"created_utc": "x", "size": 1, "summary": {}}
        del doc["rows"][keys[0]]
        m.write_text(json.dumps(doc))
    assert store.entries() == rows
    indexed, ok = store._manifest.load()
    assert ok and sorted(indexed) == sorted(keys)
    m.unlink()
    assert store.rebuild_manifest() == rows and Store(store.root).entries() == rows


def test_rows_of_vanished_objects_are_dropped(filled):
    store, keys = filled
    shutil.rmtree(store.path_of(keys[0]))
    assert sorted(r["key"] for r in store.entries()) == sorted(keys[1:])


# ---------------------------------------------------------------- ENOSPC
def _enospc(*_a, **_k):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@pytest.mark.parametrize("target", ["fsync", "write", "mkdir", "rename"])
def test_disk_full_raises_clearly_and_stores_nothing(filled, monkeypatch, target):
    store, keys = filled
    k = key_for({"full": target})
    before = {p: tree(store.path_of(p)) for p in keys}
    with monkeypatch.context() as m:
        m.setattr(os, target, _enospc)
        with pytest.raises(StoreError) as info:
            store.put(k, arrays_for(k))
    err = info.value
    assert isinstance(err, OSError) and err.errno == errno.ENOSPC
    msg = str(err)
    assert "disk full" in msg and k[:12] in msg and "nothing was stored" in msg and "intact" in msg
    assert not store.contains(k) and list((store.root / "tmp").iterdir()) == []
    assert {p: tree(store.path_of(p)) for p in keys} == before
    assert_intact(store, keys)
    assert store.put(k, arrays_for(k)) is True  # space is back


def test_disk_full_while_writing_the_manifest_keeps_the_entry(store, monkeypatch):
    k = key_for({"manifest-full": 1})
    real = fsutil_module.atomic_write

    def atomic_write(path, *a, **kw):
        if path.name == "manifest.json":
            _enospc()
        return real(path, *a, **kw)

    monkeypatch.setattr("tlac_core.store.manifest.atomic_write", atomic_write)
    assert store.put(k, arrays_for(k)) is True  # committed; the index is derived
    monkeypatch.undo()
    assert store.get(k) is not None and [r["key"] for r in store.entries()] == [k]


# ---------------------------------------------------------------- read-only
def _check_read_only(ro: Store, keys: list[str]) -> None:
    assert not ro.writable
    assert_intact(ro, keys)
    assert sorted(r["key"] for r in ro.entries()) == sorted(keys)
    k = key_for({"ro": 1})
    with pytest.raises(StoreError, match="read-only") as info:
        ro.put(k, arrays_for(k))
    assert "nothing was stored" in str(info.value)
    with pytest.raises(StoreError):
        ro.delete(keys[0])


def test_opened_read_only_reads_and_refuses_writes(filled):
    store, keys = filled
    before = tree(store.root)
    _check_read_only(Store(store.root, readonly=True), keys)
    assert tree(store.root) == before


def test_read_only_store_does_not_serve_or_move_a_corrupt_entry(filled):
    store, keys = filled
    _flip(store.path_of(keys[0]))
    ro = Store(store.root, readonly=True)
    assert ro.get(keys[0]) is None and ro.contains(keys[0])  # not served, not moved
    assert store.get(keys[0]) is None and not store.contains(keys[0])  # a writer sets it aside


def test_unwritable_directory_is_detected_on_open(filled, monkeypatch):
    store, keys = filled
    before = tree(store.root)
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    _check_read_only(Store(store.root), keys)
    assert tree(store.root) == before


@pytest.mark.parametrize("code", [errno.EROFS, errno.EACCES])
def test_write_refused_by_the_filesystem_raises_store_error(filled, monkeypatch, code):
    store, keys = filled
    k = key_for({"erofs": code})

    def refuse(*_a, **_k):
        raise OSError(code, os.strerror(code))

    with monkeypatch.context() as m:
        m.setattr(os, "mkdir", refuse)
        with pytest.raises(StoreError, match="not writable here") as info:
            store.put(k, arrays_for(k))
    assert info.value.errno == code and "nothing was stored" in str(info.value)
    assert not store.contains(k) and list((store.root / "tmp").iterdir()) == []
    assert_intact(store, keys)


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="running as root: chmod 0500 does not stop root from writing "
                           "(the monkeypatched EROFS/EACCES and os.access variants cover this)")
def test_real_chmod_0500_store(filled):
    store, keys = filled
    os.chmod(store.root, 0o500)
    try:
        _check_read_only(Store(store.root), keys)
    finally:
        os.chmod(store.root, 0o700)


def test_a_reader_side_failure_is_a_miss_but_not_quarantined(filled, monkeypatch):
    """An error of this process (not of the file) must not move a possibly good entry."""
    store, keys = filled

    def broken(*_a, **_k):
        raise MemoryError("simulated")

    monkeypatch.setattr("tlac_core.store.reader.decode_npz", broken)
    assert store.get(keys[0]) is None and store.contains(keys[0]) and store.quarantined() == []
    monkeypatch.undo()
    assert_intact(store, keys)


def test_permission_denied_reading_an_entry_is_a_miss(filled, monkeypatch):
    store, keys = filled
    real = fsutil_module.read_limited

    def denied(path, limit):
        if path.name == "data.npz":
            raise PermissionError(errno.EACCES, "Permission denied")
        return real(path, limit)

    monkeypatch.setattr("tlac_core.store.reader.read_limited", denied)
    assert store.get(keys[0]) is None and store.contains(keys[0]) and store.quarantined() == []


def test_a_store_error_crosses_a_process_boundary_with_its_errno():
    """A pool's worker raises the store's errors in the parent: pickled, they keep type, message
    and errno (OSError's own pickling drops an errno set after construction)."""
    from tlac_core.store import StoreFormatError

    for err in (StoreError("disk full while writing entry 0123…", errno=errno.ENOSPC), StoreFormatError("FORMAT 9")):
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err) and str(back) == str(err) and back.errno == err.errno
