"""OpenFAST readers against openfast-io (an independent implementation) on every fixture, the
ASCII and binary copies of one run against each other, and the writer read back by openfast-io."""

from __future__ import annotations

import numpy as np
import pytest
from io_helpers import FIXTURES, OPENFAST_FIXTURES
from openfast_io.FAST_output_reader import FASTOutputFile

from tlac_core.io import read_out, read_outb, read_result, write_outb
from tlac_core.io.openfast import tool_version_of


@pytest.mark.parametrize("name", OPENFAST_FIXTURES)
def test_reader_matches_openfast_io(name):
    path = FIXTURES / name
    ours = read_result(path).series
    theirs = FASTOutputFile(str(path))
    assert ours.names == theirs.info["attribute_names"][1:]
    assert ours.units == theirs.info["attribute_units"][1:]
    np.testing.assert_array_equal(ours.time, theirs.data[:, 0])
    np.testing.assert_array_equal(ours.data, theirs.data[:, 1:])


@pytest.mark.parametrize(("name", "fmt", "version", "shape"), [
    ("AOC_WSt.outb", "openfast-outb-3", "OpenFAST v1.0.0-450-g6bd2e0a4-dirty", (601, 27)),
    ("DLC1.1_0_NREL5MW_OC3_spar_0.outb", "openfast-outb-4", "OpenFAST v3.5.5", (801, 276)),
    ("Test2.outb", "openfast-outb-2", "FAST v7.02.00a-bjj", (6001, 112)),
])
def test_format_version_and_shape(name, fmt, version, shape):
    ts = read_result(FIXTURES / name).series
    assert (ts.fmt, ts.tool_version, ts.data.shape) == (fmt, version, shape)
    # the SOURCES.md facts: Test2 runs 60-660 s at 10 Hz
    if name == "Test2.outb":
        assert ts.time[0] == pytest.approx(60.0) and ts.time[-1] == pytest.approx(660.0, abs=1e-4)


def test_ascii_and_binary_copies_agree():
    """AOC_WSt.out (ASCII, 4 significant digits) and .outb (float64) are the same run."""
    a = read_out((FIXTURES / "AOC_WSt.out").read_text(), "out")
    b = read_outb((FIXTURES / "AOC_WSt.outb").read_bytes(), "outb")
    assert a.names == b.names and a.units == b.units
    np.testing.assert_allclose(a.time, b.time, atol=1e-6)
    tol = 5.01e-4 * np.abs(b.data) + 1e-12  # 4 significant digits (d.ddd E+xx)
    assert np.all(np.abs(a.data - b.data) <= tol)


def test_tool_version_text():
    assert tool_version_of("generated on 1-Jan using OpenFAST, compiled ... at commit v3.5.5 linked") == \
        "OpenFAST v3.5.5"
    assert tool_version_of("no tool named here") == ""


def _series(n=601, seed=3):
    rng = np.random.default_rng(seed)
    t = 10.0 + 0.05 * np.arange(n)
    data = np.column_stack([np.sin(t), 1e4 * rng.standard_normal(n), np.full(n, 7.5), -3.0 + t])
    return t, ["Sig1", "Noise", "Const", "Ramp"], ["m", "kN-m", "-", "s"], data


@pytest.mark.parametrize("file_id", [2, 3, 4])
def test_writer_read_back_by_openfast_io(tmp_path, file_id):
    t, names, units, data = _series()
    p = tmp_path / "w.outb"
    p.write_bytes(write_outb(t, names, units, data, file_id=file_id, description="tlac test"))
    o = FASTOutputFile(str(p))
    assert o.info["attribute_names"] == ["Time", *names] and o.info["attribute_units"] == ["s", *units]
    np.testing.assert_allclose(o.data[:, 0], t, rtol=0, atol=1e-9)
    if file_id == 3:
        np.testing.assert_array_equal(o.data[:, 1:], data)
    else:  # int16 over each channel's range: within half a step (plus float32 scale rounding)
        step = np.maximum(data.max(axis=0) - data.min(axis=0), 1e-30) / 65535.0
        assert np.all(np.abs(o.data[:, 1:] - data) <= 0.51 * step + 1e-6 * np.abs(data))
        np.testing.assert_allclose(o.data[:, 3], 7.5, rtol=1e-6)  # a constant channel survives


def test_int16_writer_repacks_an_openfast_file_as_openfast_did():
    """Our FileID 2 packing (WrBinFAST's rule) of Test2's decoded values gives back FAST's own int16."""
    raw = (FIXTURES / "Test2.outb").read_bytes()
    ts = read_outb(raw)
    n_ch, nt = ts.n_channels, ts.time.size
    mine = write_outb(ts.time, ts.names, ts.units, ts.data, file_id=2, description=ts.description)
    theirs = np.frombuffer(raw[-2 * n_ch * nt:], "<i2")
    ours = np.frombuffer(mine[-2 * n_ch * nt:], "<i2")
    assert np.mean(ours == theirs) > 0.999
    assert np.max(np.abs(ours.astype(int) - theirs)) <= 1


def test_long_names_need_file_id_4():
    t, names, units, data = _series()
    with pytest.raises(ValueError, match="longer than 10"):
        write_outb(t, ["blade_root_moop_1", *names[1:]], units, data, file_id=3)
    ts = read_outb(write_outb(t, ["blade_root_moop_1", *names[1:]], units, data, file_id=4))
    assert ts.names[0] == "blade_root_moop_1"


def test_file_id_1_with_packed_time_matches_openfast_io(tmp_path):
    """FileID 1 (int16 data and an int32 packed time column), assembled field by field from the
    layout in WrBinFAST, read by both readers."""
    nt, n = 50, 2
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 5, nt))
    t_scl, t_off = 1e4, -5.0
    packed_t = np.rint(t * t_scl + t_off).astype("<i4")
    scl, off = np.array([100.0, 3.0], "<f4"), np.array([-20.0, 7.0], "<f4")
    packed = rng.integers(-32768, 32767, (nt, n)).astype("<i2")
    desc = b"made by hand"
    names = b"".join(s.ljust(10).encode() for s in ("Time", "X", "Y"))
    units = b"".join(s.ljust(10).encode() for s in ("(s)", "(m)", "(kN)"))
    blob = b"".join([np.int16(1).tobytes(), np.int32(n).tobytes(), np.int32(nt).tobytes(),
                     np.array([t_scl, t_off], "<f8").tobytes(), scl.tobytes(), off.tobytes(),
                     np.int32(len(desc)).tobytes(), desc, names, units, packed_t.tobytes(), packed.tobytes()])
    p = tmp_path / "id1.outb"
    p.write_bytes(blob)
    ours, theirs = read_outb(blob), FASTOutputFile(str(p))
    assert ours.fmt == "openfast-outb-1" and ours.names == ["X", "Y"] and ours.units == ["m", "kN"]
    np.testing.assert_array_equal(ours.time, theirs.data[:, 0])
    np.testing.assert_array_equal(ours.data, theirs.data[:, 1:])
    np.testing.assert_allclose(ours.data, (packed - off.astype(float)) / scl.astype(float))
