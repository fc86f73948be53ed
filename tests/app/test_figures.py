"""Figure builders on small real tlac_core results (synthetic runs, real analysis): panels, axes,
units, reference lines, shading and the numbers in the data tables."""

import ast
import math
from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go
import pytest
from figure_data import TIME, results

from app.figures import (
    FigureData,
    closed_loop_timeseries,
    coherence_figure,
    compare_runs,
    energy_tables,
    error_histograms,
    estimation_timeseries,
    exceedance_figure,
    load_change_table,
    replay_summary,
    replay_timeseries,
    separability_figure,
    separation_scatter,
    tradeoff_figure,
)
from tlac_core.schema import ConfigError

R = results()
ETM_12 = 6  # ETM 12 m/s seed 1: derated in the TLAC runs
NTM_10 = 0  # never derated
MNM = 1e-6


def traces(fig, name_part):
    return [t for t in fig.data if t.name and name_part in t.name]


def shapes_with(fig, color):
    return [s for s in fig.layout.shapes if s.type == "rect" and s.fillcolor == color]


BUILDERS = {
    "estimation_timeseries": lambda: estimation_timeseries(R.baseline, 4),
    "coherence_figure": lambda: coherence_figure(R.coherence),
    "error_histograms": lambda: error_histograms(R.errors),
    "separation_scatter": lambda: separation_scatter(R.separation, R.thresholds),
    "separability_figure": lambda: separability_figure(R.separation),
    "replay_summary": lambda: replay_summary(R.replay, R.thresholds),
    "replay_timeseries": lambda: replay_timeseries(R.replay, R.baseline, ETM_12),
    "closed_loop_timeseries": lambda: closed_loop_timeseries(R.baseline, R.tlac, ETM_12),
    "closed_loop_baseline_only": lambda: closed_loop_timeseries(R.baseline, None, ETM_12),
    "exceedance_figure": lambda: exceedance_figure(R.curves_baseline, R.curves_tlac, R.compare),
    "load_change_table": lambda: load_change_table(R.compare),
    "energy_tables": lambda: energy_tables(R.loss, R.aep, R.events),
    "tradeoff_figure": lambda: tradeoff_figure(R.tradeoff),
    "compare_runs": lambda: compare_runs(R.tradeoff, tuple(R.tradeoff["setup"][:2])),
}


@pytest.mark.parametrize("name", BUILDERS)
def test_every_builder_gives_a_figure_a_table_and_a_caption(name):
    out = BUILDERS[name]()
    assert isinstance(out, FigureData)
    assert isinstance(out.figure, go.Figure) and len(out.figure.data) > 0
    assert isinstance(out.data, pd.DataFrame) and not out.data.empty
    assert (
        isinstance(out.caption, str) and len(out.caption.split()) >= 8 and out.caption.strip().endswith(".")
    )
    assert out.figure.layout.title.text
    assert out.figure.layout.template.layout.font.family  # the app's template, not plotly's default
    out.figure.to_json()  # serialisable for dcc.Graph


def test_figure_builders_import_no_dash():
    for path in (Path(__file__).resolve().parents[2] / "app" / "figures").glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
        names += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
        assert not [n for n in names if n.split(".")[0] in ("dash", "flask")], path.name


DOCUMENTED_COLUMNS = {  # as the builders' docstrings list them
    "estimation_timeseries": "time_s u_eff_mps est_u_eff_mps delta_v_per_s est_delta_v_per_s delta_h_per_s "
    "est_delta_h_per_s",
    "coherence_figure": "freq_Hz coherence_u_eff coherence_delta_v coherence_delta_h",
    "error_histograms": "channel bin_lo_per_s bin_hi_per_s count bias_per_s std_per_s",
    "separation_scatter": "kind statistic model wind_speed_mps value unit case segment seed direction_deg "
    "label",
    "replay_summary": "quantity dlc wind_speed_mps value unit",
    "replay_timeseries": "time_s u_filtered_mps delta_mean_per_s threshold_mean_per_s delta_std_per_s "
    "threshold_std_per_s power_setpoint demand long_mode",
    "exceedance_figure": "run channel kind probability load_MNm band_lower_MNm band_upper_MNm",
    "load_change_table": "channel probability baseline_MNm tlac_MNm change_MNm change_percent",
}


