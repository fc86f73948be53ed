"""Run history: the load-vs-energy trade-off over parameter sets with its Pareto front, and two
parameter sets side by side."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from app.figures.common import FigureData
from app.figures.theme import COLORS, apply
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError, field_specs

__all__ = ["tradeoff_figure", "compare_runs", "PARAMETER_COLUMNS", "AXIS_TITLES"]

#: Columns of a trade-off table that are TLAC parameters (TOML keys), in declaration order.
PARAMETER_COLUMNS = tuple(s.key for s in field_specs(TlacParams).values()) + ("cutoff_hz",)
_PARAMETER_UNITS = {s.key: s.unit for s in field_specs(TlacParams).values() if s.unit not in ("", "-")}
AXIS_TITLES = {
    "energy_loss_aep_pct": "AEP-weighted energy loss (NTM) [%]",
    "energy_loss_ntm_pct": "NTM energy loss [%]",
    "energy_loss_etm_pct": "ETM energy loss [%]",
    "tower_fa_reduction_pct": "tower-bottom fore-aft reduction at p = 0.01 [%]",
    "derated_ntm": "NTM derated time fraction [-]",
    "derated_etm": "ETM derated time fraction [-]",
}


def _title(col: str) -> str:
    if col in AXIS_TITLES:
        return AXIS_TITLES[col]
    return col.removesuffix("_pct").replace("_", " ") + (" [%]" if col.endswith("_pct") else "")


def _hover(row: pd.Series, params: Sequence[str]) -> str:
    parts = [f"setup {row['setup']}"] if "setup" in row else []
    parts += [f"{k} = {row[k]}" for k in params]
    return "<br>".join(parts)


def tradeoff_figure(
    table: pd.DataFrame,
    cost: str = "energy_loss_aep_pct",
    benefit: str = "tower_fa_reduction_pct",
    selected: Sequence[str] = (),
) -> FigureData:
    """One marker per parameter set (``cost`` on x, ``benefit`` on y), the Pareto front (the
    ``pareto`` rows sorted by cost) as a line, the parameters in the hover, and the sets whose
    ``setup`` is in ``selected`` ringed.

    Data: the trade-off table as given plus a boolean ``selected``."""
    for col in (cost, benefit):
        if col not in table.columns:
            raise ConfigError("column", col, "one of " + ", ".join(map(str, table.columns)))
    params = [c for c in PARAMETER_COLUMNS if c in table.columns]
    fig = go.Figure()
    hover = [_hover(r, params) for _, r in table.iterrows()]
    fig.add_trace(
        go.Scatter(
            x=table[cost],
            y=table[benefit],
            mode="markers",
            name="parameter set",
            marker=dict(color=COLORS["neutral"], size=9, opacity=0.8, line=dict(color="white", width=0.8)),
            text=hover,
            customdata=table["setup"] if "setup" in table else None,
            hovertemplate=f"%{{text}}<br>{cost} = %{{x:.3g}}<br>{benefit} = %{{y:.3g}}<extra></extra>",
        )
    )
    if "pareto" in table.columns:
        front = table[table["pareto"].astype(bool)].sort_values(cost, kind="stable")
        fig.add_trace(
            go.Scatter(
                x=front[cost],
                y=front[benefit],
                mode="lines+markers",
                name="Pareto front",
                line=dict(color=COLORS["tlac"], width=2),
                marker=dict(color=COLORS["tlac"], size=10, symbol="diamond"),
                text=[_hover(r, params) for _, r in front.iterrows()],
                hovertemplate="Pareto: %{text}<extra></extra>",
            )
        )
    chosen = (
        table[table["setup"].isin(list(selected))] if "setup" in table and len(selected) else table.iloc[0:0]
    )
    if not chosen.empty:
        fig.add_trace(
            go.Scatter(
                x=chosen[cost],
                y=chosen[benefit],
                mode="markers+text",
                name="selected",
                text=[str(s)[:8] for s in chosen["setup"]],
                textposition="top center",
                marker=dict(size=18, color="rgba(0,0,0,0)", line=dict(color=COLORS["selected"], width=2.5)),
                hovertemplate="selected %{text}<extra></extra>",
            )
        )
    fig.update_xaxes(title_text=_title(cost), rangemode="tozero")
    fig.update_yaxes(title_text=_title(benefit))
    apply(fig, f"Trade-off over {len(table)} parameter sets", height=460)
    caption = (
        f"Each marker is one TLAC parameter set: {_title(benefit).split(' [')[0]} against "
        f"{_title(cost).split(' [')[0]}. Up and to the left is better; the line joins the sets no other set "
        "beats on both (the Pareto front), and ringed markers are the selected runs."
    )
    data = table.copy()
    data["selected"] = data["setup"].isin(list(selected)) if "setup" in data else False
    return FigureData(fig, data, caption)


def _parameter_title(key: str) -> str:
    unit = _PARAMETER_UNITS.get(key)
    return f"{key} [{unit}]" if unit and not key.endswith(f"_{unit.lower()}") else key


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def compare_runs(table: pd.DataFrame, keys: tuple[str, str]) -> FigureData:
    """Two parameter sets of ``table`` (rows picked by their ``setup``) side by side: parameters
    first, then their figures; rows where they differ are highlighted.

    Data: ``field``, ``kind`` (parameter or figure), one column per setup, ``differs``."""
    if "setup" not in table.columns:
        raise ConfigError("table", list(table.columns), "a trade-off table with a 'setup' column")
    if len(keys) != 2:
        raise ConfigError("keys", keys, "two setup digests")
    picked = []
    for k in keys:
        hit = table[table["setup"] == k]
        if hit.empty:
            raise ConfigError("keys", k, "setups in the table: " + ", ".join(map(str, table["setup"])))
        picked.append(hit.iloc[0])
    params = [c for c in PARAMETER_COLUMNS if c in table.columns]
    figures = [c for c in table.columns if c not in params and c != "setup"]
    fields = params + figures
    a, b = (p.reindex(fields) for p in picked)
    differs = [_cell(a[f]) != _cell(b[f]) for f in fields]
    data = pd.DataFrame(
        {
            "field": fields,
            "kind": ["parameter"] * len(params) + ["figure"] * len(figures),
            str(keys[0]): [a[f] for f in fields],
            str(keys[1]): [b[f] for f in fields],
            "differs": differs,
        }
    )
    fill = [COLORS["table_highlight"] if d else "white" for d in differs]
    fig = go.Figure(
        go.Table(
            columnwidth=[2.4, 1.6, 1.6],
            header=dict(values=["", f"setup {keys[0]}", f"setup {keys[1]}"]),
            cells=dict(
                values=[
                    [_title(f) if f in figures else _parameter_title(f) for f in fields],
                    [_cell(a[f]) for f in fields],
                    [_cell(b[f]) for f in fields],
                ],
                fill=dict(color=[fill] * 3),
            ),
        )
    )
    apply(
        fig,
        "Two parameter sets side by side",
        height=min(120 + 25 * len(fields), 1100),
        legend_rows=0,
        margin=dict(l=10, r=10, t=50, b=10),
    )
    caption = (
        "The parameters (top) and resulting figures (below) of the two selected runs; highlighted rows are "
        "where they differ."
    )
    return FigureData(fig, data, caption)
