"""ETM vs NTM separation: the segment statistics against wind speed with the live TLAC threshold
curves, and the separability (ROC AUC) per statistic and wind speed."""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from app.figures.common import FigureData, label_of
from app.figures.theme import CHANNEL_COLORS, COLORS, DASH, apply
from tlac_core.analysis.separation import SeparationResult
from tlac_core.analysis.thresholds import ThresholdResult

__all__ = ["separation_scatter", "separability_figure", "SCATTER_STATISTICS", "STAT_UNITS"]

#: Panel order of the scatter, and the threshold of the detector that matches each (if any).
SCATTER_STATISTICS = ("I_eff", "delta_std", "delta_mean")
_THRESHOLD_OF = {"delta_std": "std", "delta_mean": "mean"}
STAT_UNITS = {"I_eff": "-", "delta_mean": "1/s", "delta_std": "1/s"}
_TITLES = {
    "I_eff": "Turbulence intensity I<sub>eff</sub>",
    "delta_std": "Std of the resultant shear δ",
    "delta_mean": "Mean of the resultant shear δ",
}
_MODELS = {"NTM": ("ntm", "NTM (DLC 1.2)"), "ETM": ("etm", "ETM (DLC 1.3)")}
_VALUE_COLUMNS = [
    "kind",
    "statistic",
    "model",
    "wind_speed_mps",
    "value",
    "unit",
    "case",
    "segment",
    "seed",
    "direction_deg",
    "label",
]


def _add_model(fig: go.Figure, values: pd.DataFrame, model: str, stat: str, col: int) -> None:
    key, name = _MODELS[model]
    v = values[values["model"] == model]
    fig.add_trace(
        go.Scatter(
            x=v["wind_speed"],
            y=v["value"],
            mode="markers",
            name=name,
            legendgroup=model,
            showlegend=col == 1,
            legendrank=1 if model == "NTM" else 2,
            offsetgroup=model,
            marker=dict(color=COLORS[key], size=7, opacity=0.8, line=dict(color="white", width=0.5)),
            customdata=v[["label", "segment"]].to_numpy(),
            hovertemplate=(
                f"%{{customdata[0]}}, segment %{{customdata[1]}}<br>{stat} = %{{y:.4g}} "
                f"{STAT_UNITS[stat]}<extra>{model}</extra>"
            ),
        ),
        row=1,
        col=col,
    )


def separation_scatter(
    sep: SeparationResult, thresholds: ThresholdResult | None = None, quantile: float | None = None
) -> FigureData:
    """I_eff, delta_std and delta_mean of every segment against the case's mean wind speed, NTM
    and ETM side by side in their colours; with ``thresholds`` the detector's threshold curves
    of the std and mean statistics over wind speed on those panels (``quantile`` q, if given,
    labels them).

    Data (long): ``kind`` ("segment" or "threshold"), ``statistic``, ``model``,
    ``wind_speed_mps``, ``value`` in ``unit``, and for segments ``case``, ``segment``, ``seed``,
    ``direction_deg``, ``label``."""
    stats = [s for s in SCATTER_STATISTICS if (sep.values["statistic"] == s).any()]
    fig = make_subplots(
        rows=1, cols=len(stats), horizontal_spacing=0.08, subplot_titles=[_TITLES[s] for s in stats]
    )
    variant = "estimated" if sep.estimated else "actual"
    frames = []
    thr_name = "threshold" if quantile is None else f"threshold (q = {quantile:g})"
    for col, stat in enumerate(stats, start=1):
        values = sep.values[sep.values["statistic"] == stat]
        unit = STAT_UNITS[stat]
        # NTM, the threshold, ETM: in "group" scatter mode the middle group sits on the wind speed
        # itself, NTM to its left and ETM to its right
        _add_model(fig, values, "NTM", stat, col)
        if thresholds is not None and stat in _THRESHOLD_OF:
            table = thresholds.table
            y = [float(v) for v in getattr(table, _THRESHOLD_OF[stat])]
            speeds = [float(u) for u in table.wind_speeds]
            fig.add_trace(
                go.Scatter(
                    x=speeds,
                    y=y,
                    mode="lines+markers",
                    name=thr_name,
                    legendgroup="threshold",
                    legendrank=3,
                    showlegend=not any(t.name == thr_name for t in fig.data),
                    offsetgroup="threshold",
                    line=dict(color=COLORS["threshold"], dash=DASH["threshold"], width=2),
                    marker=dict(symbol="diamond", size=8, color=COLORS["threshold"]),
                    hovertemplate=f"{thr_name} of the {_THRESHOLD_OF[stat]}: %{{y:.4g}} 1/s at %{{x:g}} m/s"
                    "<extra></extra>",
                ),
                row=1,
                col=col,
            )
            frames.append(
                pd.DataFrame(
                    {
                        "kind": "threshold",
                        "statistic": stat,
                        "model": "",
                        "wind_speed_mps": speeds,
                        "value": y,
                        "unit": unit,
                    }
                )
            )
        _add_model(fig, values, "ETM", stat, col)
        fig.update_yaxes(title_text=f"{variant} {label_of(stat)} [{unit}]", row=1, col=col)
        fig.update_xaxes(title_text="mean wind speed [m/s]", row=1, col=col)
        frames.append(
            pd.DataFrame(
                {
                    "kind": "segment",
                    "statistic": stat,
                    "model": values["model"],
                    "wind_speed_mps": values["wind_speed"],
                    "value": values["value"],
                    "unit": unit,
                    "case": values["case"],
                    "segment": values["segment"],
                    "seed": values["seed"],
                    "direction_deg": values["direction_deg"],
                    "label": values["label"],
                }
            )
        )
    fig.update_layout(scattermode="group", scattergap=0.55)
    apply(fig, f"ETM vs NTM segment statistics ({variant} wind)", height=440, panel_titles=True)
    caption = (
        f"Each marker is one 100 s segment ({variant} rotor-average statistics), NTM and ETM side by side at "
        "each mean wind speed; a statistic separates the two when the ETM cloud sits above the NTM one."
    )
    if thresholds is not None:
        caption += (
            " The dashed curves are the TLAC thresholds of the detector's running mean and std of the "
            "filtered estimated shear: segments above them would trigger derating."
        )
    data = pd.concat(frames, ignore_index=True).reindex(columns=_VALUE_COLUMNS)
    return FigureData(fig, data, caption)