@pytest.mark.parametrize("name", DOCUMENTED_COLUMNS)
def test_data_tables_have_the_documented_columns(name):
    assert list(BUILDERS[name]().data.columns) == DOCUMENTED_COLUMNS[name].split()


def test_estimation_timeseries_rows_units_transient_and_data():
    out = estimation_timeseries(R.baseline, 4)
    lay = out.figure.layout
    assert [lay.yaxis.title.text, lay.yaxis2.title.text, lay.yaxis3.title.text] == [
        "U<sub>eff</sub> [m/s]",
        "δ<sub>v</sub> [1/s]",
        "δ<sub>h</sub> [1/s]",
    ]
    assert lay.xaxis.matches == "x3" and lay.xaxis2.matches == "x3" and "time [s]" in lay.xaxis3.title.text
    (transient,) = [s for s in lay.shapes if s.name == "transient (discarded)"]
    assert (transient.x0, transient.x1) == (0.0, 100.0)
    assert len(traces(out.figure, "actual")) == 3 and len(traces(out.figure, "estimated")) == 3
    np.testing.assert_array_equal(out.data["time_s"], TIME)
    np.testing.assert_array_equal(out.data["est_delta_v_per_s"], R.baseline["est_delta_v"][4])
    np.testing.assert_array_equal(out.data["u_eff_mps"], R.baseline["u_eff"][4])
    with pytest.raises(ConfigError, match="case"):
        estimation_timeseries(R.baseline, R.baseline.n_cases)


def test_coherence_log_axis_half_line_and_crossings():
    coh = R.coherence
    assert coh.crossing["u_eff"] is None and coh.crossing["delta_v"] is not None
    out = coherence_figure(coh)
    fig = out.figure
    assert fig.layout.xaxis.type == "log" and "[Hz]" in fig.layout.xaxis.title.text
    half = [s for s in fig.layout.shapes if s.type == "line" and s.y0 == 0.5 and s.y1 == 0.5]
    assert len(half) == 1
    for name in ("delta_v", "delta_h"):
        fc = coh.crossing[name]
        (marker,) = traces(fig, f"{name} crossing")
        assert marker.x == (fc,) and marker.y == (0.5,)
        assert any(math.isclose(s.x0, fc) for s in fig.layout.shapes if s.type == "line")
        assert f"{fc:.3f} Hz" in traces(fig, "falls to 0.5")[["u_eff", "delta_v", "delta_h"].index(name)].name
    assert "never" in traces(fig, "U<sub>eff</sub>")[0].name
    assert "never" in " ".join(a.text for a in fig.layout.annotations)
    keep = coh.freq > 0
    np.testing.assert_array_equal(out.data["freq_Hz"], coh.freq[keep])
    np.testing.assert_array_equal(out.data["coherence_delta_h"], coh.coherence["delta_h"][keep])
    assert np.all(out.data["freq_Hz"] > 0)  # nothing at 0 Hz on a log axis


def test_error_histograms_use_the_results_bins_and_state_bias_and_std():
    out = error_histograms(R.errors)
    fig = out.figure
    assert [a.text for a in fig.layout.annotations][:2] == [
        "δ<sub>v</sub>: estimate − actual",
        "δ<sub>h</sub>: estimate − actual",
    ]
    for k, name in enumerate(("delta_v", "delta_h")):
        s = R.errors[name].samples
        tr = fig.data[k]
        np.testing.assert_array_equal(tr.x, s.edges)
        np.testing.assert_array_equal(tr.y[:-1], s.counts)
        rows = out.data[out.data["channel"] == name]
        np.testing.assert_array_equal(rows["count"], s.counts)
        np.testing.assert_array_equal(rows["bin_lo_per_s"], s.edges[:-1])
        assert any(
            f"bias {s.bias:.3g} 1/s" in a.text and f"std {s.std:.3g} 1/s" in a.text
            for a in fig.layout.annotations
        )
        assert any(s_.type == "line" and s_.x0 == s.bias for s_ in fig.layout.shapes)
    seg = error_histograms(R.errors, per="segments")
    assert seg.data["count"].sum() == R.errors["delta_v"].segments.n + R.errors["delta_h"].segments.n


