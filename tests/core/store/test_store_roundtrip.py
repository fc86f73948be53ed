"""Round trips, idempotent puts, layout, FORMAT handling, the verified-read cache, fsync order."""

from __future__ import annotations

import hashlib
import os
import stat
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from store_helpers import arrays_for, spec_for, tree

from tlac_core.schema import ConfigError
from tlac_core.store import FORMAT_VERSION, Store, StoreError, StoreFormatError, key_for


def test_round_trip_is_bit_identical(store):
    spec = {"a": 1.0, "b": 2}
    k = key_for(spec)
    nan_payload = np.array([np.nan, -0.0, np.inf, 1e-310], dtype=np.float64)
    arrays = {
        "f8": np.linspace(0, 1, 7), "f4": np.arange(5, dtype=np.float32) / 3, "i8": np.arange(-3, 3),
        "i1": np.array([-128, 127], dtype=np.int8), "u2": np.array([0, 65535], dtype=np.uint16),
        "b": np.array([True, False]), "m": np.asfortranarray(np.arange(12.0).reshape(3, 4)),
        "empty": np.zeros((0, 3)), "special": nan_payload, "big_endian": np.arange(4, dtype=">f8"),
    }
    meta = {"units": {"f8": "m/s", "m": "kN m"}, "signs": {"m": "+ tower fore-aft"},
            "versions": {"model": "1"}}
    assert store.put(k, arrays, meta=meta, summary={"seed": 3}, spec={"b": 2, "a": 1.0}) is True
    e = store.get(k)
    assert e is not None and sorted(e.names) == sorted(arrays)
    for name, a in arrays.items():
        got = e[name]
        assert got.dtype == a.dtype and got.shape == a.shape
        assert got.tobytes(order="A") == a.tobytes(order="A"), name
    assert e.meta == meta and e.summary == {"seed": 3} and e.spec == {"a": 1.0, "b": 2}
    assert e.record["store_format"] == FORMAT_VERSION and e.record["key"] == k
    assert e.created_utc.endswith("Z") and e.size == os.path.getsize(store.path_of(k) / "data.npz")
    assert not e["f8"].flags.writeable  # entries are immutable
    with np.load(store.path_of(k) / "data.npz", allow_pickle=False) as z:  # plain numpy can read it
        assert np.array_equal(z["m"], arrays["m"])


def test_put_is_idempotent(filled):
    store, keys = filled
    before = tree(store.path_of(keys[0]))
    assert store.put(keys[0], arrays_for(keys[0]), spec=spec_for(0)) is False
    assert tree(store.path_of(keys[0])) == before
    assert [r["key"] for r in store.entries()].count(keys[0]) == 1
    assert os.listdir(store.root / "tmp") == []


def test_payload_bytes_are_deterministic(tmp_path):
    k = key_for({"x": 1})
    digests = []
    for name in ("s1", "s2"):
        s = Store(tmp_path / name)
        s.put(k, arrays_for(k))
        digests.append(hashlib.sha256((s.path_of(k) / "data.npz").read_bytes()).hexdigest())
    assert digests[0] == digests[1]


def test_uncompressed_store_round_trips(tmp_path):
    s = Store(tmp_path / "raw", compress=False)
    k = key_for({"x": 2})
    s.put(k, arrays_for(k))
    assert np.array_equal(s.get(k)["loads"], arrays_for(k)["loads"])


@pytest.mark.parametrize("arrays, what", [
    ({"x": np.array([object()], dtype=object)}, "dtype"),
    ({"x": np.zeros((2, 2, 2))}, "ndim"),
    ({"x": np.zeros(2, dtype=complex)}, "dtype"),
    ({"x": np.zeros(2, dtype="U3")}, "dtype"),
    ({"x": np.float64(1.0)}, "ndarray"),
    ({"x": [1.0, 2.0]}, "ndarray"),
    ({"../x": np.zeros(2)}, "names"),
    ({}, "non-empty"),
])
def test_bad_arrays_are_refused_and_nothing_is_written(store, arrays, what):
    k = key_for({"bad": what})
    with pytest.raises(ConfigError, match=what):
        store.put(k, arrays)
    assert not store.contains(k) and os.listdir(store.root / "tmp") == []