def separability_figure(sep: SeparationResult) -> FigureData:
    """ROC AUC of each statistic as an ETM detector, per wind speed, as grouped bars; the 0.5 line
    is no separation, 1 a perfect one (ETM above).

    Data: the result's table (``statistic``, ``column``, ``wind_speed_mps``, ``auc``, ``p_value``,
    ``n_ntm``, ``n_etm``, ``median_ntm``, ``median_etm``) and the medians' ``unit``."""
    table = sep.table
    fig = go.Figure()
    speeds = sorted(table["wind_speed"].unique())
    for stat in [s for s in SCATTER_STATISTICS if (table["statistic"] == s).any()]:
        rows = table[table["statistic"] == stat].sort_values("wind_speed")
        fig.add_trace(
            go.Bar(
                x=[f"{u:g} m/s" for u in rows["wind_speed"]],
                y=rows["auc"],
                name=label_of(stat),
                marker=dict(color=CHANNEL_COLORS[stat]),
                text=[f"{a:.2f}" for a in rows["auc"]],
                textposition="outside",
                customdata=rows[["n_ntm", "n_etm", "p_value"]].to_numpy(),
                hovertemplate=(
                    f"{stat} at %{{x}}: AUC %{{y:.3f}}<br>NTM %{{customdata[0]}} / ETM %{{customdata[1]}} "
                    "segments, p = %{customdata[2]:.2g}<extra></extra>"
                ),
            )
        )
    fig.add_hline(
        y=0.5,
        line=dict(color=COLORS["reference"], width=1.4, dash="dash"),
        annotation_text="0.5 = no separation",
        annotation_position="bottom right",
    )
    fig.update_yaxes(range=[0, 1.1], title_text="ROC AUC, P(ETM > NTM) [-]", tickvals=[0, 0.25, 0.5, 0.75, 1])
    fig.update_xaxes(
        title_text="mean wind speed", categoryorder="array", categoryarray=[f"{u:g} m/s" for u in speeds]
    )
    variant = "estimated" if sep.estimated else "actual"
    apply(fig, f"Separability of ETM from NTM ({variant} statistics)", height=400, barmode="group")
    caption = (
        "The ROC AUC is the probability that an ETM segment's statistic exceeds an NTM segment's at the same "
        "wind speed: 0.5 (dashed) means the statistic cannot tell them apart, 1 that a threshold separates "
        "them perfectly."
    )
    data = table.rename(columns={"wind_speed": "wind_speed_mps"}).copy()
    data["unit"] = data["statistic"].map(STAT_UNITS)
    return FigureData(fig, data, caption)