def test_separation_scatter_panels_colours_and_live_thresholds():
    from app.figures.theme import COLORS

    out = separation_scatter(R.separation, R.thresholds, quantile=0.8)
    fig = out.figure
    titles = [a.text for a in fig.layout.annotations]
    assert titles[:3] == [
        "Turbulence intensity I<sub>eff</sub>",
        "Std of the resultant shear δ",
        "Mean of the resultant shear δ",
    ]
    assert "[1/s]" in fig.layout.yaxis2.title.text and "[-]" in fig.layout.yaxis.title.text
    ntm, etm = traces(fig, "NTM"), traces(fig, "ETM")
    assert len(ntm) == len(etm) == 3
    assert {t.marker.color for t in ntm} == {COLORS["ntm"]} and {t.marker.color for t in etm} == {
        COLORS["etm"]
    }
    thr = traces(fig, "threshold (q = 0.8)")
    assert [t.xaxis for t in thr] == ["x2", "x3"] and all(t.mode == "lines+markers" for t in thr)
    table = R.thresholds.table
    np.testing.assert_allclose(thr[0].y, table.std)
    np.testing.assert_allclose(thr[1].y, table.mean)
    np.testing.assert_allclose(thr[0].x, table.wind_speeds)
    # the curves follow the ThresholdResult
    high = traces(separation_scatter(R.separation, R.thresholds_high).figure, "threshold")
    np.testing.assert_allclose(high[1].y, R.thresholds_high.table.mean)
    assert np.all(np.asarray(high[1].y) > np.asarray(thr[1].y))
    assert traces(separation_scatter(R.separation).figure, "threshold") == []
    seg = out.data[out.data["kind"] == "segment"]
    vals = R.separation.values
    np.testing.assert_array_equal(
        seg["value"],
        pd.concat([vals[vals["statistic"] == s]["value"] for s in ("I_eff", "delta_std", "delta_mean")]),
    )


def test_separability_bars_and_half_line():
    out = separability_figure(R.separation)
    fig = out.figure
    bars = [t for t in fig.data if isinstance(t, go.Bar)]
    assert len(bars) == 3 and fig.layout.barmode == "group"
    t = R.separation.table
    for bar, stat in zip(bars, ("I_eff", "delta_std", "delta_mean"), strict=True):
        np.testing.assert_allclose(bar.y, t[t["statistic"] == stat].sort_values("wind_speed")["auc"])
    assert any(s.type == "line" and s.y0 == 0.5 == s.y1 for s in fig.layout.shapes)
    assert tuple(fig.layout.yaxis.range) == (0, 1.1)
    np.testing.assert_allclose(out.data["auc"], t["auc"])


def test_replay_summary_thresholds_and_per_dlc_figures():
    out = replay_summary(R.replay, R.thresholds)
    fig = out.figure
    mean = traces(fig, "threshold of the mean")[0]
    np.testing.assert_allclose(mean.y, R.thresholds.table.mean)
    moved = traces(replay_summary(R.replay, R.thresholds_high).figure, "threshold of the mean")[0]
    np.testing.assert_allclose(moved.y, R.thresholds_high.table.mean)
    (derated,) = traces(fig, "derated time")
    (cost,) = traces(fig, "energy cost")
    by = R.replay.by_dlc
    np.testing.assert_allclose(
        derated.y, [100 * by["ntm"]["derated_fraction"], 100 * by["etm"]["derated_fraction"]]
    )
    np.testing.assert_allclose(cost.y, [by["ntm"]["energy_cost_pct"], by["etm"]["energy_cost_pct"]])
    rows = out.data.set_index(["quantity", "dlc"])
    assert rows.loc[("derated_fraction", "ETM"), "value"] == pytest.approx(
        100 * by["etm"]["derated_fraction"]
    )


def test_replay_timeseries_statistics_thresholds_and_shading():
    from app.figures.theme import COLORS

    rep = R.replay
    for case in range(R.baseline.n_cases):
        out = replay_timeseries(rep, R.baseline, case)
        derated = shapes_with(out.figure, COLORS["derated"])
        assert bool(derated) == bool(np.any(rep.power_setpoint[case] < 1 - 1e-9))
    out = replay_timeseries(rep, R.baseline, ETM_12)
    thr = traces(out.figure, "threshold")
    np.testing.assert_array_equal(thr[0].y, rep.threshold_mean[ETM_12])
    np.testing.assert_array_equal(thr[1].y, rep.threshold_std[ETM_12])
    np.testing.assert_array_equal(traces(out.figure, "replayed P")[0].y, rep.power_setpoint[ETM_12])
    np.testing.assert_array_equal(out.data["threshold_std_per_s"], rep.threshold_std[ETM_12])


