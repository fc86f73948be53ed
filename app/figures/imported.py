"""Figures of an imported set (other tools' runs): time series of chosen channels, the segment
statistics table, the exceedance of the segment maxima, the DELs and the energy per run.

Every title starts with the set's name (``imported: <label>, <format>, <file>``) and
:func:`imported_export_name` puts it in the download names, so an imported figure is never taken
for one of tlac's own runs.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import FigureData, _slug, column, label_of, to_display
from app.figures.theme import COLORS, apply
from tlac_core.analysis.exceedance import ExceedanceCurve

__all__ = ["imported_export_name", "series_figure", "segments_figure", "imported_exceedance_figure", "dels_figure",
           "imported_energy_figure", "SEGMENT_LOADS", "DEL_LABELS"]

#: load channel -> its short name in the table, for the segment maxima and minima shown (those present)
SEGMENT_LOADS = {"tower_base_fa": "tower FA", "blade_root_moop": "flap (3 blades)", "shaft_resultant": "shaft"}
#: DEL name -> label (Woehler exponent as tlac_core.analysis.fatigue uses it)
DEL_LABELS = {"tower_fa": "tower-bottom fore-aft (m = 4)", "blade_flap": "blade-root flap, one blade (m = 10)",
              "shaft": "shaft (m = 4)"}
_UNIT_OF = {"MNm": "MN m", "MWh": "MWh", "MW": "MW", "s": "s"}
_RUN_COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#5B5B5B")


def imported_export_name(figure: str, set_title: str, ext: str) -> str:
    """A safe download name holding the set's name, e.g.
    ``imported-energy_imported_t2_openfast-outb-2_test2_outb.csv`` (only [a-z0-9_.-], one dot)."""
    f = _slug(figure, 40) or "figure"
    t = _slug(set_title, 100)
    e = re.sub(r"[^a-z0-9]+", "", str(ext).lower())[:8] or "dat"
    return f"{f}_{t}.{e}" if t else f"{f}.{e}"


def _display(values, unit: str) -> tuple[np.ndarray, str]:
    """SI values in the app's display units; any other unit (a file's own) unchanged."""
    return to_display(values, unit) if unit in ("N m", "rad", "rad/s", "W", "J") else (np.asarray(values, float), unit)


def series_figure(set_title: str, run_name: str, time, series: Sequence[tuple[str, str, np.ndarray]]) -> FigureData:
    """One panel per channel (``series``: name, unit, values on ``time`` [s]), shared time axis.
    Data (long): ``time_s``, ``channel``, ``unit``, ``value`` (the plotted, display-unit values)."""
    n = max(len(series), 1)
    fig = make_subplots(rows=n, cols=1, shared_xaxes=True, vertical_spacing=min(0.06, 0.3 / n))
    frames = []
    t = np.asarray(time, float)
    for i, (name, unit, values) in enumerate(series, start=1):
        y, shown = _display(values, unit)
        fig.add_trace(go.Scatter(x=t, y=y, mode="lines", name=name, line=dict(width=1.2, color=_RUN_COLORS[
            (i - 1) % len(_RUN_COLORS)]), hovertemplate=f"{name}: %{{y:.4g}} {shown}, t = %{{x:.2f}} s<extra></extra>"),
            row=i, col=1)
        fig.update_yaxes(title_text=f"{name} [{shown}]" if shown else name, row=i, col=1)
        frames.append(pd.DataFrame({"time_s": t, "channel": name, "unit": shown, "value": y}))
    fig.update_xaxes(title_text="time [s]", row=n, col=1)
    apply(fig, f"{set_title} · {run_name}", height=max(300, 170 * n + 90), legend_rows=0, showlegend=False)
    data = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["time_s", "channel", "unit",
                                                                                    "value"])
    return FigureData(fig, data, "")


def _header(col: str) -> str:
    """A table header from a unit-bearing column name: ``blade_root_moop_max_MNm`` -> ``flap (3
    blades) max [MN m]``."""
    m = re.fullmatch(r"(.*?)_?(MNm|MWh|MW|s)", col)
    name, unit = (m[1], _UNIT_OF[m[2]]) if m else (col, "")
    for load, short in SEGMENT_LOADS.items():
        if name.startswith(load + "_"):
            name = f"{short} {name[len(load) + 1:]}"
    name = name.replace("_", " ")
    return f"{name} [{unit}]" if unit else name


def segments_figure(set_title: str, segments: pd.DataFrame, segment_length: float,
                    run_names: Sequence[str]) -> FigureData:
    """Per run (``run_names[case]``) and segment: time span, the maxima and minima of the mapped loads [MN m], energy
    [MWh] and mean power [MW] (the columns present). Data: the same table."""
    cols = {"run": [run_names[int(c)] for c in segments["case"]], "segment": segments["segment"].astype(int),
            "t_start_s": segments["t_start"].astype(float), "t_end_s": segments["t_end"].astype(float)}
    for load in SEGMENT_LOADS:
        for end in ("max", "min"):
            c = f"{load}_{end}"
            if c in segments and np.isfinite(segments[c].to_numpy(float)).any():
                cols[column(c, "MN m")] = to_display(segments[c].to_numpy(float), "N m", "MN m")[0]
    for c, si, disp in (("energy", "J", "MWh"), ("power_mean", "W", "MW")):
        if c in segments and np.isfinite(segments[c].to_numpy(float)).any():
            cols[column(c, disp)] = to_display(segments[c].to_numpy(float), si, disp)[0]
    data = pd.DataFrame(cols)
    header = [_header(c) for c in data]
    cells = [[f"{v:.4g}" for v in data[c]] if pd.api.types.is_float_dtype(data[c]) else data[c].tolist()
             for c in data]
    fig = go.Figure(go.Table(header=dict(values=header, fill_color=COLORS["table_header"], align="left"),
                             cells=dict(values=cells, align="left")))
    apply(fig, f"{set_title} · segment statistics ({segment_length:g} s segments)",
          height=min(700, 120 + 28 * (len(data) + 1)), legend_rows=0)
    return FigureData(fig, data, "")


def imported_exceedance_figure(set_title: str, curves: Mapping[str, ExceedanceCurve], per: str) -> FigureData:
    """One panel per mapped extreme-load channel: the segment maxima (points), the fitted curve
    and (several runs) the run-bootstrap band, load [MN m] against exceedance probability (log).
    Data (long): ``channel``, ``kind`` (empirical / fit), ``probability``, ``load_MNm``, band."""
    names = list(curves)
    fig = make_subplots(rows=1, cols=len(names), subplot_titles=[label_of(n) for n in names],
                        horizontal_spacing=0.08)
    frames = []
    for j, name in enumerate(names, start=1):
        c = curves[name]
        lo, hi = to_display(c.band_lower, "N m", "MN m")[0], to_display(c.band_upper, "N m", "MN m")[0]
        if np.isfinite(lo).any():
            fig.add_trace(go.Scatter(x=np.concatenate([lo, hi[::-1]]), y=np.concatenate([c.p_grid, c.p_grid[::-1]]),
                                     mode="lines", fill="toself", fillcolor=COLORS["band_baseline"], line=dict(width=0),
                                     hoverinfo="skip", name=f"{100 * c.confidence:.0f} % run-bootstrap band",
                                     showlegend=j == 1), row=1, col=j)
        fitted = to_display(c.fitted, "N m", "MN m")[0]
        values = to_display(c.values, "N m", "MN m")[0]
        fig.add_trace(go.Scatter(x=fitted, y=c.p_grid, mode="lines", line=dict(color=COLORS["baseline"], width=2),
                                 name=f"{c.distribution} fit", showlegend=j == 1), row=1, col=j)
        fig.add_trace(go.Scatter(x=values, y=c.probability, mode="markers", name="segment maxima",
                                 marker=dict(color=COLORS["baseline"], size=6), showlegend=j == 1,
                                 hovertemplate="%{x:.3f} MN m, p = %{y:.3g}<extra></extra>"), row=1, col=j)
        fig.update_xaxes(title_text="load [MN m]", row=1, col=j)
        frames += [pd.DataFrame({"channel": name, "kind": "empirical", "probability": c.probability,
                                 "load_MNm": values}),
                   pd.DataFrame({"channel": name, "kind": "fit", "probability": c.p_grid, "load_MNm": fitted,
                                 "band_lower_MNm": lo, "band_upper_MNm": hi})]
    fig.update_yaxes(type="log", dtick=1, title_text=f"exceedance probability {per}", row=1, col=1)
    for j in range(2, len(names) + 1):
        fig.update_yaxes(type="log", dtick=1, row=1, col=j)
    apply(fig, f"{set_title} · extreme-load exceedance", height=430, panel_titles=True)
    return FigureData(fig, pd.concat(frames, ignore_index=True), "")


def dels_figure(set_title: str, dels: pd.DataFrame, run_names: Sequence[str]) -> FigureData:
    """1 Hz damage-equivalent loads [MN m] per fatigue channel (groups) and run (bars, one per row
    of ``dels``, named ``run_names``).
    Data (long): ``run``, ``channel``, ``duration_s``, ``del_MNm``."""
    names = [n for n in DEL_LABELS if n in dels.columns]
    fig = go.Figure()
    rows = []
    for i, ((_, r), run) in enumerate(zip(dels.iterrows(), run_names, strict=True)):
        vals = to_display(np.array([r[n] for n in names], float), "N m", "MN m")[0]
        fig.add_trace(go.Bar(x=[DEL_LABELS[n] for n in names], y=vals, name=run,
                             marker_color=_RUN_COLORS[i % len(_RUN_COLORS)],
                             hovertemplate="%{x}: %{y:.4g} MN m<extra>%{fullData.name}</extra>"))
        rows += [{"run": run, "channel": n, "duration_s": float(r["duration"]), "del_MNm": float(v)}
                 for n, v in zip(names, vals, strict=True)]
    fig.update_yaxes(title_text="1 Hz DEL [MN m]")
    apply(fig, f"{set_title} · damage-equivalent loads", height=400, barmode="group")
    return FigureData(fig, pd.DataFrame(rows, columns=["run", "channel", "duration_s", "del_MNm"]), "")


def imported_energy_figure(set_title: str, energy: pd.DataFrame, run_names: Sequence[str]) -> FigureData:
    """Energy [MWh] of each run (bars, one per row of ``energy``, named ``run_names``; mean power
    [MW] in the hover and the table).
    Data: ``run``, ``duration_s``, ``energy_MWh``, ``power_mean_MW``."""
    e = to_display(energy["energy"].to_numpy(float), "J", "MWh")[0]
    p = to_display(energy["power_mean"].to_numpy(float), "W", "MW")[0]
    labels = [str(n) for n in run_names]
    fig = go.Figure(go.Bar(x=labels, y=e, marker_color=COLORS["neutral"], customdata=p,
                           hovertemplate="%{x}: %{y:.4g} MWh, mean power %{customdata:.4g} MW<extra></extra>"))
    fig.update_yaxes(title_text="energy [MWh]")
    fig.update_xaxes(title_text="run")
    apply(fig, f"{set_title} · energy per run", height=360, legend_rows=0)
    data = pd.DataFrame({"run": labels, "duration_s": energy["duration"].to_numpy(float), "energy_MWh": e,
                         "power_mean_MW": p})
    return FigureData(fig, data, "")
