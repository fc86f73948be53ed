"""Estimation views: actual vs estimated time series, estimate/actual coherence, error histograms."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import (
    FigureData,
    case_label,
    check_case,
    column,
    intervals,
    label_of,
    shade_intervals,
)
from app.figures.theme import CHANNEL_COLORS, COLORS, DASH, apply
from tlac_core.analysis.coherence import CoherenceResult
from tlac_core.analysis.estimation_error import EstimationError
from tlac_core.analysis.runs import RunData
from tlac_core.schema import ConfigError

__all__ = ["estimation_timeseries", "coherence_figure", "error_histograms", "ESTIMATED_CHANNELS"]

ESTIMATED_CHANNELS = ("u_eff", "delta_v", "delta_h")


def _unit(runs: RunData, name: str, default: str) -> str:
    return runs.units.get(name, (default,))[0] or default


def estimation_timeseries(runs: RunData, case: int) -> FigureData:
    """Actual vs estimated U_eff, delta_v and delta_h of one case, three rows on one time axis;
    the start-up transient (discarded by every statistic) is shaded grey.

    Data: ``time_s`` and per channel the actual and estimate, e.g. ``u_eff_mps``,
    ``est_u_eff_mps``, ``delta_v_per_s``, ``est_delta_v_per_s``."""
    case = check_case(runs.n_cases, case)
    channels = [c for c in ESTIMATED_CHANNELS if runs.has(c) and runs.has(f"est_{c}")]
    if not channels:
        raise ConfigError(
            "runs",
            sorted(runs.channels),
            "runs with u_eff/est_u_eff, delta_v/est_delta_v or delta_h/est_delta_h",
        )
    units = {c: _unit(runs, c, "m/s" if c == "u_eff" else "1/s") for c in channels}
    fig = make_subplots(rows=len(channels), cols=1, shared_xaxes=True, vertical_spacing=0.05)
    t = runs.time
    data = {"time_s": t}
    for row, c in enumerate(channels, start=1):
        actual, estimate = runs[c][case], runs[f"est_{c}"][case]
        data[column(c, units[c])] = actual
        data[column(f"est_{c}", units[c])] = estimate
        first = row == 1
        # the estimate first, the actual value drawn over it
        fig.add_trace(
            go.Scatter(
                x=t,
                y=estimate,
                name="estimated (from blade-root moments)",
                legendgroup="estimated",
                showlegend=first,
                legendrank=2,
                line=dict(color=COLORS["estimated"], dash=DASH["estimated"], width=1.0),
                hovertemplate=f"estimated {c}: %{{y:.4g}} {units[c]}<extra></extra>",
            ),
            row=row,
            col=1,
        )
        fig.add_trace(
            go.Scatter(
                x=t,
                y=actual,
                name="actual (rotor average of the field)",
                legendgroup="actual",
                showlegend=first,
                legendrank=1,
                line=dict(color=COLORS["actual"], dash=DASH["actual"], width=1.4),
                hovertemplate=f"actual {c}: %{{y:.4g}} {units[c]}<extra></extra>",
            ),
            row=row,
            col=1,
        )
        fig.update_yaxes(title_text=f"{label_of(c)} [{units[c]}]", row=row, col=1)
    transient = float(runs.cases["transient"].iloc[case])
    if transient > 0:
        shade_intervals(fig, intervals(t, t < transient), COLORS["transient"], "transient (discarded)")
    fig.update_xaxes(title_text="time [s]", row=len(channels), col=1)
    label = case_label(runs.cases, case)
    apply(
        fig,
        f"Estimated vs actual rotor-average wind — {label}",
        height=190 * len(channels) + 140,
        hovermode="x unified",
    )
    caption = (
        f"{label}: the rotor-averaged wind speed and linear shears of the wind field (black) against the "
        "estimator's values from the blade-root moments (blue), on one time axis. The grey band is the "
        f"first {transient:g} s start-up transient, left out of every statistic."
    )
    return FigureData(fig, pd.DataFrame(data), caption)


def coherence_figure(coh: CoherenceResult, show_cases: bool = False) -> FigureData:
    """The set's estimate/actual coherence of each channel on a log frequency axis, the level line
    (0.5) and each channel's crossing frequency marked and labelled ("never" when it stays above).
    ``show_cases`` adds the per-case curves as thin lines.

    Data: ``freq_Hz`` (0 Hz left out) and ``coherence_<channel>``; ``data.attrs["crossing_Hz"]``
    holds the crossings (None = never)."""
    level = float(coh.level)
    names = [a for a, _ in coh.pairs]
    keep = coh.freq > 0  # the 0 Hz bin is NaN by construction and cannot sit on a log axis
    f = coh.freq[keep]
    fig = go.Figure()
    data = {"freq_Hz": f}
    if show_cases:
        for name in names:
            for k, curve in enumerate(coh.per_case[name]):
                fig.add_trace(
                    go.Scatter(
                        x=f,
                        y=curve[keep],
                        mode="lines",
                        legendgroup=name,
                        showlegend=False,
                        line=dict(color=CHANNEL_COLORS.get(name), width=0.5),
                        opacity=0.25,
                        name=f"{name} case {k}",
                        hoverinfo="skip",
                    )
                )
    notes = []
    for name in names:
        color = CHANNEL_COLORS.get(name, COLORS["actual"])
        fc = coh.crossing.get(name)
        shown = "never" if fc is None else f"{fc:.3f} Hz"
        fig.add_trace(
            go.Scatter(
                x=f,
                y=coh.coherence[name][keep],
                mode="lines",
                legendgroup=name,
                name=f"{label_of(name)} (falls to {level:g}: {shown})",
                line=dict(color=color, width=2),
                hovertemplate=f"{name}: %{{y:.3f}} at %{{x:.4f}} Hz<extra></extra>",
            )
        )
        data[f"coherence_{name}"] = coh.coherence[name][keep]
        if fc is not None:
            fig.add_trace(
                go.Scatter(
                    x=[fc],
                    y=[level],
                    mode="markers",
                    legendgroup=name,
                    showlegend=False,
                    name=f"{name} crossing",
                    marker=dict(color=color, size=10, symbol="circle-open", line=dict(width=2)),
                    hovertemplate=f"{name} falls to {level:g} at %{{x:.4f}} Hz<extra></extra>",
                )
            )
            fig.add_vline(x=fc, line=dict(color=color, width=1, dash=DASH["guide"]))
        notes.append(f"<span style='color:{color}'>{label_of(name)}: {shown}</span>")
    fig.add_hline(
        y=level,
        line=dict(color=COLORS["reference"], width=1.2, dash="dash"),
        annotation_text=f"coherence {level:g}",
        annotation_position="top left",
    )
    fig.add_annotation(
        text=f"falls to {level:g} at<br>" + "<br>".join(notes),
        xref="paper",
        yref="paper",
        x=0.01,
        y=0.03,
        xanchor="left",
        yanchor="bottom",
        align="left",
        bgcolor="rgba(255,255,255,0.85)",
    )
    fig.update_xaxes(type="log", title_text="frequency [Hz]")
    fig.update_yaxes(range=[0, 1.02], title_text="magnitude-squared coherence [-]")
    apply(
        fig,
        f"Coherence of estimate vs actual ({len(coh.cases)} cases, Welch {coh.nperseg} samples)",
        height=460,
        legend_rows=2,  # drawn half the page wide: three channels and their crossings
    )
    crossings = ", ".join(
        f"{n} {('never' if coh.crossing.get(n) is None else format(coh.crossing[n], '.3f') + ' Hz')}"
        for n in names
    )
    caption = (
        f"Coherence of the estimated against the actual rotor-average channels over the set, from "
        f"case-averaged spectra; the estimate can be trusted below the frequency where a curve falls to "
        f"{level:g} (dashed line), which sets the TLAC low-pass cut-off ({crossings})."
    )
    table = pd.DataFrame(data)
    table.attrs["crossing_Hz"] = {n: coh.crossing.get(n) for n in names}
    return FigureData(fig, table, caption)


def error_histograms(
    errors: Mapping[str, EstimationError],
    channels: Sequence[str] = ("delta_v", "delta_h"),
    per: str = "samples",
) -> FigureData:
    """Histograms (the result's own counts and edges) of the estimation error of each of
    ``channels``, one panel each, with the bias line and the bias and std written on the panel.
    ``per`` = "samples" (every post-transient sample) or "segments" (per-segment mean errors).

    Data: one row per bin: ``channel``, ``bin_lo_<unit>``, ``bin_hi_<unit>``, ``count``,
    ``bias_<unit>``, ``std_<unit>`` (unit suffix e.g. ``per_s``)."""
    if per not in ("samples", "segments"):
        raise ConfigError("per", per, "'samples' or 'segments'")
    chosen = [c for c in channels if c in errors]
    if not chosen:
        raise ConfigError("errors", sorted(errors), "estimation errors of " + ", ".join(channels))
    units = {errors[c].unit or "-" for c in chosen}
    if len(units) > 1:
        raise ConfigError("channels", chosen, "channels that share one unit")
    unit = units.pop()
    fig = make_subplots(
        rows=1,
        cols=len(chosen),
        horizontal_spacing=0.1,
        subplot_titles=[f"{label_of(c)}: estimate − actual" for c in chosen],
    )
    rows = []
    for col, c in enumerate(chosen, start=1):
        st = getattr(errors[c], per)
        color = CHANNEL_COLORS.get(c, COLORS["estimated"])
        edges, counts = np.asarray(st.edges, float), np.asarray(st.counts)
        # a step outline through the bin edges draws exactly the result's bins
        fig.add_trace(
            go.Scatter(
                x=edges,
                y=np.append(counts, counts[-1]),
                mode="lines",
                line_shape="hv",
                fill="tozeroy",
                line=dict(color=color, width=1.2),
                name=f"{c} error",
                showlegend=False,
                customdata=np.append(edges[1:], edges[-1]),
                hovertemplate=f"[%{{x:.3g}}, %{{customdata:.3g}}) {unit}: %{{y}}<extra></extra>",
            ),
            row=1,
            col=col,
        )
        fig.add_vline(x=st.bias, line=dict(color=COLORS["actual"], width=1.4, dash="dash"), row=1, col=col)
        fig.add_vline(
            x=0.0, line=dict(color=COLORS["reference"], width=1, dash=DASH["guide"]), row=1, col=col
        )
        axis = "" if col == 1 else str(col)
        fig.add_annotation(
            text=f"bias {st.bias:.3g} {unit}<br>std {st.std:.3g} {unit}<br>n = {st.n}",
            xref=f"x{axis} domain",
            yref=f"y{axis} domain",
            x=0.98,
            y=0.97,
            xanchor="right",
            yanchor="top",
            align="right",
            bgcolor="rgba(255,255,255,0.85)",
        )
        fig.update_xaxes(title_text=f"error [{unit}]", row=1, col=col)
        fig.update_yaxes(title_text="count" if per == "samples" else "segments", row=1, col=col)
        for lo, hi, n in zip(edges[:-1], edges[1:], counts, strict=True):
            rows.append(
                {
                    "channel": c,
                    column("bin_lo", unit): lo,
                    column("bin_hi", unit): hi,
                    "count": int(n),
                    column("bias", unit): st.bias,
                    column("std", unit): st.std,
                }
            )
    what = "samples" if per == "samples" else "100 s segment means"
    apply(fig, f"Shear estimation error ({what})", height=400, panel_titles=True, legend_rows=0)
    caption = (
        f"Distribution of the estimation error (estimate minus actual) over the post-transient {what}; "
        "the dashed line is the bias (mean error), the dotted line zero, and the spread (std) is written "
        "on each panel."
    )
    return FigureData(fig, pd.DataFrame(rows), caption)
