"""What every figure builder shares: the FigureData result, the dcc.Graph config, safe export
names, the display units, and the shading of time intervals.

Builders are pure: tlac_core result objects in, :class:`FigureData` out. They import no Dash, read
no files and do no numerical analysis; the only arithmetic is the conversion of SI values to the
engineering units shown on the axes (:func:`to_display`, once, at the edge).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from app.figures.theme import COLORS, apply
from tlac_core.schema import EDGE_UNITS, ConfigError

__all__ = [
    "FigureData",
    "graph_config",
    "export_name",
    "to_display",
    "column",
    "DISPLAY_UNITS",
    "DERATED_BELOW",
    "intervals",
    "shade_intervals",
    "case_label",
    "check_case",
    "empty_figure",
    "label_of",
    "LABELS",
]

#: P_sp below this counts as derating (the supervisor's own tolerance for ``tlac_active``).
DERATED_BELOW = 1.0 - 1e-9
J_PER_MWH = 3.6e9

#: SI unit -> (display unit, factor) used by default.
DISPLAY_UNITS = {
    "N m": ("MN m", 1e-6),
    "rad": ("deg", 1.0 / EDGE_UNITS["deg"]),
    "rad/s": ("rpm", 1.0 / EDGE_UNITS["rpm"]),
    "W": ("MW", 1.0 / EDGE_UNITS["MW"]),
    "J": ("MWh", 1.0 / J_PER_MWH),
}
#: Further conversions a figure may ask for explicitly.
_FACTORS = {
    ("N m", "kN m"): 1e-3,
    ("-", "%"): 100.0,
    ("J/year", "MWh/year"): 1.0 / J_PER_MWH,
    ("W", "kW"): 1.0 / EDGE_UNITS["kW"],
    ("J", "kWh"): 1.0e3 / J_PER_MWH,
}
_FACTORS |= {(si, disp): f for si, (disp, f) in DISPLAY_UNITS.items()}

_SUFFIX = {
    "m/s": "mps",
    "1/s": "per_s",
    "MN m": "MNm",
    "kN m": "kNm",
    "MWh/year": "MWh_per_year",
    "-": "",
    "": "",
    "%": "pct",
}

#: Display names of channels and statistics (HTML sub/superscripts; plotly renders them, no MathJax).
LABELS = {
    "u_eff": "U<sub>eff</sub>",
    "delta_v": "δ<sub>v</sub>",
    "delta_h": "δ<sub>h</sub>",
    "I_eff": "I<sub>eff</sub>",
    "delta_mean": "mean of δ",
    "delta_std": "std of δ",
    "mean": "mean of δ",
    "std": "std of δ",
    "tower_base_fa": "Tower-bottom fore-aft M<sub>x,t</sub>",
    "blade_root_moop": "Blade-root flap (max of 3 blades)",
    "shaft_resultant": "Shaft resultant moment",
}


class FigureData(NamedTuple):
    """A figure, the tidy table behind it (what a CSV export holds; unit-bearing column names)
    and a one- or two-sentence caption saying what it shows and how to read it."""

    figure: go.Figure
    data: pd.DataFrame
    caption: str


def label_of(name: str) -> str:
    return LABELS.get(name, name)


def graph_config(filename: str) -> dict:
    """dcc.Graph ``config``: PNG export at twice the size under ``filename`` (made safe), no plotly
    logo, and no "Share chart" / send-to-cloud button (plotly.js 3 calls it sendChartToCloud,
    older releases sendDataToCloud; both removed, and no server URL to send to)."""
    safe = _slug(filename, 80) or "figure"
    return {
        "displaylogo": False,
        "showSendToCloud": False,
        "showEditInChartStudio": False,
        "plotlyServerURL": "",
        "modeBarButtonsToRemove": ["sendDataToCloud", "sendChartToCloud", "editInChartStudio"],
        "toImageButtonOptions": {"format": "png", "filename": safe, "scale": 2},
        "responsive": True,
    }


def _slug(text: object, limit: int) -> str:
    """Lower-case [a-z0-9_-] only, runs of anything else as one '_', trimmed, at most ``limit``."""
    s = re.sub(r"[^a-z0-9_-]+", "_", str(text).lower())
    s = re.sub(r"_{2,}", "_", s).strip("_-")
    return s[:limit].strip("_-")


def export_name(view: str, param_digest: str, ext: str) -> str:
    """A safe download name such as ``exceedance_3f2a9c1b0d4e.png``: only [a-z0-9_.-], a single
    dot (before the extension), no path separators, at most 72 characters."""
    v = _slug(view, 40) or "figure"
    d = _slug(param_digest, 24)
    e = re.sub(r"[^a-z0-9]+", "", str(ext).lower())[:8] or "dat"
    return f"{v}_{d}.{e}" if d else f"{v}.{e}"


def to_display(values, si_unit: str, display_unit: str | None = None) -> tuple[np.ndarray, str]:
    """``values`` [si_unit] in ``display_unit`` (default: :data:`DISPLAY_UNITS`, else unchanged)."""
    if display_unit is None:
        display_unit = DISPLAY_UNITS.get(si_unit, (si_unit, 1.0))[0]
    if display_unit == si_unit:
        return np.asarray(values, float), si_unit
    try:
        factor = _FACTORS[(si_unit, display_unit)]
    except KeyError:
        raise ConfigError("display_unit", display_unit, f"a known conversion of {si_unit!r}") from None
    return np.asarray(values, float) * factor, display_unit


def column(name: str, unit: str) -> str:
    """Unit-bearing column name: ``column("time", "s") == "time_s"``, ``"tower_base_fa_MNm"``."""
    suffix = _SUFFIX.get(unit, re.sub(r"[^A-Za-z0-9]+", "", unit))
    return f"{name}_{suffix}" if suffix else name


def check_case(n_cases: int, case: int, what: str = "case") -> int:
    if isinstance(case, bool) or not isinstance(case, (int, np.integer)) or not 0 <= case < n_cases:
        raise ConfigError(what, case, f"a case index in 0..{n_cases - 1}")
    return int(case)


def case_label(cases: pd.DataFrame, case: int) -> str:
    row = cases.iloc[case]
    label = row.get("label")
    return str(label) if isinstance(label, str) and label else f"case {case}"


def intervals(time: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of ``mask`` as (start, end) times [s]: from the first sample of a run to the
    first sample after it (the last sample of the series when the run reaches the end)."""
    m = np.zeros(np.size(mask) + 2, np.int8)
    m[1:-1] = np.asarray(mask, bool)
    edges = np.flatnonzero(np.diff(m))
    last = len(time) - 1
    return [(float(time[a]), float(time[min(b, last)])) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def shade_intervals(
    fig: go.Figure, spans: Sequence[tuple[float, float]], color: str, name: str, legend: bool = True
) -> None:
    """One full-height rectangle (below the traces) per span on the shared time axis; the first
    carries the legend entry ``name``."""
    for k, (t0, t1) in enumerate(spans):
        fig.add_shape(
            type="rect",
            xref="x",
            yref="paper",
            x0=t0,
            x1=t1,
            y0=0,
            y1=1,
            fillcolor=color,
            line=dict(width=0),
            layer="below",
            name=name,
            legendgroup=name,
            showlegend=bool(legend and k == 0),
        )


def empty_figure(message: str, title: str = "") -> go.Figure:
    """A blank figure that says why it is blank."""
    fig = go.Figure()
    fig.add_annotation(
        text=message, x=0.5, y=0.5, xref="paper", yref="paper", font=dict(size=14, color=COLORS["reference"])
    )
    fig.update_xaxes(visible=False)
    fig.update_yaxes(visible=False)
    return apply(fig, title, height=300, legend_rows=0)
