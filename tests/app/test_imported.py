"""Imported sets in the dashboard (app.services.imported, app.views.imported): OpenFAST fixtures
imported with `tlac runs import` into a temporary store; the set chooser lists each set under
its label, the Imported tab's figures hold the file's values (read independently with
openfast-io, converted by hand: the OpenFAST map's kN m -> N m, shown in MN m), the other tabs
say they do not apply, and the exports carry the set's name. No simulated run is needed."""

from __future__ import annotations

import base64
import io
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import rainflow
from dash.exceptions import PreventUpdate
from openfast_io.FAST_output_reader import FASTOutputFile

from app.services import SIMULATED, Services
from app.views import imported
from app.views.run import run_bar
from app.views.zoom import zoom_patch
from tests.app.conftest import SMALL_SET, SMALL_THRESHOLD_SET
from tlac_core.cli import main as tlac_main
from tlac_core.schema import dump_toml

#: the OpenFAST fixtures of the readers' tests (NREL/pCrunch, Apache-2.0: see LICENSE-pCrunch.txt there)
FIXTURES = Path(__file__).resolve().parents[1] / "core" / "io" / "fixtures"
TEST2 = FIXTURES / "Test2.outb"
T2 = "imported: T2, openfast-outb-2, Test2.outb"
AOC = "imported: AOC, openfast-out, AOC_WSt.out"
MIXED = "imported: mixed, openfast-outb-2/openfast-outb-4, Test2.outb, DLC1.1_0_NREL5MW_OC3_spar_0.outb"


def _columns(path: Path) -> dict[str, np.ndarray]:
    o = FASTOutputFile(str(path))
    return {n: o.data[:, i] for i, n in enumerate(o.info["attribute_names"])}


def _import(cache: Path, *argv: str) -> None:
    assert tlac_main(["runs", "import", *argv, "--cache-dir", str(cache)]) == 0


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """A store with Test2.outb (OpenFAST map, label T2), AOC_WSt.out (label AOC, no map) and two
    runs of two formats on different time grids under one label."""
    root = tmp_path_factory.mktemp("imported")
    cache = root / "cache"
    _import(cache, str(TEST2), "--channel-map", "openfast", "--turbine", "nrel5mw", "--label", "T2")
    _import(cache, str(FIXTURES / "AOC_WSt.out"), "--label", "AOC")
    _import(cache, str(TEST2), str(FIXTURES / "DLC1.1_0_NREL5MW_OC3_spar_0.outb"), "--channel-map", "openfast",
            "--label", "mixed")
    set_file, thr_file = root / "small.toml", root / "small-threshold.toml"
    set_file.write_text(dump_toml(SMALL_SET), encoding="utf-8")
    thr_file.write_text(dump_toml(SMALL_THRESHOLD_SET), encoding="utf-8")
    svc = Services(cache, str(set_file), threshold_set=str(thr_file), n_boot=20)
    ids_by_title = {o["label"]: o["value"] for o in imported.set_options(svc)}
    return SimpleNamespace(svc=svc, ids=ids_by_title, cols=_columns(TEST2))


def _fig(world, title: str, figure: str, run: int = 0, channels=()):
    out = imported.update(world.svc, imported.VIEW, world.ids[title], run, list(channels))
    i = imported.FIGURES.index(figure)
    return out[3 * i], out[3 * i + 1], out[3 * i + 2]


def test_the_set_chooser_lists_each_imported_set_under_its_label(world):
    labels = [o["label"] for o in imported.set_options(world.svc)]
    assert labels[0].startswith("simulated: small")
    assert labels[1:] == [T2, AOC, MIXED]  # in import order
    assert imported.run_controls(world.svc, world.ids[T2]) == [[{"label": "Test2.outb", "value": 0}], 0]