def test_closed_loop_units_linked_time_and_derated_shading():
    from app.figures.theme import COLORS

    out = closed_loop_timeseries(R.baseline, R.tlac, ETM_12)
    fig, data = out.figure, out.data
    axes = [k for k in fig.layout if k.startswith("yaxis")]
    assert len(axes) == 10
    titles = " ".join(fig.layout[k].title.text for k in axes)
    for unit in ("[m/s]", "[1/s]", "[MW]", "[kN m]", "[rpm]", "[deg]", "[MN m]"):
        assert unit in titles
    assert all(fig.layout[f"xaxis{k}"].matches == "x10" for k in range(2, 10))
    np.testing.assert_allclose(data["tlac_tower_base_fa_MNm"], R.tlac["tower_base_fa"][ETM_12] * MNM)
    np.testing.assert_allclose(
        data["baseline_blade_root_moop_1_MNm"], R.baseline["blade_root_moop_1"][ETM_12] * MNM
    )
    np.testing.assert_allclose(
        data["baseline_rotor_speed_rpm"], R.baseline["rotor_speed"][ETM_12] * 30 / np.pi
    )
    np.testing.assert_allclose(data["baseline_pitch_deg"], np.degrees(R.baseline["pitch"][ETM_12]))
    np.testing.assert_allclose(data["tlac_power_electrical_MW"], R.tlac["power_electrical"][ETM_12] * MNM)
    np.testing.assert_array_equal(data["tlac_threshold_mean_per_s"], R.tlac["tlac_threshold_mean"][ETM_12])
    spans = sorted((s.x0, s.x1) for s in shapes_with(fig, COLORS["derated"]))
    assert spans == [(200.0, 260.0), (330.0, 400.0)]
    for case in range(R.baseline.n_cases):  # shaded exactly where the TLAC run's P_sp < 1
        shaded = shapes_with(closed_loop_timeseries(R.baseline, R.tlac, case).figure, COLORS["derated"])
        assert bool(shaded) == bool(np.any(R.tlac["power_setpoint"][case] < 1.0)), case
    assert shapes_with(closed_loop_timeseries(R.baseline, R.tlac, NTM_10).figure, COLORS["derated"]) == []
    assert traces(fig, "TLAC") and traces(fig, "threshold")


def test_closed_loop_pairs_cases_by_their_keys_and_shows_baseline_alone():
    from app.figures.theme import COLORS

    order = np.arange(R.tlac.n_cases)[::-1].copy()
    shuffled = R.tlac.select(np.ones(R.tlac.n_cases, bool))
    shuffled = type(shuffled)(
        shuffled.time,
        {k: v[order] for k, v in shuffled.channels.items()},
        shuffled.cases.iloc[order].reset_index(drop=True),
        shuffled.units,
    )
    a = closed_loop_timeseries(R.baseline, shuffled, ETM_12).data
    b = closed_loop_timeseries(R.baseline, R.tlac, ETM_12).data
    pd.testing.assert_frame_equal(a, b)
    alone = closed_loop_timeseries(R.baseline, None, ETM_12)
    assert "baseline" in alone.caption.lower() and "no closed-loop tlac run" in alone.caption.lower()
    assert not [c for c in alone.data.columns if c.startswith("tlac_")] and not traces(alone.figure, "TLAC")
    assert shapes_with(alone.figure, COLORS["derated"]) == []


