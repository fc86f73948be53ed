"""decode_npz against numpy's own reader, and the members it must refuse."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from numpy.lib import format as npformat

from tlac_core.store.errors import CorruptEntry
from tlac_core.store.payload import decode_npz, describe_arrays, encode_npz

ARRAYS = {
    "f8": np.linspace(-3.0, 7.0, 101),
    "f4": np.arange(12, dtype="<f4").reshape(3, 4) / 7,
    "fortran": np.asfortranarray(np.arange(15, dtype=np.int64).reshape(3, 5) * -3),
    "big_endian": np.arange(6, dtype=">f8"),
    "u1": np.array([0, 1, 255], dtype=np.uint8),
    "flags": np.array([True, False, True]),
    "empty": np.zeros((0, 4)),
}


def _npz(members: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in members.items():
            zf.writestr(name + ".npy", data)
    return buf.getvalue()


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    npformat.write_array(buf, a, allow_pickle=False)
    return buf.getvalue()


def test_decoded_arrays_are_numpys_own_reading_read_only():
    data = encode_npz(ARRAYS)
    mine = decode_npz(data, describe_arrays(ARRAYS))
    with np.load(io.BytesIO(data), allow_pickle=False) as theirs:
        assert sorted(mine) == sorted(n.removesuffix(".npy") for n in theirs.files)
        for name, a in mine.items():
            ref = theirs[name]
            assert a.dtype == ref.dtype and a.shape == ref.shape and np.array_equal(a, ref), name
            assert not a.flags.writeable and a.flags.aligned, name
    # the Fortran-ordered member: element [i, j] where numpy's writer put it, not transposed
    assert mine["fortran"][2, 1] == ARRAYS["fortran"][2, 1] == -33


@pytest.mark.parametrize("damage, message", [
    (lambda b: b + b"\0" * 8, "trailing bytes"),
    (lambda b: b[:-8], "data truncated"),
    (lambda b: b + b"\0", "trailing bytes"),
])
def test_a_member_of_the_wrong_length_is_refused(damage, message):
    a = np.arange(10.0)
    data = _npz({"x": damage(_npy(a))})
    with pytest.raises(CorruptEntry, match=message):
        decode_npz(data, describe_arrays({"x": a}))


def test_a_header_that_disagrees_with_meta_is_refused_before_any_data_is_read():
    data = _npz({"x": _npy(np.arange(10.0))})
    with pytest.raises(CorruptEntry, match="meta.json says"):
        decode_npz(data, {"x": {"dtype": "<f8", "shape": [5, 2]}})
    with pytest.raises(CorruptEntry, match="meta.json says"):
        decode_npz(data, {"x": {"dtype": "<i8", "shape": [10]}})


def test_a_version_2_header_is_read_and_a_damaged_one_refused():
    a = np.arange(6.0).reshape(2, 3)
    v2 = io.BytesIO()
    npformat.write_array(v2, a, version=(2, 0), allow_pickle=False)
    good = v2.getvalue()
    assert np.array_equal(decode_npz(_npz({"x": good}), describe_arrays({"x": a}))["x"], a)
    for bad, message in [(b"\x93NUMPX" + good[6:], "not an .npy member"),
                         (good[:6] + b"\x03\x00" + good[8:], "not an .npy member"),
                         (good[:8] + (1 << 20).to_bytes(4, "little") + good[12:], "truncated .npy header"),
                         (good[:12] + b"{'descr': 1}" + good[24:], "unreadable")]:
        with pytest.raises(CorruptEntry, match=message):
            decode_npz(_npz({"x": bad}), describe_arrays({"x": a}))
