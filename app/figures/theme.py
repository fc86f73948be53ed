"""One look for every figure of the dashboard: colours with a fixed meaning and a plotly template.

Colours come from the Okabe-Ito palette (distinguishable with the common colour-vision
deficiencies and in greyscale print): baseline vs TLAC, NTM vs ETM, actual vs estimated, and the
three estimated channels. The template is white, with light grid lines, a sans-serif font and
the legend above the plot, so figures read the same on screen, in exported PNG/SVG and on paper.
"""

from __future__ import annotations

import plotly.graph_objects as go

__all__ = ["COLORS", "CHANNEL_COLORS", "DASH", "TEMPLATE", "FONT_FAMILY", "apply"]

FONT_FAMILY = "Inter, 'Helvetica Neue', Helvetica, Arial, sans-serif"

#: Meaning -> colour. Baseline is a neutral blue, TLAC the contrasting vermillion.
COLORS = {
    "baseline": "#0072B2",
    "tlac": "#D55E00",
    "ntm": "#56B4E9",
    "etm": "#E69F00",
    "actual": "#222222",
    "estimated": "#0072B2",
    "threshold": "#222222",
    "reference": "#777777",  # the 0.5 lines and other guides
    "band_baseline": "rgba(0, 114, 178, 0.16)",
    "band_tlac": "rgba(213, 94, 0, 0.16)",
    "derated": "rgba(213, 94, 0, 0.13)",  # shading of the intervals where TLAC derates
    "transient": "rgba(120, 120, 120, 0.14)",  # the discarded start-up transient
    "selected": "#000000",
    "neutral": "#5B5B5B",  # quantities that belong to neither run (energy cost, parameter sets)
    "grid": "#E5E5E5",
    "axis": "#444444",
    "text": "#222222",
    "table_header": "#F0F0F0",
    "table_highlight": "#FFF1E0",
}

#: Colours of the three estimated channels (coherence, statistics).
CHANNEL_COLORS = {
    "u_eff": "#0072B2",
    "delta_v": "#009E73",
    "delta_h": "#CC79A7",
    "I_eff": "#0072B2",
    "delta_mean": "#009E73",
    "delta_std": "#CC79A7",
    "mean": "#009E73",
    "std": "#CC79A7",
}

#: Line dashes: thresholds dashed, the law demand and guides dotted; signals solid (dense
#: time series read badly dashed).
DASH = {"actual": "solid", "estimated": "solid", "threshold": "dash", "demand": "dot", "guide": "dot"}

_AXIS = dict(
    showline=True,
    linecolor=COLORS["axis"],
    linewidth=1,
    mirror=False,
    ticks="outside",
    tickcolor=COLORS["axis"],
    ticklen=4,
    showgrid=True,
    gridcolor=COLORS["grid"],
    gridwidth=1,
    zeroline=False,
    title=dict(standoff=6),
    automargin=True,
)

TEMPLATE = go.layout.Template(
    layout=go.Layout(
        font=dict(family=FONT_FAMILY, size=12, color=COLORS["text"]),
        title=dict(font=dict(size=15), x=0.0, xanchor="left", xref="paper"),
        paper_bgcolor="white",
        plot_bgcolor="white",
        colorway=[
            COLORS["baseline"],
            COLORS["tlac"],
            CHANNEL_COLORS["delta_v"],
            CHANNEL_COLORS["delta_h"],
            COLORS["etm"],
            COLORS["ntm"],
            "#F0E442",
            "#000000",
        ],
        xaxis=_AXIS,
        yaxis=_AXIS,
        legend=dict(
            orientation="h",
            x=0.0,
            xanchor="left",
            bgcolor="rgba(0,0,0,0)",
            font=dict(size=11),
            itemsizing="constant",
        ),
        margin=dict(l=70, r=24, t=80, b=56),
        hovermode="closest",
        hoverlabel=dict(font=dict(family=FONT_FAMILY, size=11)),
        annotationdefaults=dict(font=dict(size=11, color=COLORS["text"]), showarrow=False),
        bargap=0.25,
    ),
    data=dict(
        scatter=[go.Scatter(line=dict(width=1.6), marker=dict(size=6))],
        bar=[go.Bar(marker=dict(line=dict(width=0)))],
        table=[
            go.Table(
                header=dict(
                    fill=dict(color=COLORS["table_header"]),
                    font=dict(size=12),
                    align="left",
                    line=dict(color=COLORS["grid"]),
                ),
                cells=dict(align="left", font=dict(size=11), line=dict(color=COLORS["grid"]), height=24),
            )
        ],
    ),
)


def apply(
    fig: go.Figure,
    title: str,
    height: int | None = None,
    *,
    panel_titles: bool = False,
    legend_rows: int = 1,
    **layout,
) -> go.Figure:
    """Give ``fig`` the app's template, a title, a height [px] and a top margin that holds the title,
    the legend (``legend_rows`` lines, just under the title) and, with ``panel_titles``, the
    subplot titles above the plots; ``layout`` overrides anything. Returns ``fig``."""
    h = int(height or 450)
    top = 48 + 22 * max(legend_rows, 0) + (26 if panel_titles else 0)
    fig.update_layout(
        template=TEMPLATE,
        height=h,
        title=dict(text=title, yref="container", y=1 - 10 / h, yanchor="top"),
        legend=dict(yref="container", y=1 - 40 / h, yanchor="top"),
        margin=dict(t=top),
    )
    fig.update_layout(**layout)
    return fig
