"""The export matrix: every figure of the page x PNG / SVG / HTML / CSV through the export
callback with the real renderer (kaleido 1.x on Debian's Chromium, one server for the module),
each file checked for its content with the independent decoders of export_checks: PNG and SVG
decode at the figure's size and are not blank (SVG: one drawn group per trace), the HTML file
holds the figure's traces point for point, the CSV holds every trace's points. Then the zoom:
an export of a zoomed view is drawn with the on-screen ranges, its CSV keeps all data and says so.

The closed-loop figures need runs: the small set is run closed loop twice (held-out and in-sample
thresholds, two History sets), which makes the module slow."""

from __future__ import annotations

import base64
import dataclasses
import os
import re
from types import SimpleNamespace

import numpy as np
import pytest
from export_checks import (
    blank_fraction,
    columns_holding,
    decode_png,
    html_figure,
    pixels_of,
    png_size,
    read_export_csv,
    svg_root,
    svg_size,
    trace_arrays,
    trace_colors,
)

from app import exports, ids
from app.services import Services
from app.views.built import built_figure
from app.views.common import make_state
from app.views.exports import export_figure
from app.views.panel import params_store
from tests.app.conftest import CHROMIUM

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not os.path.exists(CHROMIUM), reason="needs Debian's Chromium for kaleido")]

#: points a figure draws that are derived from its table, not rows of it: the frequency where a
#: coherence falls to 0.5 (named in the trace) and the fitted loads at the target probabilities
#: (the load-change table's rows, exported with that figure)
DERIVED = {"coherence": "crossing", "exceedance": "at target probability"}
DEFAULT_SIZE = (1100, 600)  # [px] the documented export size of a figure without its own
SVG_NS = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def matrix(env):
    """Services with two closed-loop sets of the small set, and the page state showing them."""
    svc = Services(env.cache, str(env.set_file), threshold_set=str(env.thr_file), n_boot=20)
    params = dataclasses.replace(env.params, p_lim=0.7)
    for mode in ("held-out", "in-sample"):
        svc.run_closed_loop(params, mode=mode)
    a, b = svc.setup_digest(params, "in-sample"), svc.setup_digest(params, "held-out")
    data = params_store(params, "in-sample")
    compare = (a, b, 0, "tower_base_fa")  # the Compare tab's A, B, case and channel
    return SimpleNamespace(svc=svc, data=data, a=a, b=b, compare=compare,
                           state=make_state(data, hist_a=a, hist_b=b, cmp_a=a, cmp_b=b, cmp_case=0,
                                            cmp_channel="tower_base_fa"))


@pytest.fixture(scope="module", autouse=True)
def renderer():
    """One kaleido server for the whole matrix (started by the first image, stopped at the end)."""
    saved = {k: os.environ.get(k) for k in ("BROWSER_PATH", "CHOREO_PROXY_SERVER")}
    os.environ.update(BROWSER_PATH=CHROMIUM, CHOREO_PROXY_SERVER=exports.LOOPBACK_PROXY)
    assert exports.kaleido_available()
    yield
    exports.stop_image_server()
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def built(m, name):
    """The FigureData the export callback exports (the same builder and state)."""
    return built_figure(m.svc, name, m.state)


def export(m, name, fmt, view=None) -> tuple[bytes | str, str, str]:
    """(file content, file name, message) of one export click."""
    out, message = export_figure(m.svc, {"figure": name, "fmt": fmt}, 1, m.data, hist_a=m.a, hist_b=m.b,
                                 view=view, compare=m.compare)
    assert isinstance(out, dict), (name, fmt, message)
    content = base64.b64decode(out["content"]) if out.get("base64") else out["content"]
    return content, out["filename"], message


def expected_size(fig) -> tuple[int, int]:
    return fig.layout.width or DEFAULT_SIZE[0], fig.layout.height or DEFAULT_SIZE[1]


def test_every_figure_is_built_with_data(matrix):
    """The matrix exports real figures: no placeholder, every figure with traces."""
    for name in ids.FIGURES:
        fd = built(matrix, name)
        assert fd.figure.data and not fd.data.empty, (name, fd.caption)
        assert not fd.caption.startswith(("This figure failed", "Cannot show", "The view opens")), name


@pytest.mark.parametrize("name", ids.FIGURES)
def test_png_export(matrix, name):
    png, filename, _ = export(matrix, name, "png")
    assert filename == f"{name}_{matrix.a}.png"  # the set's one name
    w, h = expected_size(built(matrix, name).figure)
    assert png_size(png) == (2 * w, 2 * h)  # scale 2
    pixels = decode_png(png)
    assert pixels.shape[:2] == (2 * h, 2 * w)
    assert blank_fraction(pixels) < 0.99, "a blank image"
    # the traces are drawn: one of their own (opaque, not grey) colours covers a visible area
    colors = set().union(*[trace_colors(t) for t in built(matrix, name).figure.to_dict()["data"]])
    if colors:
        assert max(pixels_of(pixels, c) for c in colors) >= 100, "no trace drawn"


def _trace_groups(root) -> list:
    return [g for g in root.iter(f"{SVG_NS}g") if re.search(r"\btrace\b", g.get("class", ""))]


