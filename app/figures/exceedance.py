"""Exceedance probability of the extreme loads, baseline vs TLAC, and the table of load changes."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import FigureData, empty_figure, label_of, to_display
from app.figures.theme import COLORS, apply
from tlac_core.analysis.exceedance import EXTREME_CHANNELS, ExceedanceCurve
from tlac_core.schema import ConfigError

__all__ = ["exceedance_figure", "load_change_table", "EXCEEDANCE_CHANNELS"]

#: Panel order: tower-bottom fore-aft, blade-root flap, shaft.
EXCEEDANCE_CHANNELS = tuple(EXTREME_CHANNELS)
_PER = {"segment": "per 100 s segment", "run": "per run", None: "per block"}
_DATA_COLUMNS = ["run", "channel", "kind", "probability", "load_MNm", "band_lower_MNm", "band_upper_MNm"]


def _mnm(x) -> np.ndarray:
    return to_display(x, "N m", "MN m")[0]


def _curve_traces(
    fig: go.Figure, curve: ExceedanceCurve, run: str, col: int, first: bool
) -> list[pd.DataFrame]:
    color = COLORS[run]
    name = "baseline" if run == "baseline" else "TLAC"
    lo, hi = _mnm(curve.band_lower), _mnm(curve.band_upper)
    frames = []
    if np.isfinite(lo).any():
        fig.add_trace(
            go.Scatter(
                x=np.concatenate([lo, hi[::-1]]),
                y=np.concatenate([curve.p_grid, curve.p_grid[::-1]]),
                mode="lines",
                fill="toself",
                fillcolor=COLORS[f"band_{run}"],
                line=dict(width=0),
                hoverinfo="skip",
                name=f"{name} {100 * curve.confidence:.0f} % seed-bootstrap band",
                legendgroup=f"{run}_band",
                showlegend=first,
            ),
            row=1,
            col=col,
        )
    fig.add_trace(
        go.Scatter(
            x=_mnm(curve.fitted),
            y=curve.p_grid,
            mode="lines",
            line=dict(color=color, width=2),
            name=f"{name} {curve.distribution} fit",
            legendgroup=f"{run}_fit",
            showlegend=first,
            hovertemplate=f"{name} fit: %{{x:.3f}} MN m exceeded with p = %{{y:.3g}}<extra></extra>",
        ),
        row=1,
        col=col,
    )
    fig.add_trace(
        go.Scatter(
            x=_mnm(curve.values),
            y=curve.probability,
            mode="markers",
            name=f"{name} extremes",
            legendgroup=f"{run}_points",
            showlegend=first,
            marker=dict(
                color=color,
                size=6,
                symbol="circle" if run == "baseline" else "triangle-up",
                line=dict(color="white", width=0.5),
            ),
            hovertemplate=f"{name}: %{{x:.3f}} MN m, p = %{{y:.3g}}<extra></extra>",
        ),
        row=1,
        col=col,
    )
    frames.append(
        pd.DataFrame(
            {
                "run": run,
                "channel": curve.channel,
                "kind": "empirical",
                "probability": curve.probability,
                "load_MNm": _mnm(curve.values),
            }
        )
    )
    frames.append(
        pd.DataFrame(
            {
                "run": run,
                "channel": curve.channel,
                "kind": "fit",
                "probability": curve.p_grid,
                "load_MNm": _mnm(curve.fitted),
                "band_lower_MNm": lo,
                "band_upper_MNm": hi,
            }
        )
    )
    return frames


def exceedance_figure(
    baseline: Mapping[str, ExceedanceCurve],
    tlac: Mapping[str, ExceedanceCurve] | None,
    compare_table: pd.DataFrame | None = None,
    per: str | None = None,
) -> FigureData:
    """Three panels (tower-bottom fore-aft, blade-root flap, shaft): load [MN m] against exceedance
    probability on a log axis; the extremes (points), fitted curve and bootstrap band of the
    baseline and (if given) TLAC. ``compare_table`` (:func:`tlac_core.analysis.exceedance.compare`)
    marks both fitted loads at its probabilities and writes the change on each panel. ``per``:
    "segment" or "run", the block the probabilities refer to (for the axis title).

    Data (long): ``run`` (baseline/tlac), ``channel``, ``kind`` ("empirical" points or "fit"
    curve), ``probability``, ``load_MNm``, and for the fit ``band_lower_MNm``, ``band_upper_MNm``."""
    channels = [c for c in EXCEEDANCE_CHANNELS if c in baseline] + [
        c for c in baseline if c not in EXCEEDANCE_CHANNELS
    ]
    if not channels:
        fig = empty_figure("no exceedance curves to show", "Extreme-load exceedance")
        return FigureData(fig, pd.DataFrame(columns=_DATA_COLUMNS), "No exceedance curves were computed.")
    fig = make_subplots(
        rows=1, cols=len(channels), horizontal_spacing=0.06, subplot_titles=[label_of(c) for c in channels]
    )
    frames = []
    for col, c in enumerate(channels, start=1):
        frames += _curve_traces(fig, baseline[c], "baseline", col, col == 1)
        if tlac is not None and c in tlac:
            frames += _curve_traces(fig, tlac[c], "tlac", col, col == 1)
        fig.update_xaxes(title_text="load [MN m]", row=1, col=col)
        fig.update_yaxes(
            type="log",
            row=1,
            col=col,
            exponentformat="power",
            showexponent="all",
            dtick=1,
            title_text=f"exceedance probability {_PER.get(per, 'per block')} [-]" if col == 1 else None,
        )
        if compare_table is not None:
            _annotate_changes(fig, compare_table[compare_table["channel"] == c], col)
    title = (
        "Extreme-load exceedance, baseline vs TLAC"
        if tlac is not None
        else "Extreme-load exceedance, baseline"
    )
    apply(fig, title, height=500, panel_titles=True, legend_rows=2)
    caption = (
        "Each point is one block maximum plotted at its exceedance probability (log scale), the line the "
        "fitted extreme-value distribution and the band its seed-bootstrap confidence band; a curve further "
        "left means lower extreme loads at the same probability."
    )
    if tlac is None:
        caption += " Only the baseline is shown: no TLAC run yet."
    if compare_table is not None and not compare_table.empty:
        caption += (
            " The diamonds mark the fitted loads at the compared probabilities, with the change "
            "written on each panel."
        )
    data = pd.concat(frames, ignore_index=True).reindex(columns=_DATA_COLUMNS)
    return FigureData(fig, data, caption)


def _annotate_changes(fig: go.Figure, rows: pd.DataFrame, col: int) -> None:
    if rows.empty:
        return
    for run, key in (("baseline", "baseline"), ("tlac", "tlac")):
        fig.add_trace(
            go.Scatter(
                x=_mnm(rows[key]),
                y=rows["probability"],
                mode="markers",
                showlegend=False,
                name=f"{run} at target probability",
                marker=dict(symbol="diamond-open", size=11, color=COLORS[run], line=dict(width=2)),
                hovertemplate=f"{run} fitted load at p = %{{y:g}}: %{{x:.3f}} MN m<extra></extra>",
            ),
            row=1,
            col=col,
        )
    lines = [
        f"p = {r.probability:g}: {r.change_percent:+.1f} % ({_mnm(r.change):+.2f} MN m)"
        for r in rows.itertuples()
    ]
    axis = "" if col == 1 else str(col)
    fig.add_annotation(
        text="TLAC vs baseline<br>" + "<br>".join(lines),
        xref=f"x{axis} domain",
        yref=f"y{axis} domain",
        x=0.02,
        y=0.02,
        xanchor="left",
        yanchor="bottom",
        align="left",
        bgcolor="rgba(255,255,255,0.85)",
        bordercolor=COLORS["grid"],
        borderwidth=1,
    )


def load_change_table(compare_table: pd.DataFrame) -> FigureData:
    """The fitted extreme loads at the compared probabilities, baseline vs TLAC, and the change.

    Data: ``channel``, ``probability``, ``baseline_MNm``, ``tlac_MNm``, ``change_MNm``,
    ``change_percent``."""
    needed = ["channel", "probability", "baseline", "tlac", "change", "change_percent"]
    missing = [c for c in needed if c not in compare_table.columns]
    if missing:
        raise ConfigError("compare_table", missing, "the table of tlac_core.analysis.exceedance.compare")
    data = pd.DataFrame(
        {
            "channel": compare_table["channel"],
            "probability": compare_table["probability"],
            "baseline_MNm": _mnm(compare_table["baseline"]),
            "tlac_MNm": _mnm(compare_table["tlac"]),
            "change_MNm": _mnm(compare_table["change"]),
            "change_percent": compare_table["change_percent"],
        }
    ).reset_index(drop=True)
    names = [label_of(c).replace("<sub>", "").replace("</sub>", "") for c in data["channel"]]
    fig = go.Figure(
        go.Table(
            columnwidth=[3.2, 1.2, 1.4, 1.4, 1.4, 1.2],
            header=dict(
                values=[
                    "load",
                    "probability [-]",
                    "baseline [MN m]",
                    "TLAC [MN m]",
                    "change [MN m]",
                    "change [%]",
                ]
            ),
            cells=dict(
                values=[
                    names,
                    data["probability"],
                    data["baseline_MNm"],
                    data["tlac_MNm"],
                    data["change_MNm"],
                    data["change_percent"],
                ],
                format=[None, "~g", ".3f", ".3f", "+.3f", "+.2f"],
                font=dict(
                    color=[[COLORS["text"]] * len(data)] * 5
                    + [
                        [
                            COLORS["baseline"] if v < 0 else COLORS["tlac"] if v > 0 else COLORS["text"]
                            for v in data["change_percent"]
                        ]
                    ]
                ),
            ),
        )
    )
    apply(
        fig,
        "Extreme loads at the target probabilities",
        height=90 + 26 * len(data),
        legend_rows=0,
        margin=dict(l=10, r=10, t=50, b=10),
    )
    caption = (
        "Fitted extreme loads exceeded with the given probability per block, baseline against TLAC; a "
        "negative change (blue) means TLAC lowers that extreme load."
    )
    return FigureData(fig, data, caption)
