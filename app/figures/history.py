"""Run history: the load-vs-energy trade-off over parameter sets with its Pareto front, and two
parameter sets side by side."""

from __future__ import annotations

import math
import re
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
_PARAMETER_UNITS = {s.key: (s.unit if s.unit not in ("", "-") else "-") for s in field_specs(TlacParams).values()
                    if s.kind is float} | {"cutoff_hz": "Hz"}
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


def _axis_format(col: str) -> dict:
    """Tick format of a trade-off axis: percentages as plain decimals with a % suffix (SI
    prefixes would write 0.0009 % as "900µ"), fractions as percent."""
    if col.endswith("_pct"):
        return dict(tickformat=".3~g", ticksuffix=" %", exponentformat="none")
    if col.startswith("derated_"):
        return dict(tickformat=".3~%")
    return dict(tickformat=".3~g", exponentformat="none")


def _padded_range(values) -> list[float] | None:
    """An axis range holding every value and 0 with a margin (markers at 0 are not cut in half)."""
    v = np.asarray(pd.to_numeric(pd.Series(values), errors="coerce"), float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    lo, hi = min(0.0, float(v.min())), max(0.0, float(v.max()))
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
    return [lo - pad, hi + pad]


def tradeoff_figure(
    table: pd.DataFrame,
    cost: str = "energy_loss_aep_pct",
    benefit: str = "tower_fa_reduction_pct",
    selected: Sequence[str] = (),
    labels: Sequence[str] | None = None,
) -> FigureData:
    """One marker per parameter set (``cost`` on x, ``benefit`` on y), each written with its
    ``labels`` entry (what differs among the sets, e.g. "q 0.95 / p_lim 0.6"; default: the
    setup digest), the Pareto front (the ``pareto`` rows sorted by cost) as a line, the
    parameters in the hover, and the sets whose ``setup`` is in ``selected`` ringed. Both axes
    hold 0 with a margin; percentages are ticked as such.

    Data: the trade-off table as given plus a boolean ``selected`` and the ``label``."""
    for col in (cost, benefit):
        if col not in table.columns:
            raise ConfigError("column", col, "one of " + ", ".join(map(str, table.columns)))
    if labels is None:
        labels = [f"setup {s}" for s in table["setup"]] if "setup" in table else [""] * len(table)
    labels = list(labels)
    if len(labels) != len(table):
        raise ConfigError("labels", len(labels), f"one label per row of the table ({len(table)})")
    params = [c for c in PARAMETER_COLUMNS if c in table.columns]
    fig = go.Figure()
    hover = [_hover(r, params) for _, r in table.iterrows()]
    fig.add_trace(
        go.Scatter(
            x=table[cost],
            y=table[benefit],
            mode="markers+text",
            name="parameter set",
            marker=dict(color=COLORS["neutral"], size=9, opacity=0.8, line=dict(color="white", width=0.8)),
            text=labels,
            textposition="top center",
            textfont=dict(size=10, color=COLORS["text"]),
            hovertext=hover,
            customdata=table["setup"] if "setup" in table else None,
            hovertemplate=f"%{{hovertext}}<br>{cost} = %{{x:.3g}}<br>{benefit} = %{{y:.3g}}<extra></extra>",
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
                mode="markers",
                name="selected",
                text=[labels[table.index.get_loc(i)] for i in chosen.index],
                marker=dict(size=18, color="rgba(0,0,0,0)", line=dict(color=COLORS["selected"], width=2.5)),
                hovertemplate="selected: %{text}<extra></extra>",
            )
        )
    fig.update_xaxes(title_text=_title(cost), range=_padded_range(table[cost]), zeroline=True,
                     zerolinecolor=COLORS["grid"], **_axis_format(cost))
    fig.update_yaxes(title_text=_title(benefit), range=_padded_range(table[benefit]), zeroline=True,
                     zerolinecolor=COLORS["grid"], **_axis_format(benefit))
    apply(fig, f"Trade-off over {len(table)} parameter sets", height=460)
    caption = (
        f"Each marker is one TLAC parameter set, written with what differs among the sets: "
        f"{_title(benefit).split(' [')[0]} against {_title(cost).split(' [')[0]}. Up and to the left is better; "
        "the line joins the sets no other set beats on both (the Pareto front), and ringed markers are the "
        "selected runs."
    )
    data = table.copy()
    data["selected"] = data["setup"].isin(list(selected)) if "setup" in data else False
    data["label"] = labels
    return FigureData(fig, data, caption)


def _parameter_title(key: str) -> str:
    unit = _PARAMETER_UNITS.get(key)
    if key == "cutoff_hz":
        return "filter cut-off used [Hz]"
    return f"{key} [{unit}]" if unit else key


_LOADS = {"tower_fa": "tower-bottom fore-aft", "blade_flap": "blade-root flap", "shaft": "shaft"}
_DLCS = {"ntm": "NTM", "etm": "ETM", "aep": "AEP-weighted (NTM)"}
_LOAD_FIELD = re.compile(r"^(tower_fa|blade_flap|shaft)_p([0-9.]+)_(pct|ci_low|ci_high|of_ceiling)$")
#: columns of a History table the side-by-side table leaves out: the digest names the columns,
#: the tower reduction repeats tower_fa_p0.01_pct with the opposite sign, ``label`` and
#: ``selected`` belong to the trade-off figure
_NOT_SHOWN = frozenset({"setup", "tower_fa_reduction_pct", "label", "selected"})


def _figure_row(col: str) -> tuple[str, str, float]:
    """(row title with its unit, kind, display factor) of a figure column: kind "change" (TLAC
    minus baseline, signed: negative is a lower load), "loss" (baseline minus TLAC: positive is
    energy lost), "value" or "text"."""
    m = _LOAD_FIELD.match(col)
    if m:
        load, p, what = _LOADS[m.group(1)], m.group(2), m.group(3)
        head = f"{load} extreme change at p = {p}"
        return {"pct": (f"{head} [%]", "change", 1.0), "ci_low": (f"{head}, 90 % interval low [%]", "change", 1.0),
                "ci_high": (f"{head}, 90 % interval high [%]", "change", 1.0),
                "of_ceiling": (f"{head}, share of the ceiling's [-]", "value", 1.0)}[what]
    m = re.match(r"^del_(\w+)_pct$", col)
    if m:
        return f"{_LOADS.get(m.group(1), m.group(1))} DEL change [%]", "change", 1.0
    m = re.match(r"^energy_loss_(\w+)_pct$", col)
    if m:
        return f"energy loss {_DLCS.get(m.group(1), m.group(1))} [%]", "loss", 1.0
    m = re.match(r"^derated_(\w+)$", col)
    if m:
        return f"derated time {_DLCS.get(m.group(1), m.group(1))} [%]", "value", 100.0
    if col == "pareto":
        return "on the Pareto front", "text", 1.0
    if col in ("note", "thresholds"):
        return col, "text", 1.0
    return _title(col), "value", 1.0


def _number(v) -> float | None:
    if v is None or isinstance(v, (bool, np.bool_, str)):
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _sig3(x: float, signed: bool = False) -> str:
    """3 significant digits without exponent for the magnitudes of the table (``+`` on signed rows)."""
    text = f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"
    if "e" in text:  # below 1e-4: still 3 significant digits, in plain decimals
        text = np.format_float_positional(x, precision=3, unique=False, fractional=False, trim="-")
    return f"+{text}" if signed and x > 0 else text


def _cell(v, kind: str = "parameter", factor: float = 1.0) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    x = _number(v)
    if x is None:
        return str(v)
    if kind == "parameter":
        return f"{x:g}"
    return _sig3(factor * x, signed=kind == "change")


def compare_runs(table: pd.DataFrame, keys: tuple[str, str], labels: Sequence[str] | None = None) -> FigureData:
    """Two parameter sets of ``table`` (rows picked by their ``setup``) side by side: parameters
    first (as set), then their figures at 3 significant digits, each row titled with its unit,
    and B minus A; rows where they differ are highlighted. Load and DEL changes are TLAC minus
    baseline (signed; negative: TLAC lowers the load), energy losses baseline minus TLAC
    (positive: energy lost). ``labels``: what differs between A and B (for the column heads).

    Data: ``field``, ``title``, ``kind`` (parameter or figure), one column per setup (the values
    as stored), the same in the table's units (``<setup> shown``: percentages in %), ``b_minus_a``
    (in the table's units, where the sets differ) and ``differs``."""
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
    params = [c for c in PARAMETER_COLUMNS if c in table.columns] + (["thresholds"] if "thresholds" in table else [])
    figures = [c for c in table.columns if c not in params and c not in _NOT_SHOWN]
    fields = params + figures
    a, b = (p.reindex(fields) for p in picked)
    rows = {f: (_parameter_title(f), "parameter", 1.0) for f in params} | {f: _figure_row(f) for f in figures}
    cells_a = [_cell(a[f], rows[f][1], rows[f][2]) for f in fields]
    cells_b = [_cell(b[f], rows[f][1], rows[f][2]) for f in fields]
    differs = [x != y for x, y in zip(cells_a, cells_b, strict=True)]
    deltas, delta_values = [], []  # only where the sets differ, so the eye goes to those rows
    for f, d in zip(fields, differs, strict=True):
        x, y = _number(a[f]), _number(b[f])
        kind, factor = rows[f][1], rows[f][2]
        blank = not d or x is None or y is None or kind == "text"
        deltas.append("" if blank else _sig3(factor * (y - x), True))
        delta_values.append(None if blank else factor * (y - x))

    def in_table_units(p):
        return [p[f] if _number(p[f]) is None or rows[f][1] == "text" else rows[f][2] * _number(p[f])
                for f in fields]
    data = pd.DataFrame(
        {
            "field": fields,
            "title": [rows[f][0] for f in fields],
            "kind": ["parameter"] * len(params) + ["figure"] * len(figures),
            str(keys[0]): [a[f] for f in fields],
            str(keys[1]): [b[f] for f in fields],
            f"{keys[0]} shown": in_table_units(a),
            f"{keys[1]} shown": in_table_units(b),
            "b_minus_a": delta_values,
            "differs": differs,
        }
    )
    fill = [COLORS["table_highlight"] if d else "white" for d in differs]
    la, lb = (f"<br>{lab}" for lab in labels) if labels is not None else ("", "")
    fig = go.Figure(
        go.Table(
            columnwidth=[3.0, 1.6, 1.6, 1.0],
            header=dict(values=["", f"A · setup {keys[0]}{la}", f"B · setup {keys[1]}{lb}", "B − A"],
                        align=["left", "right", "right", "right"]),
            cells=dict(
                values=[[rows[f][0] for f in fields], cells_a, cells_b, deltas],
                align=["left", "right", "right", "right"],
                fill=dict(color=[fill] * 4),
            ),
        )
    )
    apply(
        fig,
        "Two parameter sets side by side",
        height=130 + 25 * len(fields),
        legend_rows=0,
        margin=dict(l=10, r=10, t=50, b=10),
    )
    caption = (
        "The parameters (top) and resulting figures (below) of the two selected runs, at 3 significant digits, "
        "and B minus A; highlighted rows are where they differ. Load and DEL changes are TLAC minus baseline "
        "(negative: lower load), energy losses baseline minus TLAC (positive: energy lost)."
    )
    return FigureData(fig, data, caption)
