"""HAWC2 .sel/.dat and gtsdf readers against wetb (DTU's own readers, a test-time oracle only: GPL,
never imported by tlac_core) on the test files wetb ships, and the gtsdf writer read back by wetb."""

from __future__ import annotations

import numpy as np
import pytest
from io_helpers import gtsdf_test_file, hawc2io

from tlac_core.io import ReadError, parse_sel, read_gtsdf, read_result, write_gtsdf

wetb_gtsdf = pytest.importorskip("wetb.gtsdf", reason="wetb is the oracle: test.sh installs it")
from wetb.hawc2.Hawc2io import ReadHawc2  # noqa: E402


@pytest.mark.parametrize(("stem", "fmt"), [("Hawc2bin", "hawc2-binary"), ("Hawc2ascii", "hawc2-ascii")])
@pytest.mark.parametrize("named", [".sel", ".dat"])
def test_sel_dat_matches_wetb(stem, fmt, named):
    src = read_result(hawc2io(stem + named))
    ts = src.series
    w = ReadHawc2(str(hawc2io(stem)))
    assert ts.fmt == fmt and ts.tool_version == "HAWC2AERO 2.4w"
    assert [ts.names, ts.units, ts.descriptions] == w.ChInfo
    np.testing.assert_array_equal(ts.time, w.t)
    np.testing.assert_array_equal(ts.data, w.ReadAll())
    assert set(src.companions) == {stem + (".dat" if named == ".sel" else ".sel")}


def test_hawc2_12_channel_table_is_one_column_right():
    """HAWC2 12.4 .sel (DTU 10 MW, wetb's chantest 3): names/units read whole despite the shift."""
    h = parse_sel(hawc2io("hawc2bin_chantest_3.sel").read_text(encoding="latin-1"))
    assert h["version"] == "HAWC2MB 12.4" and (h["scans"], h["channels"], h["duration"]) == (30000, 294, 600.0)
    assert (h["names"][1], h["units"][1], h["descriptions"][1]) == ("bea1 angle", "deg", "shaft_rot angle")
    assert h["names"][9] == "Omega" and h["units"][9] == "rad/s"
    # wetb's channel table of the same file (its unit column) agrees on every channel
    import csv
    with open(hawc2io("hawc2bin_chantest_3.ch_df.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["units"] for r in rows] == h["units"]


def test_gtsdf_matches_wetb():
    path = gtsdf_test_file()
    ts = read_result(path).series
    t, data, info = wetb_gtsdf.load(str(path))
    assert ts.fmt == "gtsdf" and ts.names == info["attribute_names"] and ts.units == info["attribute_units"]
    np.testing.assert_array_equal(ts.time, t)
    np.testing.assert_array_equal(ts.data, data)


@pytest.mark.parametrize("dtype", ["uint16", "float64"])
def test_gtsdf_writer_read_by_wetb(tmp_path, dtype):
    rng = np.random.default_rng(5)
    t = 0.02 * np.arange(1, 501)
    data = np.column_stack([rng.normal(3.0, 2.0, t.size), np.full(t.size, -1.5), np.cos(t)])
    data[7, 2] = np.nan
    p = tmp_path / "w.hdf5"
    p.write_bytes(write_gtsdf(t, ["a", "b", "c"], ["m", "N", "-"], ["da", "db", "dc"], data, dtype=dtype))
    tw, dw, info = wetb_gtsdf.load(str(p), dtype=np.float64)
    assert info["attribute_names"] == ["a", "b", "c"] and info["attribute_units"] == ["m", "N", "-"]
    np.testing.assert_allclose(tw, t, rtol=0, atol=1e-12)
    assert np.isnan(dw[7, 2]) and np.isnan(read_gtsdf(p.read_bytes()).data[7, 2])
    ok = ~np.isnan(data)
    step = (np.nanmax(data, axis=0) - np.nanmin(data, axis=0)) / 65534.0
    tol = 0.0 if dtype == "float64" else 0.5 * step + 1e-12
    assert np.all(np.abs(dw - data)[ok] <= np.broadcast_to(tol, data.shape)[ok])
    np.testing.assert_array_equal(read_gtsdf(p.read_bytes()).data[ok], dw[ok])


@pytest.mark.parametrize("number_width", [6, 7])  # 11.x and 12.x channel tables
def test_full_width_fields_parse_in_both_layouts(number_width):
    """A name filling its 31 columns and a unit filling its 11 come out whole in both layouts."""
    text = hawc2io("Hawc2bin.sel").read_text(encoding="latin-1")
    lines, h0 = text.splitlines(), parse_sel(text)
    name, unit = "N" * 30 + "x", "kNm/rad^2.x"
    h0["names"][1], h0["units"][1], h0["descriptions"][1] = name, unit, "a description"
    for i in range(h0["channels"]):  # the whole table in the layout under test
        lines[12 + i] = f"{i + 1:{number_width}d}      {h0['names'][i]:<31}{h0['units'][i]:<11}{h0['descriptions'][i]}"
    h = parse_sel("\n".join(lines))
    assert (h["names"][1], h["units"][1], h["descriptions"][1]) == (name, unit, "a description")


def test_channel_numbers_must_count_up():
    lines = hawc2io("Hawc2bin.sel").read_text(encoding="latin-1").splitlines()
    lines[14] = lines[14].replace("     3  ", "     4  ", 1)
    with pytest.raises(ReadError, match="channel line 15"):
        parse_sel("\n".join(lines), "bad.sel")