@pytest.mark.parametrize("name", ids.FIGURES)
def test_svg_export(matrix, name):
    svg, _, _ = export(matrix, name, "svg")
    root = svg_root(svg)
    fig = built(matrix, name).figure
    assert svg_size(root) == expected_size(fig)
    drawn = [t for t in fig.data if t.type != "table" and t.visible is not False]
    tables = [t for t in fig.data if t.type == "table"]
    assert len(_trace_groups(root)) >= len(drawn)
    paths = [p.get("d") for g in _trace_groups(root) for p in g.iter(f"{SVG_NS}path") if p.get("d")]
    assert len(paths) >= len(drawn)
    if tables:  # a table is drawn as text cells: every header of every table is there
        text = " ".join(" ".join(t.itertext()) for t in root.iter(f"{SVG_NS}text"))  # lines are tspans
        for tab in tables:
            for head in tab.header.values:  # a <br> in a head is a line break: each line is a text
                for line in str(head).split("<br>"):
                    assert re.sub(r"<[^>]+>", "", line) in text, head


@pytest.mark.parametrize("name", ids.FIGURES)
def test_html_export_holds_the_figure_data(matrix, name):
    text, filename, _ = export(matrix, name, "html")
    assert filename.endswith(".html") and text.lstrip().lower().startswith("<!doctype html>")
    got = html_figure(text)
    fig = built(matrix, name).figure.to_dict()
    assert len(got["data"]) == len(fig["data"])
    for mine, theirs in zip(fig["data"], got["data"], strict=True):
        assert mine.get("type", "scatter") == theirs.get("type", "scatter") and mine.get("name") == theirs.get("name")
        for (a, _), (b, _) in zip(trace_arrays(mine), trace_arrays(theirs), strict=True):
            np.testing.assert_allclose(b, a, rtol=1e-12)
    assert got["layout"]["title"]["text"] == fig["layout"]["title"]["text"]


@pytest.mark.parametrize("name", ids.FIGURES)
def test_csv_export_holds_every_trace(matrix, name):
    text, filename, _ = export(matrix, name, "csv")
    assert filename.endswith(".csv")
    notes, table = read_export_csv(text)
    fd = built(matrix, name)
    assert notes == [] and list(table.columns) == list(fd.data.columns) and len(table) == len(fd.data)
    for k, trace in enumerate(fd.figure.to_dict()["data"]):
        if DERIVED.get(name, "\0") in str(trace.get("name")):
            continue
        arrays = trace_arrays(trace)
        if trace.get("type") == "table" and not arrays:  # a table of text: one CSV row per table row
            assert len(table) == len(trace["cells"]["values"][0]), (name, k)
            continue
        if not arrays and not _numeric_or_none(trace):  # a legend entry without points (x = y = [None])
            continue
        assert arrays, (name, k, trace.get("name"))
        held = [columns_holding(table, a) for a in arrays]
        assert all(held), f"{name}: trace {k} ({trace.get('name')!r}) is not in the CSV"


def _numeric_or_none(trace: dict) -> bool:
    """Whether a drawn trace has any point (a legend-only entry has x = y = [None])."""
    return any(v is not None for key in ("x", "y") for v in (trace.get(key) or []))


# ----------------------------------------------------------------------------- what is seen is exported
def _tick_values(root, axis: str) -> list[float]:
    out = []
    for g in root.iter(f"{SVG_NS}g"):
        if axis + "tick" in g.get("class", "").split():
            for t in g.iter(f"{SVG_NS}text"):
                try:
                    out.append(float((t.text or "").replace("\u2212", "-")))
                except ValueError:
                    pass
    return out


def test_a_zoomed_view_is_what_png_svg_and_html_show_and_the_csv_says_it_holds_all(matrix):
    name = "coherence"  # a log frequency axis (plotly keeps its range in log10) and coherence 0 … 1
    assert built(matrix, name).figure.layout.xaxis.type == "log"
    view = {"xaxis": [np.log10(0.05), np.log10(0.2)], "yaxis": [0.4, 0.9]}
    svg, _, message = export(matrix, name, "svg", view)
    assert "as on screen: xaxis -1.30103 to -0.69897, yaxis 0.4 to 0.9" in message
    root = svg_root(svg)
    xt, yt = _tick_values(root, "x"), _tick_values(root, "y")
    assert len(xt) >= 2 and all(0.05 <= x <= 0.2 for x in xt), xt
    assert len(yt) >= 2 and all(0.4 <= y <= 0.9 for y in yt), yt
    full = _tick_values(svg_root(export(matrix, name, "svg")[0]), "x")
    assert max(full) > 0.2  # unzoomed, the axis goes further
    html = html_figure(export(matrix, name, "html", view)[0])
    assert html["layout"]["xaxis"]["range"] == view["xaxis"] and html["layout"]["xaxis"]["autorange"] is False
    assert len(html["data"]) == len(built(matrix, name).figure.data)  # all points kept: zoom out in the file
    assert export(matrix, name, "png", view)[0] != export(matrix, name, "png")[0]
    text, _, message = export(matrix, name, "csv", view)
    notes, table = read_export_csv(text)
    assert notes and "all data" in notes[0] and "xaxis -1.30103 to -0.69897" in notes[0] and "all data" in message
    _, full_table = read_export_csv(export(matrix, name, "csv")[0])
    assert table.equals(full_table)


def test_a_subplot_axis_zoom_reaches_only_that_axis(matrix):
    name = "closed-loop-timeseries"  # ten panels sharing the time axis
    html = html_figure(export(matrix, name, "html", {"xaxis3": [60.0, 90.0], "yaxis99": [0, 1]})[0])
    assert html["layout"]["xaxis3"]["range"] == [60.0, 90.0]
    assert "yaxis99" not in html["layout"]
    assert html["layout"]["xaxis"].get("range") != [60.0, 90.0]
