"""Bad result files are refused with a ReadError naming the problem (never another exception), and
`tlac runs import` then exits 2 with one line, no traceback, and stores nothing."""

from __future__ import annotations

import struct

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from io_helpers import FIXTURES, hawc2io

from tlac_core.cli import main
from tlac_core.io import ReadError, read_gtsdf, read_hawc2, read_out, read_outb, write_gtsdf, write_outb
from tlac_core.store import Store


def _outb(file_id=2, n=20):
    t = 0.1 * np.arange(n)
    data = np.column_stack([np.sin(t), np.cos(t), t**2])
    return write_outb(t, ["A", "B", "C"], ["m", "s", "N"], data, file_id=file_id, description="small")


# FileID 2 header offsets: FileID 0, NumOutChans 2, NT 6, time 10..26, ColScl 26..38, ColOff 38..50
@pytest.mark.parametrize(("mutate", "match"), [
    (lambda b: b[:-1], "file size"),                                       # truncated
    (lambda b: b[:30], "truncated"),                                       # cut inside the header
    (lambda b: b + b"\0\0", "file size"),                                  # padded / inconsistent
    (lambda b: struct.pack("<h", 7) + b[2:], "FileID"),                    # wrong magic
    (lambda b: b[:6] + struct.pack("<i", 2**31 - 1) + b[10:], "NT"),      # huge declared size
    (lambda b: b[:2] + struct.pack("<i", 90_000) + b[6:], "NumOutChans x NT|truncated"),
    (lambda b: b[:2] + struct.pack("<i", -1) + b[6:], "NumOutChans"),
    (lambda b: b[:26] + struct.pack("<f", np.nan) + b[30:], "scale/offset of channel 1"),  # NaN scale
    (lambda b: b[:30] + struct.pack("<f", 0.0) + b[34:], "scale/offset of channel 2"),     # zero scale
    (lambda b: b[:18] + struct.pack("<d", -0.1) + b[26:], "time increment"),
])
def test_bad_outb_refused(mutate, match):
    with pytest.raises(ReadError, match=match):
        read_outb(mutate(_outb()), "bad.outb")


def _small_sel(scans=10, n_ch=28, fmt="BINARY", scale="  6.25000E-04"):
    lines = hawc2io("Hawc2bin.sel").read_text(encoding="latin-1").splitlines()
    lines[8] = f"        {scans}     {n_ch}         2.000       {fmt}"
    k = next(i for i, s in enumerate(lines) if s.startswith("Scale factors"))
    lines[k + 1] = scale
    return "\n".join(lines)


def test_small_sel_reads():
    dat = np.arange(280, dtype="<i2").tobytes()
    ts = read_hawc2(_small_sel(), dat)
    assert ts.data.shape == (10, 28) and ts.data[1, 0] == pytest.approx(1 * 6.25e-4)
    np.testing.assert_allclose(ts.time, 0.2 * np.arange(1, 11))


@pytest.mark.parametrize(("sel", "dat", "match"), [
    (_small_sel(), b"\0" * 559, r"\.dat size"),                            # truncated .dat
    (_small_sel(), b"\0" * 562, r"\.dat size"),                            # inconsistent size
    (_small_sel(scans=10**9), b"\0" * 560, "scans"),                       # huge declared size
    (_small_sel(scale="  nan"), b"\0" * 560, "scale factor of channel 1"),  # NaN scale
    (_small_sel(n_ch=400), b"\0" * 560, "channel table"),
    (_small_sel(fmt="FLEX"), b"\0" * 560, "format"),
    ("not a sel file\n" * 20, b"", "line 9"),                              # wrong header
    (_small_sel(fmt="ASCII"), b"1 2 x", r"\.dat"),
])
def test_bad_hawc2_refused(sel, dat, match):
    with pytest.raises(ReadError, match=match):
        read_hawc2(sel, dat, "bad.sel")


def _gtsdf():
    t = 0.1 * np.arange(1, 21)
    return write_gtsdf(t, ["a", "b"], ["m", "s"], ["", ""], np.column_stack([t, -t]))


def _edit_h5(buf: bytes, tmp_path, edit) -> bytes:
    p = tmp_path / "x.hdf5"
    p.write_bytes(buf)
    with h5py.File(p, "a") as f:
        edit(f)
    return p.read_bytes()


def _nan_gain(f):
    f["block0000"]["gains"][0] = np.nan


def _huge_block(f):
    f.create_group("block0001").create_dataset("data", shape=(10**9, 2), dtype="uint16")
    f.attrs["no_blocks"] = 2


def _wrong_type(f):
    f.attrs["type"] = "something else"


def _missing_block(f):
    f.attrs["no_blocks"] = 3


def _bad_names(f):
    del f["attribute_names"]
    f.create_dataset("attribute_names", data=np.array([b"only one"]))


@pytest.mark.parametrize(("edit", "match"), [
    (_nan_gain, "gains"), (_huge_block, "data size"), (_wrong_type, "type attribute"),
    (_missing_block, "block0001"), (_bad_names, "attribute_names"),
])
def test_bad_gtsdf_refused(tmp_path, edit, match):
    with pytest.raises(ReadError, match=match):
        read_gtsdf(_edit_h5(_gtsdf(), tmp_path, edit), "bad.hdf5")


def test_gtsdf_wrong_magic_and_truncation():
    good = _gtsdf()
    with pytest.raises(ReadError, match="magic"):
        read_gtsdf(b"PK" + good[2:])
    with pytest.raises(ReadError, match="HDF5 content"):
        read_gtsdf(good[: len(good) // 2])


_FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _mutate(data: st.DataObject, buf: bytes) -> bytes:
    b = bytearray(buf[: data.draw(st.integers(0, len(buf)), "cut")])
    for _ in range(data.draw(st.integers(0, 6), "flips")):
        if b:
            b[data.draw(st.integers(0, len(b) - 1))] = data.draw(st.integers(0, 255))
    return bytes(b)


def _only_read_errors(read, *args):
    try:
        ts = read(*args)
    except ReadError:
        return
    assert ts.data.shape == (ts.time.size, ts.n_channels) and np.all(np.diff(ts.time) > 0)


@_FUZZ
@given(st.data(), st.sampled_from([2, 3, 4]))
def test_fuzz_outb(data, file_id):
    _only_read_errors(read_outb, _mutate(data, _outb(file_id)), "fuzz.outb")


@_FUZZ
@given(st.data())
def test_fuzz_hawc2(data):
    sel = _mutate(data, _small_sel().encode("latin-1")).decode("latin-1")
    _only_read_errors(read_hawc2, sel, _mutate(data, b"\1\0" * 280), "fuzz.sel")


@_FUZZ
@given(st.data())
def test_fuzz_out_ascii(data):
    text = (FIXTURES / "AOC_WSt.out").read_bytes()[:3000]
    _only_read_errors(read_out, _mutate(data, text).decode("latin-1"), "fuzz.out")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzz_gtsdf(data):
    _only_read_errors(read_gtsdf, _mutate(data, _gtsdf()), "fuzz.hdf5")


def test_cli_refuses_bad_file_and_stores_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.outb"
    bad.write_bytes(_outb()[:-3])
    good = FIXTURES / "AOC_WSt.outb"
    store_dir = tmp_path / "store"
    rc = main(["runs", "import", str(good), str(bad), "--cache-dir", str(store_dir)])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "bad.outb: file size" in err
    assert Store(store_dir).keys() == []  # the good file named first was not stored either
