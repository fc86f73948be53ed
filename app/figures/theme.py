"""One look for every figure of the dashboard: colours with a fixed meaning and a plotly template.

Colours come from the Okabe-Ito palette (distinguishable with the common colour-vision
deficiencies and in greyscale print): baseline vs TLAC, NTM vs ETM, actual vs estimated, and the
three estimated channels. The template is white, with light grid lines, a sans-serif font and
the legend above the plot, so figures read the same on screen, in exported PNG/SVG and on paper.

Dark scheme (a browser that prefers dark): :func:`for_scheme` recolours a built figure with
:data:`DARK_COLORS`, the dark counterpart of every light-theme colour of :data:`COLORS` (the
backgrounds, text, axes, grid, table fills, guides); the data colours keep their meaning and
value. Only colour properties are touched (keys ending in ``color``, ``colorway``), never text.
Exported files (PNG/SVG/HTML built on the server) stay light: they go into reports.
"""

from __future__ import annotations

import plotly.graph_objects as go

__all__ = ["COLORS", "CHANNEL_COLORS", "DASH", "TEMPLATE", "TEMPLATE_DARK", "DARK_COLORS", "FONT_FAMILY", "SCHEMES",
           "apply", "for_scheme", "top_margin"]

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
                cells=dict(align="left", font=dict(size=11), line=dict(color=COLORS["grid"]), height=24,
                           fill=dict(color="white")),
            )
        ],
    ),
)


#: the legend's top edge below the container's top [px] (under the title), the room of one of its
#: rows and below it [px]: plotly.js drew one row (font 11) 29 px high with 12 px under it, 33 px
#: with a shape's legend item (the closed-loop time series); 30 and 16 hold every figure's legend
#: in the browser tests' 1500 px wide page (tests/app/test_browser.py)
LEGEND_TOP, LEGEND_ROW, LEGEND_GAP = 40, 30, 16
TITLE_ONLY = 48  #: the top margin under the title alone [px]
PANEL_TITLES = 26  #: the room of subplot titles above the plots [px]


def top_margin(legend_rows: int = 1, panel_titles: bool = False) -> int:
    """The top margin [px] that holds the title, ``legend_rows`` legend rows and, with
    ``panel_titles``, the subplot titles. plotly.js's automargin still makes room for a legend that
    takes more rows than that, but only by drawing the figure a second time (the coherence and
    the estimation time series were drawn twice on the way to the first view)."""
    rows = max(int(legend_rows), 0)
    if rows == 0:
        return TITLE_ONLY + (PANEL_TITLES if panel_titles else 0)
    return LEGEND_TOP + LEGEND_ROW * rows + (PANEL_TITLES if panel_titles else LEGEND_GAP)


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
    top = top_margin(legend_rows, panel_titles)
    fig.update_layout(
        template=TEMPLATE,
        height=h,
        title=dict(text=title, yref="container", y=1 - 10 / h, yanchor="top"),
        legend=dict(yref="container", y=1 - LEGEND_TOP / h, yanchor="top"),
        margin=dict(t=top),
    )
    fig.update_layout(**layout)
    return fig


SCHEMES = ("light", "dark")

#: light-theme colour -> its dark-scheme counterpart (backgrounds dark, ink light)
DARK_COLORS = {
    "white": "#1e2126",
    "#ffffff": "#1e2126",
    "#fff": "#1e2126",
    COLORS["text"]: "#e6e6e6",  # also actual and threshold
    COLORS["selected"]: "#f2f2f2",
    "black": "#f2f2f2",
    COLORS["axis"]: "#b4b8be",
    COLORS["grid"]: "#343840",
    COLORS["table_header"]: "#2a2e34",
    COLORS["table_highlight"]: "#4a3520",
    COLORS["neutral"]: "#b0b0b0",
    COLORS["reference"]: "#9aa0a6",
    COLORS["transient"]: "rgba(200, 200, 200, 0.12)",
    "rgba(255, 255, 255, 0.85)": "rgba(30, 33, 38, 0.85)",
}


def _norm(colour: str) -> str:
    return colour.replace(" ", "").lower()


_DARK = {_norm(k): v for k, v in DARK_COLORS.items()}


def _is_colour_key(key: str) -> bool:
    return key.endswith("color") or key == "colorway"


def _recolour(obj, colour: bool = False):
    """``obj`` (a figure's JSON) with the light colours under colour keys swapped (a new structure:
    the input, possibly memoised, is left alone; numeric arrays are passed through)."""
    if isinstance(obj, str):
        return _DARK.get(_norm(obj), obj) if colour else obj
    if isinstance(obj, dict):
        return {k: _recolour(v, colour or _is_colour_key(k)) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        if not colour and not any(isinstance(v, dict | list | tuple) for v in obj[:1]):
            return obj  # data arrays and text lists: nothing to recolour
        return [_recolour(v, colour) for v in obj]
    return obj


def for_scheme(fig, scheme: str = "light"):
    """``fig`` (a go.Figure or its dict) as drawn in ``scheme``: itself for light, a recoloured
    figure dict for dark."""
    if scheme != "dark":
        return fig
    data = fig.to_dict() if isinstance(fig, go.Figure) else fig
    return _recolour(data)


#: the template as the dark scheme draws it
TEMPLATE_DARK = go.layout.Template(_recolour(TEMPLATE.to_plotly_json()))