def test_time_series_holds_the_file_channel_values(world):
    channels = ["RootMyc1", "blade_root_moop_2"]
    fig, caption, config = _fig(world, T2, "imported-timeseries", channels=channels)
    c = world.cols
    own, mapped = imported.built(world.svc, "imported-timeseries", world.ids[T2], 0, channels).figure.data
    np.testing.assert_array_equal(own.x, c["Time"])
    np.testing.assert_array_equal(own.y, c["RootMyc1"])  # the file's own channel, its unit (kN m)
    np.testing.assert_allclose(mapped.y, 1e-3 * c["RootMyc2"], rtol=1e-12)  # kN m -> N m (map) -> MN m (shown)
    # the page draws the 6,001 samples at the screen's resolution: samples at their times, peaks kept
    for drawn, full in zip(fig.data, (own, mapped), strict=True):
        at = np.searchsorted(full.x, drawn.x)
        assert len(drawn.x) < len(full.x) and np.array_equal(np.asarray(full.x)[at], drawn.x)
        np.testing.assert_array_equal(np.asarray(full.y)[at], drawn.y)
        assert (max(drawn.y), min(drawn.y)) == (max(full.y), min(full.y))
    assert "zoom in to see every sample" in caption
    # zoomed to 100-110 s: every sample in view, from the file
    patch = zoom_patch(world.svc, "imported-timeseries", {"view": {"xaxis2": [100, 110]}}, world.ids[T2], 0,
                       channels).to_plotly_json()
    ops = {tuple(op["location"]): op["params"]["value"] for op in patch["operations"]}
    x = np.frombuffer(base64.b64decode(ops["data", 0, "x"]["bdata"]))
    y = np.frombuffer(base64.b64decode(ops["data", 0, "y"]["bdata"]))
    inside = (c["Time"] >= 100) & (c["Time"] <= 110)
    np.testing.assert_array_equal(x[(x >= 100) & (x <= 110)], c["Time"][inside])
    np.testing.assert_array_equal(y[(x >= 100) & (x <= 110)], c["RootMyc1"][inside])
    assert fig.layout.title.text.startswith(T2) and caption.startswith(T2)
    assert fig.layout.yaxis.title.text == "RootMyc1 [kN·m]" and fig.layout.yaxis2.title.text.endswith("[MN m]")
    assert config["toImageButtonOptions"]["filename"] == "imported-timeseries_imported_t2_openfast-outb-2_test2_outb"


def test_channel_picker_offers_the_file_and_mapped_channels(world):
    options, value = imported.channel_controls(world.svc, world.ids[T2], 0, None)
    assert value == ["blade_root_moop_1", "tower_base_fa", "rotor_speed", "pitch"]
    labels = {o["value"]: o["label"] for o in options}
    assert labels["RootMyc1"] == "RootMyc1 [kN·m]" and labels["tower_base_fa"] == "tlac: tower_base_fa [N m]"
    assert len(options) == 112 + 16  # every channel of the file, then the OpenFAST map's
    assert imported.channel_controls(world.svc, world.ids[T2], 0, ["GenPwr", "nope"])[1] == ["GenPwr"]


def test_segment_statistics_and_exceedance_are_the_file_segment_maxima(world):
    fig, caption, _ = _fig(world, T2, "imported-segments")
    c = world.cols
    table = pd.DataFrame(dict(zip(fig.data[0].header.values, fig.data[0].cells.values, strict=True)))
    assert len(table) == 6 and caption.startswith(T2) and fig.layout.title.text.startswith(T2)
    want = [max(c[f"RootMyc{i}"][k * 1000:(k + 1) * 1000].max() for i in (1, 2, 3)) / 1e3 for k in range(6)]
    assert list(table)[4:] == ["tower FA max [MN m]", "tower FA min [MN m]", "flap (3 blades) max [MN m]",
                               "flap (3 blades) min [MN m]", "energy [MWh]", "power mean [MW]"]
    got = table["flap (3 blades) max [MN m]"].astype(float)
    np.testing.assert_allclose(got, want, rtol=5e-4)  # the table shows 4 significant digits
    fig, caption, _ = _fig(world, T2, "imported-exceedance")
    points = next(t for t in fig.data if t.name == "segment maxima" and t.xaxis in ("x2",))
    np.testing.assert_allclose(points.x, sorted(want, reverse=True), rtol=1e-12 * 1e3)
    assert "one run: no bootstrap band" in caption


def test_dels_and_energy_against_rainflow_and_the_trapezoid(world):
    c = world.cols
    t = c["Time"]
    fig, caption, _ = _fig(world, T2, "imported-energy")
    assert fig.data[0].y[0] == pytest.approx(np.trapezoid(1e3 * c["GenPwr"], t) / 3.6e9, rel=1e-12)  # kW -> W -> MWh
    assert caption.startswith(T2)
    fig, caption, _ = _fig(world, T2, "imported-dels")
    bar = fig.data[0]
    cycles = rainflow.count_cycles(1e3 * c["TwrBsMyt"])
    del_tower = (sum(n * s**4 for s, n in cycles) / (t[-1] - t[0])) ** 0.25
    assert bar.name == "Test2.outb"
    assert bar.y[list(bar.x).index("tower-bottom fore-aft (m = 4)")] == pytest.approx(1e-6 * del_tower, rel=1e-9)