def test_bad_metadata_and_wrong_spec_are_refused(store):
    k = key_for({"a": 1})
    with pytest.raises(ConfigError, match="finite"):
        store.put(k, {"x": np.zeros(2)}, meta={"rms": float("nan")})
    with pytest.raises(ConfigError, match="spec"):
        store.put(k, {"x": np.zeros(2)}, spec={"a": 2})
    assert store.keys() == []


def test_contains_keys_delete(filled):
    store, keys = filled
    assert all(store.contains(k) and k in store for k in keys)
    assert store.keys() == sorted(keys) and bool(Store(store.root.parent / "empty")) is True
    assert store.delete(keys[1]) is True and store.delete(keys[1]) is False
    assert store.get(keys[1]) is None
    assert sorted(r["key"] for r in store.entries()) == sorted([keys[0], keys[2]])


def test_layout_and_modes(filled):
    store, keys = filled
    root = store.root
    assert (root / "FORMAT").read_text() == f"{FORMAT_VERSION}\n"
    for d in (root, root / "objects", root / "tmp", root / "quarantine", root / "objects" / keys[0][:2]):
        assert stat.S_IMODE(d.stat().st_mode) == 0o700, d
    assert sorted(os.listdir(store.path_of(keys[0]))) == ["data.npz", "meta.json"]
    assert stat.S_IMODE((store.path_of(keys[0]) / "data.npz").stat().st_mode) == 0o600
    rows, ok = store._manifest.load()  # manifest.json and the changes since in manifest.log
    assert ok and sorted(rows) == sorted(keys) and rows[keys[2]]["summary"] == {"seed": 2}
    for name in ("manifest.json", "manifest.log"):
        assert stat.S_IMODE((root / name).stat().st_mode) == 0o600, name


def test_default_root_is_the_cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("TLAC_CACHE_DIR", str(tmp_path / "cache"))
    s = Store()
    assert s.root == (tmp_path / "cache").absolute() and (tmp_path / "cache" / "FORMAT").exists()


def test_existing_cache_dir_is_initialised_without_touching_siblings(tmp_path):
    cache = tmp_path / "cache"
    (cache / "wind").mkdir(parents=True)
    (cache / "wind" / "box.npy").write_bytes(b"x")
    s = Store(cache)
    assert (cache / "FORMAT").exists() and (cache / "wind" / "box.npy").read_bytes() == b"x"
    assert s.keys() == [] and s.entries() == []


@pytest.mark.parametrize("content", ["2\n", "tlac-store 9", "", "\x00\xff"])
def test_unknown_format_refuses_to_open_and_writes_nothing(tmp_path, content):
    root = tmp_path / "future"
    (root / "objects" / "ab").mkdir(parents=True)
    (root / "FORMAT").write_text(content, encoding="latin-1")
    os.utime(root / "FORMAT", (1, 1))
    before = tree(root)
    with pytest.raises(StoreFormatError, match="FORMAT") as info:
        Store(root)
    assert "refusing to open" in str(info.value)
    assert tree(root) == before


def test_objects_without_format_are_refused(tmp_path):
    (tmp_path / "s" / "objects").mkdir(parents=True)
    before = tree(tmp_path / "s")
    with pytest.raises(StoreFormatError, match="no FORMAT"):
        Store(tmp_path / "s")
    assert tree(tmp_path / "s") == before


