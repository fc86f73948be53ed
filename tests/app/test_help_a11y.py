"""Help tab, accessibility and colour schemes without a browser: the glossary covers the terms a
first-time user meets, the Help button opens its tab, the invalid-value summary next to Run names
the fields, the dark scheme recolours a figure's light colours (and only colours), and the
request's scheme comes from its cookie."""

from __future__ import annotations

import flask
import plotly.graph_objects as go
import pytest
from dash.exceptions import PreventUpdate

from app import ids
from app.figures.theme import COLORS, DARK_COLORS, TEMPLATE, TEMPLATE_DARK, apply, for_scheme
from app.services import PANEL_ORDER, default_values
from app.views import help as help_view
from app.views import panel
from app.views.color_scheme import COOKIE, request_scheme

ID_LIST = [ids.param(n) for n in PANEL_ORDER]


def test_the_glossary_explains_the_terms_of_the_panel_and_the_views():
    terms = " ".join(t for t, _ in help_view.GLOSSARY)
    for needed in ("NTM", "ETM", "DLC 1.2", "DLC 1.3", "δ (delta)", "δ_UB", "T_BS", "T_BL", "long-buffer mode",
                   "p_lim", "q (threshold quantile)", "held-out thresholds", "P_sp", "U_LB, U_UB"):
        assert needed in terms, needed
    assert len(help_view.FIRST_TUNING) == 3
    anchors = [help_view.term_id(t) for t, _ in help_view.GLOSSARY]
    assert len(set(anchors)) == len(anchors)  # every entry has its own anchor
    # the paper's numbers as the glossary states them (Dong & Lio: T_BS 60 s, T_BL 10 min, q 0.8, p_lim 0.8)
    text = dict(help_view.GLOSSARY)
    assert "60 s" in text["T_BS"] and "10 min" in text["T_BL"] and "0.8" in text["q (threshold quantile)"]


def test_the_help_button_opens_the_help_tab():
    assert help_view.open_help(1) == help_view.TAB
    with pytest.raises(PreventUpdate):
        help_view.open_help(0)


def test_the_summary_next_to_run_names_the_invalid_fields():
    values = {**default_values(), "p_lim": 0.1, "t_bs": 1.0}
    vals = [([panel._ON] if values[n] else []) if n == "long_buffer" else values[n] for n in PANEL_ORDER]
    messages, note = panel.validate_panel(vals, ID_LIST, "auto")
    assert note.startswith("2 invalid values (p_lim, T_BS (short buffer)):")
    assert sum(bool(m) for m in messages) == 2


# ----------------------------------------------------------------------------- colour schemes
def _figure() -> go.Figure:
    fig = go.Figure(go.Scatter(x=[1, 2, 3], y=[4, 5, 6], text=["white", "#222222", "a"],
                               line=dict(color=COLORS["actual"]), marker=dict(color=COLORS["baseline"])))
    fig.add_annotation(text="white", bgcolor="rgba(255, 255, 255, 0.85)", font=dict(color=COLORS["text"]))
    return apply(fig, "test")


def test_the_dark_scheme_swaps_light_colours_for_dark_ones_and_leaves_the_rest():
    fig = _figure()
    dark = for_scheme(fig, "dark")
    lay, tr = dark["layout"], dark["data"][0]
    assert lay["template"]["layout"]["paper_bgcolor"] == DARK_COLORS["white"]
    assert lay["template"]["layout"]["font"]["color"] == DARK_COLORS[COLORS["text"]]
    assert lay["template"]["layout"]["xaxis"]["gridcolor"] == DARK_COLORS[COLORS["grid"]]
    assert tr["line"]["color"] == DARK_COLORS[COLORS["actual"]]
    assert tr["marker"]["color"] == COLORS["baseline"]  # data colours keep their meaning
    assert lay["annotations"][0]["bgcolor"] == "rgba(30, 33, 38, 0.85)"
    assert lay["annotations"][0]["text"] == "white" and list(tr["text"]) == ["white", "#222222", "a"]  # text is text
    assert list(tr["y"]) == [4, 5, 6]
    # the figure itself (possibly memoised) is untouched, and light returns it as it is
    assert fig.layout.template.layout.paper_bgcolor == "white" and fig.data[0].line.color == COLORS["actual"]
    assert for_scheme(fig, "light") is fig


def test_the_dark_template_has_dark_backgrounds_and_light_ink():
    def luminance(hex_colour: str) -> float:
        r, g, b = (int(hex_colour[i:i + 2], 16) / 255 for i in (1, 3, 5))
        return 0.2126 * r + 0.7152 * g + 0.0722 * b
    assert TEMPLATE.layout.paper_bgcolor == "white"
    assert luminance(TEMPLATE_DARK.layout.paper_bgcolor) < 0.2 < 0.8 < luminance(TEMPLATE_DARK.layout.font.color)
    assert luminance(TEMPLATE_DARK.data.table[0].cells.fill.color) < 0.2


def test_the_request_scheme_comes_from_the_cookie():
    app = flask.Flask("t")
    assert request_scheme() == "light"  # outside a request (exports built for files)
    with app.test_request_context("/", headers={"Cookie": f"{COOKIE}=dark"}):
        assert request_scheme() == "dark"
    with app.test_request_context("/", headers={"Cookie": f"{COOKIE}=purple"}):
        assert request_scheme() == "light"
    with app.test_request_context("/"):
        assert request_scheme() == "light"
