"""`tlac runs import` / `runs export --key`: provenance, re-import a no-op, the --json rows, round
trips through csv/outb/hdf5, and the standard analyses on an imported run checked against numbers
computed here from openfast-io's reading of the file."""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import rainflow
from openfast_io.FAST_output_reader import FASTOutputFile

from tlac_core.cli import main
from tlac_core.cli.runs_io import resolve_key
from tlac_core.io import read_result
from tlac_core.schema import ConfigError
from tlac_core.store import Store
from tlac_core.workflow.imported_analysis import analyse_imported
from tlac_core.workflow.imports import channel_table, import_files

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "io"))
from io_helpers import FIXTURES, hawc2io  # noqa: E402

TEST2 = FIXTURES / "Test2.outb"


def _cli_json(capsys, *argv) -> list[dict]:
    assert main(list(argv) + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _openfast_columns(path):
    o = FASTOutputFile(str(path))
    return {n: o.data[:, i] for i, n in enumerate(o.info["attribute_names"])}


def test_import_json_provenance_and_noop(tmp_path, capsys):
    store_dir = str(tmp_path / "s")
    rows = _cli_json(capsys, "runs", "import", str(TEST2), str(FIXTURES / "AOC_WSt.out"), "--cache-dir", store_dir)
    assert [set(r) for r in rows] == [{"key", "source", "format", "channels", "duration_s", "dt_s", "sha256"}] * 2
    r = rows[0]
    assert r["sha256"] == hashlib.sha256(TEST2.read_bytes()).hexdigest()
    assert (r["format"], r["channels"], r["source"]) == ("openfast-outb-2", 112, str(TEST2))
    assert r["duration_s"] == pytest.approx(600.0, abs=1e-4) and r["dt_s"] == pytest.approx(0.1, rel=1e-6)
    assert rows[1]["duration_s"] == pytest.approx(30.0) and rows[1]["dt_s"] == pytest.approx(0.05)
    store = Store(store_dir)
    e = store.get(r["key"])
    assert e.meta["source"]["file"] == "Test2.outb" and e.meta["source"]["tool_version"] == "FAST v7.02.00a-bjj"
    col = _openfast_columns(TEST2)
    np.testing.assert_array_equal(e["RootMyc1"], col["RootMyc1"])  # own name, file's unit
    assert e.meta["units"]["RootMyc1"][0] == "kN·m"
    before = store.keys()
    again = _cli_json(capsys, "runs", "import", str(TEST2), "--cache-dir", store_dir)
    assert again[0]["key"] == r["key"] and Store(store_dir).keys() == before


def test_mapped_channels_added_in_si(tmp_path):
    store = Store(tmp_path)
    (plan, key, added), = import_files(store, [TEST2], channel_map="openfast", turbine="nrel5mw", label="T2")
    e = store.get(key)
    col = _openfast_columns(TEST2)
    np.testing.assert_allclose(e["blade_root_moop_2"], 1e3 * col["RootMyc2"], rtol=1e-12)
    assert e.meta["units"]["blade_root_moop_2"][0] == "N m" and e.meta["mapped"]["blade_root_moop_2"]["sources"] == [
        "RootMyc2"]
    assert e.summary["turbine"] == "nrel5mw" and e.summary["label"] == "T2"
    # a different map is a different import, the same one is not
    assert import_files(store, [TEST2])[0][1] != key and import_files(store, [TEST2], channel_map="openfast",
                                                                        turbine="nrel5mw")[0][2] is False


def test_hawc2_names_kept_and_made_unique(tmp_path):
    store = Store(tmp_path)
    (plan, key, _), = import_files(store, [hawc2io("Hawc2bin.sel")])
    e = store.get(key)
    table = channel_table(e)
    assert sorted(a for a, *_ in table) == sorted(k for k in e.arrays if k != "time")
    names = [t[1] for t in sorted(table, key=lambda t: [c["array"] for c in e.meta["channels"]].index(t[0]))]
    assert names[:3] == ["Time", "WSP gl. coo.,Vy", "WSP gl. coo.,Vy"] and len(set(e.arrays)) == 29
    assert e.meta["source"]["companions"].keys() == {"Hawc2bin.dat"}


@pytest.mark.parametrize(("source", "mapping"), [
    (TEST2, ["--channel-map", "openfast"]), (TEST2, []), (hawc2io("Hawc2bin.sel"), [])],
    ids=["openfast-mapped", "openfast", "hawc2"])
@pytest.mark.parametrize(("fmt", "args", "rel"), [
    ("csv", [], 1e-8), ("outb", [], None), ("outb", ["--file-id", "3"], 0.0), ("hdf5", [], None)])
def test_round_trip(tmp_path, capsys, source, mapping, fmt, args, rel):
    """Export an imported run and import the file again: the same channels in the same order, with
    names, units and values (int16 / uint16 packing within half a step of each channel's range;
    csv carries the stored array names)."""
    store_dir = str(tmp_path / "s")
    key = _cli_json(capsys, "runs", "import", str(source), "--cache-dir", store_dir, *mapping)[0]["key"]
    out = tmp_path / "out"
    argv = ["runs", "export", "--key", key[:10], "--format", fmt, "--output", str(out), "--cache-dir", store_dir]
    src = Store(store_dir).get(key)
    want = channel_table(src)
    file_names = read_result(source).series.names  # the tool's own names, then the mapped tlac channels
    assert len(want) == len(src.arrays) - 1 and [n for _, n, *_ in want[:len(file_names)]] == file_names
    if args == ["--file-id", "3"] and max(len(n) for _, n, *_ in want) > 10:  # FileID 3 holds 10 characters
        assert main(argv + args) == 2 and "--file-id" in capsys.readouterr().err
        return
    written = _cli_json(capsys, *argv, *args)
    if fmt == "csv":
        header = Path(written[0]["file"]).read_text().splitlines()[0].split(",")
        back = np.loadtxt(written[0]["file"], delimiter=",", skiprows=1)
        assert header[1:] == [a for a, *_ in want]
        got = [back[:, j + 1] for j in range(len(want))]
        t = back[:, 0]
    else:
        if fmt == "outb":  # what pyDatView / pCrunch users read it with
            assert FASTOutputFile(written[0]["file"]).info["attribute_names"][1:] == [n for _, n, *_ in want]
        else:
            wetb_gtsdf = pytest.importorskip("wetb.gtsdf")
            assert wetb_gtsdf.load(written[0]["file"])[2]["attribute_names"] == [n for _, n, *_ in want]
        key2 = _cli_json(capsys, "runs", "import", written[0]["file"], "--cache-dir", store_dir)[0]["key"]
        e2 = Store(store_dir).get(key2)
        back = channel_table(e2)
        assert [(n, u, d) for _, n, u, d in back] == [(n, u, d if fmt == "hdf5" else "") for _, n, u, d in want]
        got = [np.asarray(e2[a]) for a, *_ in back]
        t = e2["time"]
    np.testing.assert_allclose(t, src["time"], rtol=1e-8)
    for (a, *_), y in zip(want, got, strict=True):
        x = np.asarray(src[a])
        tol = (rel * np.abs(x) + 1e-300) if rel is not None else 0.5 * (x.max() - x.min()) / 65534 + 1e-6 * np.abs(x)
        assert np.all(np.abs(y - x) <= tol), a


def test_key_prefix_must_be_unique():
    class Keys:
        def keys(self):
            return ["abcdef" + "0" * 58, "abcdef" + "1" * 58, "123456" + "0" * 58]

    assert resolve_key(Keys(), "123456") == "123456" + "0" * 58
    with pytest.raises(ConfigError, match="matches 2"):
        resolve_key(Keys(), "abcdef")


def test_export_key_errors(tmp_path, capsys):
    assert main(["runs", "export", "--key", "abc", "--output", str(tmp_path), "--cache-dir", str(tmp_path)]) == 2
    assert "--key" in capsys.readouterr().err
    assert main(["runs", "export", "--key", "0" * 64, "--format", "csv", "--file-id", "3", "--output",
                 str(tmp_path), "--cache-dir", str(tmp_path)]) == 2
    assert "--file-id" in capsys.readouterr().err


def test_analyses_on_an_imported_run(tmp_path):
    """Segment maxima, energy and the tower DEL of the imported run equal the same numbers computed
    here from openfast-io's columns (in kN m and kW) with the rainflow package."""
    store = Store(tmp_path)
    (_, key, _), = import_files(store, [TEST2], channel_map="openfast")
    a = analyse_imported(store, [key], segment_length=100.0, n_boot=0)
    col = _openfast_columns(TEST2)
    t = col["Time"]
    assert len(a.segments) == 6
    for k in range(6):
        sel = slice(k * 1000, (k + 1) * 1000)
        want = 1e3 * max(col[f"RootMyc{i}"][sel].max() for i in (1, 2, 3))
        assert a.segments["blade_root_moop_max"].iloc[k] == pytest.approx(want, rel=1e-12)
        assert a.segments["tower_base_fa_max"].iloc[k] == pytest.approx(1e3 * col["TwrBsMyt"][sel].max(), rel=1e-12)
    assert a.energy["energy"].iloc[0] == pytest.approx(np.trapezoid(1e3 * col["GenPwr"], t), rel=1e-12)
    cycles = rainflow.count_cycles(1e3 * col["TwrBsMyt"])
    del_tower = (sum(n * s**4 for s, n in cycles) / (t[-1] - t[0])) ** 0.25
    assert a.dels["tower_fa"].iloc[0] == pytest.approx(del_tower, rel=1e-9)
    assert set(a.curves) == {"tower_base_fa", "blade_root_moop"}
    assert a.curves["tower_base_fa"].values[0] == pytest.approx(a.segments["tower_base_fa_max"].max())
    assert math.isclose(a.runs.cases["wind_speed"].iloc[0], col["WindVxi"].mean(), rel_tol=1e-12)


def test_stats_command(tmp_path, capsys):
    """`tlac runs stats` on an imported run: the largest tower-base moment and the energy against
    openfast-io's columns."""
    store_dir = str(tmp_path / "s")
    key = _cli_json(capsys, "runs", "import", str(TEST2), "--channel-map", "openfast", "--cache-dir", store_dir)[0]
    row, = _cli_json(capsys, "runs", "stats", "--key", key["key"][:8], "--cache-dir", store_dir)
    col = _openfast_columns(TEST2)
    assert row["tower_base_fa_max_Nm"] == pytest.approx(1e3 * col["TwrBsMyt"][:6000].max(), rel=1e-12)
    assert row["energy_J"] == pytest.approx(np.trapezoid(1e3 * col["GenPwr"], col["Time"]), rel=1e-12)
    assert row["del_tower_fa_Nm"] > 0 and row["duration_s"] == pytest.approx(600.0, abs=1e-4)
    assert main(["runs", "stats", "--key", key["key"], "--segment-length", "-1", "--cache-dir", store_dir]) == 2
