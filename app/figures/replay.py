"""The instant replay preview: thresholds, predicted derated time and energy cost per DLC, and the
replayed detector of one case."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import (
    DERATED_BELOW,
    FigureData,
    case_label,
    check_case,
    intervals,
    shade_intervals,
    to_display,
)
from app.figures.theme import CHANNEL_COLORS, COLORS, DASH, apply
from tlac_core.analysis.replay import ReplayResult
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.thresholds import ThresholdResult
from tlac_core.schema import ConfigError

__all__ = ["replay_summary", "replay_timeseries"]

_DLC = (("ntm", "NTM (DLC 1.2)"), ("etm", "ETM (DLC 1.3)"))
_FIGURES = (
    ("derated_fraction", "derated time", "-", "%", COLORS["tlac"]),
    ("energy_cost_pct", "energy cost (estimate)", "%", "%", COLORS["neutral"]),
)


def replay_summary(
    replay: ReplayResult, thresholds: ThresholdResult, quantile: float | None = None
) -> FigureData:
    """Left: the threshold curves of the running mean and std of the shear over wind speed. Right:
    the replay's predicted derated time fraction and energy cost per DLC (``replay.by_dlc``).

    Data (long): ``quantity`` (threshold_mean, threshold_std, derated_fraction, energy_cost),
    ``dlc`` (NTM/ETM for the per-DLC figures), ``wind_speed_mps`` (thresholds), ``value``,
    ``unit`` (1/s or %)."""
    table = thresholds.table
    speeds = [float(u) for u in table.wind_speeds]
    fig = make_subplots(
        rows=1,
        cols=2,
        column_widths=[0.58, 0.42],
        horizontal_spacing=0.12,
        subplot_titles=[
            "Thresholds" + ("" if quantile is None else f" (q = {quantile:g})"),
            "Predicted by the replay, per DLC",
        ],
    )
    rows = []
    for stat in ("mean", "std"):
        y = list(getattr(table, stat))
        fig.add_trace(
            go.Scatter(
                x=speeds,
                y=y,
                mode="lines+markers",
                name=f"threshold of the {stat}",
                line=dict(color=CHANNEL_COLORS[stat], width=2, dash=DASH["threshold"]),
                marker=dict(symbol="diamond", size=8),
                hovertemplate=f"{stat} threshold %{{y:.4g}} 1/s at %{{x:g}} m/s<extra></extra>",
            ),
            row=1,
            col=1,
        )
        rows += [
            {"quantity": f"threshold_{stat}", "dlc": "", "wind_speed_mps": u, "value": v, "unit": "1/s"}
            for u, v in zip(speeds, y, strict=True)
        ]
    fig.update_xaxes(title_text="filtered estimated wind speed [m/s]", row=1, col=1)
    fig.update_yaxes(title_text="threshold [1/s]", rangemode="tozero", row=1, col=1)
    labels = [name for key, name in _DLC if replay.by_dlc.get(key)]
    for key, name, si, disp, color in _FIGURES:
        values = []
        for dlc, _ in _DLC:
            if not replay.by_dlc.get(dlc):
                continue
            v = replay.by_dlc[dlc].get(key)
            shown = float("nan") if v is None else float(to_display(v, si, disp)[0])
            values.append(shown)
            rows.append(
                {
                    "quantity": key.replace("_pct", ""),
                    "dlc": dlc.upper(),
                    "wind_speed_mps": np.nan,
                    "value": shown,
                    "unit": "%",
                }
            )
        fig.add_trace(
            go.Bar(
                x=labels,
                y=values,
                name=name,
                marker=dict(color=color),
                text=["n/a" if np.isnan(v) else f"{v:.2f} %" for v in values],
                textposition="outside",
                cliponaxis=False,
                hovertemplate=f"{name}: %{{y:.3g}} %<extra>%{{x}}</extra>",
            ),
            row=1,
            col=2,
        )
    fig.update_yaxes(title_text="[% of post-transient time / energy]", rangemode="tozero", row=1, col=2)
    apply(
        fig,
        "Replay preview (open loop on the baseline runs)",
        height=400,
        panel_titles=True,
        barmode="group",
    )
    caption = (
        "Where the thresholds sit over wind speed, and what the detector replayed on the stored baseline "
        "estimates predicts: the fraction of time TLAC would derate and the energy that derating would cost "
        "per DLC (an open-loop estimate: the closed loop can differ, see the README); aim for a high ETM and a low "
        "NTM fraction."
    )
    return FigureData(
        fig, pd.DataFrame(rows, columns=["quantity", "dlc", "wind_speed_mps", "value", "unit"]), caption
    )


def replay_timeseries(replay: ReplayResult, runs: RunData, case: int) -> FigureData:
    """For one replayed case: the detector's running mean and std of the filtered estimated shear
    with their thresholds at the filtered wind speed, and the replayed P_sp (and the law's demand
    before the rate limit); replayed derating (P_sp < 1) shaded.

    Data: ``time_s``, ``u_filtered_mps``, ``delta_mean_per_s``, ``threshold_mean_per_s``,
    ``delta_std_per_s``, ``threshold_std_per_s`` (statistics NaN until the buffer is full),
    ``power_setpoint``, ``demand``, ``long_mode``."""
    i = check_case(runs.n_cases, case)
    if replay.power_setpoint.shape[0] != runs.n_cases:
        raise ConfigError("runs", runs.n_cases, f"the {replay.power_setpoint.shape[0]} replayed cases")
    st, t = replay.statistics, replay.time
    ready = np.asarray(st.short_ready, bool)
    fig = make_subplots(rows=3, cols=1, shared_xaxes=True, vertical_spacing=0.04)
    panels = (
        (1, "mean", st.mean[i], replay.threshold_mean[i]),
        (2, "std", st.std[i], replay.threshold_std[i]),
    )
    data = {"time_s": t, "u_filtered_mps": st.u_f[i]}
    for row, stat, x, thr in panels:
        # before the short buffer is full the statistic is not defined (the detector ignores it)
        shown = np.where(ready, x, np.nan)
        fig.add_trace(
            go.Scatter(
                x=t,
                y=shown,
                mode="lines",
                name=f"running {stat} of δ",
                line=dict(color=CHANNEL_COLORS[stat], width=1.4),
                hovertemplate=f"{stat}: %{{y:.4g}} 1/s<extra></extra>",
            ),
            row=row,
            col=1,
        )
        fig.add_trace(
            go.Scatter(
                x=t,
                y=thr,
                mode="lines",
                name="threshold",
                legendgroup="threshold",
                showlegend=row == 1,
                line=dict(color=COLORS["threshold"], width=1.4, dash=DASH["threshold"]),
                hovertemplate="threshold: %{y:.4g} 1/s<extra></extra>",
            ),
            row=row,
            col=1,
        )
        fig.update_yaxes(title_text=f"{stat} of δ [1/s]", row=row, col=1)
        data[f"delta_{stat}_per_s"] = shown
        data[f"threshold_{stat}_per_s"] = thr
    fig.add_trace(
        go.Scatter(
            x=t,
            y=replay.demand[i],
            mode="lines",
            name="law demand (before rate limit)",
            line=dict(color=COLORS["reference"], width=1, dash=DASH["demand"]),
            hovertemplate="demand: %{y:.3f}<extra></extra>",
        ),
        row=3,
        col=1,
    )
    fig.add_trace(
        go.Scatter(
            x=t,
            y=replay.power_setpoint[i],
            mode="lines",
            name="replayed P<sub>sp</sub>",
            line=dict(color=COLORS["tlac"], width=1.8),
            hovertemplate="P_sp: %{y:.3f}<extra></extra>",
        ),
        row=3,
        col=1,
    )
    fig.update_yaxes(title_text="P<sub>sp</sub> [-]", range=[0.0, 1.05], row=3, col=1)
    fig.update_xaxes(title_text="time [s]", row=3, col=1)
    data["power_setpoint"] = replay.power_setpoint[i]
    data["demand"] = replay.demand[i]
    data["long_mode"] = np.asarray(replay.long_mode[i], bool)
    transient = float(runs.cases["transient"].iloc[i])
    if transient > 0:
        shade_intervals(fig, intervals(t, t < transient), COLORS["transient"], "transient (not counted)")
    spans = intervals(t, replay.power_setpoint[i] < DERATED_BELOW)
    shade_intervals(fig, spans, COLORS["derated"], "replayed derating (P<sub>sp</sub> < 1)")
    label = case_label(runs.cases, i)
    apply(fig, f"Replayed detector — {label}", height=620, hovermode="x unified")
    first = replay.first_trigger[i]
    when = "never triggers" if np.isnan(first) else f"first triggers at {first:g} s"
    caption = (
        f"{label}: the detector replayed open loop on the stored baseline estimates; it derates where the "
        f"running mean or std of the shear (solid) exceeds its threshold (dashed). Here it {when} and "
        f"derates {100 * replay.derated_fraction[i]:.1f} % of the post-transient time (shaded)."
    )
    return FigureData(fig, pd.DataFrame(data), caption)