def test_exceedance_log_axes_units_bands_and_changes():
    out = exceedance_figure(R.curves_baseline, R.curves_tlac, R.compare, per="segment")
    fig = out.figure
    assert [a.text for a in fig.layout.annotations][:3] == [
        "Tower-bottom fore-aft M<sub>x,t</sub>",
        "Blade-root flap (max of 3 blades)",
        "Shaft resultant moment",
    ]
    for k in ("", "2", "3"):
        assert fig.layout[f"yaxis{k}"].type == "log"
        assert fig.layout[f"xaxis{k}"].title.text == "load [MN m]"
    assert "per 100 s segment" in fig.layout.yaxis.title.text
    assert len(traces(fig, "baseline extremes")) == 3 and len(traces(fig, "TLAC gumbel fit")) == 3
    assert len(traces(fig, "seed-bootstrap band")) == 6
    tower = R.curves_tlac["tower_base_fa"]
    (pts,) = [t for t in traces(fig, "TLAC extremes") if t.xaxis == "x"]
    np.testing.assert_allclose(pts.x, tower.values * MNM)
    np.testing.assert_allclose(pts.y, tower.probability)
    rows = R.compare[R.compare["channel"] == "tower_base_fa"]
    text = " ".join(a.text for a in fig.layout.annotations)
    for r in rows.itertuples():
        assert f"p = {r.probability:g}: {r.change_percent:+.1f} %" in text
    emp = out.data[
        (out.data["run"] == "baseline")
        & (out.data["kind"] == "empirical")
        & (out.data["channel"] == "shaft_resultant")
    ]
    np.testing.assert_allclose(emp["load_MNm"], R.curves_baseline["shaft_resultant"].values * MNM)
    alone = exceedance_figure(R.curves_baseline, None)
    assert not traces(alone.figure, "TLAC") and "no TLAC run" in alone.caption


def test_load_change_table_numbers():
    out = load_change_table(R.compare)
    (table,) = out.figure.data
    assert isinstance(table, go.Table) and "change [%]" in table.header.values
    np.testing.assert_allclose(out.data["baseline_MNm"], R.compare["baseline"] * MNM)
    np.testing.assert_allclose(out.data["change_MNm"], R.compare["change"] * MNM)
    np.testing.assert_allclose(out.data["change_percent"], R.compare["change_percent"])


def test_energy_tables_numbers_and_aep_total():
    out = energy_tables(R.loss, R.aep, R.events)
    assert sum(isinstance(t, go.Table) for t in out.figure.data) == 4
    d = out.data
    by_dlc = d[d["table"] == "by_dlc"]
    np.testing.assert_allclose(by_dlc["loss_MWh"], R.loss.by_dlc["loss"] / 3.6e9)
    np.testing.assert_allclose(by_dlc["loss_percent"], R.loss.by_dlc["loss_percent"])
    total = d[d["table"] == "aep_total"].iloc[0]
    assert total["loss_percent"] == R.aep.loss_percent
    assert total["aep_baseline_MWh_per_year"] == pytest.approx(R.aep.aep_baseline / 3.6e9)
    assert d[d["table"] == "etm_total"]["loss_percent"].iloc[0] == R.aep.etm_loss_percent
    events = d[d["table"] == "events"]
    assert len(events) == len(R.events) == 6
    np.testing.assert_allclose(events["energy_lost_kWh"], R.events["energy_lost"] / 3.6e6)
    aep_table = out.figure.data[2]
    assert "ETM, all cases (apart)" in aep_table.cells.values[0]


def test_tradeoff_markers_pareto_front_and_selection():
    table = R.tradeoff
    keep = table["setup"].iloc[1]
    out = tradeoff_figure(table, selected=[keep])
    fig = out.figure
    (points,) = traces(fig, "parameter set")
    assert len(points.x) == len(table) and "quantile = 0.7" in points.hovertext[0]
    assert points.text[0] == f"setup {table['setup'].iloc[0]}"  # without labels: the one name
    (front,) = traces(fig, "Pareto front")
    expected = table[table["pareto"]].sort_values("energy_loss_aep_pct")
    np.testing.assert_allclose(front.x, expected["energy_loss_aep_pct"])
    np.testing.assert_allclose(front.y, expected["tower_fa_reduction_pct"])
    assert np.all(np.diff(front.x) >= 0) and len(front.x) == 4
    (sel,) = traces(fig, "selected")
    assert sel.x == (table["energy_loss_aep_pct"].iloc[1],)
    assert "[%]" in fig.layout.xaxis.title.text and "[%]" in fig.layout.yaxis.title.text
    assert out.data["selected"].tolist() == [False, True, False, False, False]
    assert not traces(tradeoff_figure(table).figure, "selected")
    with pytest.raises(ConfigError, match="column"):
        tradeoff_figure(table, cost="no_such_column")