def test_sets_without_a_channel_map_say_what_they_lack(world):
    title = AOC
    fig, caption, _ = _fig(world, title, "imported-timeseries",
                           channels=imported.channel_controls(world.svc, world.ids[title], 0, None)[1])
    assert len(fig.data) == 3 and all(len(tr.y) > 0 for tr in fig.data)  # the file's own first three channels
    for name in ("imported-segments", "imported-exceedance", "imported-dels", "imported-energy"):
        fig, caption, _ = _fig(world, title, name)
        assert caption.startswith(f"Not for {title}:") and "--channel-map" in caption and not fig.data


def test_runs_on_different_time_grids_say_so(world):
    title = MIXED
    _, caption, _ = _fig(world, title, "imported-energy")
    assert caption.startswith("Cannot show this figure: set: got 'imported: mixed, ") and "one time grid" in caption
    fig, _, _ = _fig(world, title, "imported-timeseries", run=1, channels=["GenPwr"])
    assert fig.layout.title.text == f"{title} · DLC1.1_0_NREL5MW_OC3_spar_0.outb"  # each run still on its own


def test_the_other_tabs_say_they_do_not_apply_and_run_is_off(world):
    tabs = ["estimation", "separation", "closed-loop", "exceedance", "energy", "history", "imported"]
    note, tab, *notes = imported.set_notes(world.svc, world.ids[T2], tabs)
    assert run_bar(SimpleNamespace(records=None, svc=None), None, None, world.ids[T2])[3] is True  # Run off
    assert tab == "imported" and note.startswith(T2) and "read-only" in note and "Run is off" in note
    assert all(n.startswith(f"Not for {T2}: ") and n.endswith("This tab shows the simulated set.") for n in notes[:-1])
    assert notes[-1] == ""
    note, _, *notes = imported.set_notes(world.svc, SIMULATED, tabs)
    assert run_bar(SimpleNamespace(records=None, svc=None), None, None, SIMULATED)[3] is False
    assert notes == [""] * len(tabs)
    _, caption, _ = imported.update(world.svc, imported.VIEW, SIMULATED, 0, [])[:3]
    assert "choose one in 'Set to view'" in caption
    with pytest.raises(PreventUpdate):
        imported.update(world.svc, "estimation", world.ids[T2], 0, [])


def test_exports_are_named_for_the_set_and_hold_the_figure_data(world):
    trigger = {"type": "export", "figure": "imported-energy", "fmt": "csv"}
    download, message = imported.export_figure(world.svc, trigger, 1, world.ids[T2], 0, [])
    assert download["filename"] == "imported-energy_imported_t2_openfast-outb-2_test2_outb.csv"
    assert message == f"Saved {download['filename']}."
    data = pd.read_csv(io.StringIO(download["content"]), comment="#")
    c = world.cols
    assert data["energy_MWh"].iloc[0] == pytest.approx(np.trapezoid(1e3 * c["GenPwr"], c["Time"]) / 3.6e9, rel=1e-9)
    with pytest.raises(PreventUpdate):  # the simulated views' buttons are app.views.exports'
        imported.export_figure(world.svc, {"type": "export", "figure": "energy", "fmt": "csv"}, 1, world.ids[T2], 0,
                               [])


def test_the_page_holds_the_chooser_the_imported_figures_and_a_note_per_tab(world, tmp_path):
    import json

    from app import ids, layout
    from app.jobs import JobRecords
    from app.settings import AppSettings
    from app.views import AppContext

    settings = AppSettings(cache_dir=world.svc.cache_dir, warm_up=False)
    actx = AppContext(svc=world.svc, records=JobRecords(tmp_path / "status", max_jobs=1, timeout_s=60),
                      settings=settings, uid="imported-test")
    text = json.dumps(layout.shell(actx).to_plotly_json(), default=lambda o: o.to_plotly_json())
    for name in imported.FIGURES:
        assert text.count(f'"{ids.graph(name)}"') == 1, name
    for tab in layout.TABS:
        assert text.count(f'"{ids.set_note(tab)}"') == 1, tab
    assert text.count(f'"id": "{ids.Ids.DATA_SET}"') == 1 and json.dumps(T2) in text