def test_verified_state_is_cached_per_file_signature(filled, monkeypatch):
    store, keys = filled
    k = keys[0]
    for f in ("data.npz", "meta.json"):
        os.utime(store.path_of(k) / f, (time.time() - 3600,) * 2)  # old files: not "racy"
    assert store.get(k) is not None  # verifies and remembers
    size = os.path.getsize(store.path_of(k) / "data.npz")
    calls = []
    real = hashlib.sha256
    monkeypatch.setattr(hashlib, "sha256", lambda *a: calls.append(len(a[0]) if a else 0) or real(*a))
    assert store.get(k) is not None and size not in calls  # payload not re-hashed
    p = store.path_of(k) / "data.npz"
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0x01
    p.write_bytes(bytes(data))  # new mtime -> new signature -> verified again
    assert store.get(k) is None and size in calls


def test_fresh_files_are_reverified_every_time(filled, monkeypatch):
    store, keys = filled
    for f in ("data.npz", "meta.json"):
        os.utime(store.path_of(keys[0]) / f)  # modified "now": within the racy window, never cached
    store.get(keys[0])
    size = os.path.getsize(store.path_of(keys[0]) / "data.npz")
    calls = []
    real = hashlib.sha256
    monkeypatch.setattr(hashlib, "sha256", lambda *a: calls.append(len(a[0]) if a else 0) or real(*a))
    assert store.get(keys[0]) is not None and size in calls


def test_fsync_order(store, monkeypatch):
    """Payload and meta are fsynced before the rename, the parent directory after it."""
    events = []
    real_fsync, real_rename = os.fsync, os.rename

    def fsync(fd):
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        return real_fsync(fd)

    def rename(a, b):
        events.append(("rename", str(a), str(b)))
        return real_rename(a, b)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "rename", rename)
    k = key_for({"order": 1})
    store.put(k, {"x": np.zeros(3)})
    i = next(i for i, e in enumerate(events) if e[0] == "rename" and e[2].endswith(k))
    tmp = events[i][1]
    before = [e[1] for e in events[:i] if e[0] == "fsync"]
    after = [e[1] for e in events[i + 1:] if e[0] == "fsync"]
    assert before[:3] == [tmp + "/data.npz", tmp + "/meta.json", tmp]
    assert str(store.path_of(k).parent) in after
    assert after.index(str(store.path_of(k).parent)) < after.index(str(store.root))  # before manifest's dir


def test_threads_writing_one_key_leave_one_entry(store):
    k = key_for({"threads": 1})
    results, barrier = [], threading.Barrier(8)

    def work():
        barrier.wait()
        results.append(store.put(k, arrays_for(k)))

    threads = [threading.Thread(target=work) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results.count(True) == 1 and store.keys() == [k] and store.get(k) is not None
    assert os.listdir(store.root / "tmp") == [] and os.listdir(store.root / "quarantine") == []


_DTYPES = st.sampled_from(["<f4", "<f8", ">f8", "<i1", "<i4", "<i8", "<u1", "<u8", "|b1"])
_SHAPES = hnp.array_shapes(min_dims=1, max_dims=2, max_side=6)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(arrays=st.dictionaries(
    st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,10}", fullmatch=True),
    _DTYPES.flatmap(lambda dt: hnp.arrays(np.dtype(dt), _SHAPES)),
    min_size=1, max_size=4))
def test_any_numeric_arrays_round_trip_bit_identically(store, arrays):
    k = key_for({"arrays": sorted(arrays), "n": len(store.keys())})
    store.put(k, arrays)
    e = store.get(k)
    for name, a in arrays.items():
        assert e[name].dtype == a.dtype and e[name].shape == a.shape
        assert e[name].tobytes() == a.tobytes()


def _entries(first: int, n: int) -> list[tuple]:
    out = []
    for i in range(first, first + n):
        spec = spec_for(i)
        k = key_for(spec)
        out.append((k, arrays_for(k), {"units": {"t": "s"}}, {"seed": i}, spec))
    return out