def test_compare_runs_side_by_side():
    a, b = R.tradeoff["setup"].iloc[0], R.tradeoff["setup"].iloc[3]
    out = compare_runs(R.tradeoff, (a, b))
    d = out.data.set_index("field")
    assert d.loc["quantile", a] == 0.7 and d.loc["quantile", b] == 0.8 and d.loc["quantile", "differs"]
    assert not d.loc["t_bs", "differs"] and d.loc["t_bs", "kind"] == "parameter"
    assert d.loc["energy_loss_aep_pct", "kind"] == "figure"
    (table,) = out.figure.data
    assert table.header.values[1:] == (f"A · setup {a}", f"B · setup {b}", "B − A")
    assert "t_bs [s]" in table.cells.values[0]
    with pytest.raises(ConfigError, match="keys"):
        compare_runs(R.tradeoff, (a, "feedfeedfeed"))


@pytest.mark.parametrize("n_events", [1, 60])
def test_energy_tables_get_the_height_their_rows_need(n_events):
    """No table of the Energy tab is clipped: each one's domain holds its header and every row
    (plotly draws a table in its domain and scrolls or cuts what does not fit), also with many
    derating events."""
    events = pd.concat([R.events] * n_events, ignore_index=True) if len(R.events) else R.events
    fig = energy_tables(R.loss, R.aep, events).figure
    plot_px = fig.layout.height - fig.layout.margin.t - fig.layout.margin.b
    for tr in fig.data:
        rows = len(tr.cells.values[0])
        y0, y1 = tr.domain.y
        header, row = tr.header.height or 28, tr.cells.height or 20  # (plotly's defaults)
        assert (y1 - y0) * plot_px >= header + row * rows - 1e-6, (tr.header.values, rows)


def test_tradeoff_axes_hold_zero_and_tick_percentages_as_such():
    """Markers at x = 0 are not cut off, an energy gain (negative loss) stays on the plot, and a
    percentage axis reads 0.0009 %, not "900µ"; points carry the labels given (what differs)."""
    table = R.tradeoff.copy()
    table["energy_loss_aep_pct"] = [0.0, 0.0009, -0.0004, 0.0012, 0.0003]
    labels = [f"q {q:g}" for q in table["quantile"]]
    fig = tradeoff_figure(table, labels=labels).figure
    lo, hi = fig.layout.xaxis.range
    assert lo < -0.0004 and hi > 0.0012  # every marker inside, with a margin beyond the extremes and 0
    assert 0.0 - lo > 0.05 * (0.0012 + 0.0004)
    for axis in (fig.layout.xaxis, fig.layout.yaxis):
        assert axis.ticksuffix == " %" and axis.exponentformat == "none" and axis.tickformat == ".3~g"
    (points,) = traces(fig, "parameter set")
    assert list(points.text) == labels and "text" in points.mode
    with pytest.raises(ConfigError, match="labels"):
        tradeoff_figure(table, labels=labels[:2])


def test_compare_runs_reads_at_three_digits_with_units_and_one_sign_convention():
    table = R.tradeoff.copy()
    table["del_tower_fa_pct"] = [-1.23456, 0.5, 2.0, -0.0004567, 3.0]
    table["derated_etm"] = [0.123456, 0.2, 0.3, 0.4, 0.5]
    table["energy_loss_etm_pct"] = [1234.5678, 0.8, 1.2, 0.0123456, 0.2]
    a, b = table["setup"].iloc[0], table["setup"].iloc[3]
    out = compare_runs(table, (a, b), labels=("q 0.7 / p_lim 0.8", "q 0.8 / p_lim 0.9"))
    (tab,) = out.figure.data
    rows = {title: (x, y, d) for title, x, y, d in zip(*tab.cells.values, strict=True)}
    assert rows["quantile [-]"] == ("0.7", "0.8", "+0.1")
    assert rows["tower-bottom fore-aft extreme change at p = 0.01 [%]"] == ("-9", "-5", "+4")
    assert rows["tower-bottom fore-aft DEL change [%]"] == ("-1.23", "-0.000457", "+1.23")
    assert rows["derated time ETM [%]"] == ("12.3", "40", "+27.7")
    assert rows["energy loss ETM [%]"] == ("1,235", "0.0123", "-1,235")
    assert rows["energy loss AEP-weighted (NTM) [%]"] == ("0.4", "0.3", "-0.1")
    titles = list(tab.cells.values[0])
    assert not any("reduction" in t for t in titles)  # the opposite-signed repeat of the tower change is gone
    assert all("[" in t for t in titles if t not in ("population", "statistics", "ub_mode", "strategy",
                                                     "long_buffer", "on the Pareto front"))
    assert tab.header.values[1] == f"A · setup {a}<br>q 0.7 / p_lim 0.8"