def test_put_many_stores_each_entry_as_put_does_with_one_manifest_update(filled, tmp_path, monkeypatch):
    store, keys = filled
    entries = _entries(3, 4) + [_entries(0, 1)[0]]  # the last is already stored
    updates = []
    original = type(store._manifest).update
    monkeypatch.setattr(type(store._manifest), "update", lambda self, add, drop, **kw: updates.append(len(add)) or
                        original(self, add, drop, **kw))
    assert store.put_many(entries) == [True, True, True, True, False]
    assert updates == [4]  # one update, with the four new rows
    single = Store(tmp_path / "single")
    for k, arrays, meta, summary, spec in entries:
        single.put(k, arrays, meta=meta, summary=summary, spec=spec)
    for k, arrays, *_ in entries:
        a, b = store.get(k), single.get(k)
        assert a.meta == b.meta and a.summary == b.summary and a.spec == b.spec
        assert all(np.array_equal(a[n], b[n]) for n in arrays)
        assert (store.path_of(k) / "data.npz").read_bytes() == (single.path_of(k) / "data.npz").read_bytes()
    ours = {r["key"]: r["summary"] for r in store.entries() if r["key"] not in keys[1:]}
    assert ours == {r["key"]: r["summary"] for r in single.entries()}


def test_put_many_checks_every_entry_before_writing_any(store):
    entries = _entries(0, 3)
    k, arrays, meta, summary, spec = entries[2]
    entries[2] = (k, arrays, meta, summary, {**spec, "seed": -1})  # its spec hashes to another key
    with pytest.raises(ConfigError, match="spec"):
        store.put_many(entries)
    assert store.keys() == [] and store.entries() == []


def test_put_many_failing_midway_keeps_the_entries_before_indexed(store, monkeypatch):
    import tlac_core.store.store as store_module

    entries = _entries(0, 3)
    calls = []
    real = store_module.write_file

    def write_file(path, data):  # the second entry's payload: the disk is full
        calls.append(path)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(store_module, "write_file", write_file)
    with pytest.raises(StoreError, match="disk full while writing entry " + entries[1][0][:12]):
        store.put_many(entries)
    assert store.keys() == [entries[0][0]]
    rows, ok = store._manifest.load()
    assert ok and list(rows) == [entries[0][0]]  # indexed without a listing's repair


@pytest.mark.parametrize("compress", [False, True])
def test_an_encoded_put_stores_what_the_arrays_put_stores(tmp_path, compress):
    """``Store.encoder`` (picklable, so a pool's worker can run it) encodes as the store's puts
    do: putting its Encoded gives the payload bytes and the record of putting the arrays, and the
    entry reads back verified."""
    import pickle

    spec = spec_for(7)
    k = key_for(spec)
    arrays = {**arrays_for(k), "m": np.arange(12.0).reshape(3, 4), "f4": np.arange(5, dtype=np.float32)}
    direct, encoded = Store(tmp_path / "direct", compress=compress), Store(tmp_path / "enc", compress=compress)
    assert direct.put(k, arrays, meta={"units": {"m": "N m"}}, summary={"seed": 7}, spec=spec)
    encoder = pickle.loads(pickle.dumps(encoded.encoder))
    assert encoded.put(k, encoder(arrays), meta={"units": {"m": "N m"}}, summary={"seed": 7}, spec=spec)
    a, b = direct.get(k), encoded.get(k)
    assert b is not None and all(np.array_equal(a[n], b[n]) and a[n].dtype == b[n].dtype for n in arrays)
    assert (direct.path_of(k) / "data.npz").read_bytes() == (encoded.path_of(k) / "data.npz").read_bytes()
    rec_a, rec_b = ({n: v for n, v in e.record.items() if n != "created_utc"} for e in (a, b))
    assert rec_a == rec_b and rec_b["payload"]["compressed"] is compress
    with pytest.raises(ConfigError, match="arrays"):
        encoder({"bad name": np.zeros(2)})
