"""Exports: standalone HTML, CSV with neutralised formula cells, server-side PNG/SVG via kaleido
(one persistent server in this process, never in a fork child, None without a browser), the
modebar config and safe export file names."""

import io
import os
import pickle
import re
from pathlib import Path

import pandas as pd
import plotly.graph_objects as go
import pytest
from figure_data import results
from hypothesis import given
from hypothesis import strategies as st

from app import exports
from app.figures import coherence_figure, exceedance_figure, export_name, graph_config

CHROMIUM = Path("/usr/bin/chromium")


def small_figure() -> go.Figure:
    fig = go.Figure(go.Scatter(x=[0, 1, 2], y=[1, 3, 2], name="tower [MN m]"))
    fig.update_layout(title="export test", width=400, height=300)
    return fig


def test_figure_html_is_standalone_with_the_plotly_bundle():
    html = exports.figure_html(small_figure())
    assert html.lstrip().lower().startswith("<!doctype html>")
    assert "plotly.js v" in html and "Plotly.newPlot" in html and len(html) > 1_000_000
    assert not re.search(r"<script[^>]*\bsrc=", html)  # nothing loaded from elsewhere (no CDN, no MathJax)
    assert '"showSendToCloud": false' in html or '"showSendToCloud":false' in html


def test_data_csv_neutralises_formula_cells():
    df = pd.DataFrame(
        {
            "label": [
                "=cmd|' /C calc'!A0",
                "+SUM(A1)",
                "-2+3",
                "@import",
                "\tTAB",
                "\rCR",
                "-1.5",
                "+2e3",
                "plain",
                None,
            ],
            "value_MNm": [-1.5, 2.0, -3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, -0.25],
            '=HYPERLINK("x")': list(range(10)),
        }
    )
    text = exports.data_csv(df)
    back = pd.read_csv(io.StringIO(text), keep_default_na=False, dtype={"label": str})
    assert list(back.columns) == ["label", "value_MNm", '\'=HYPERLINK("x")']
    assert back["label"].tolist() == [
        "'=cmd|' /C calc'!A0",
        "'+SUM(A1)",
        "'-2+3",
        "'@import",
        "'\tTAB",
        "'\rCR",
        "-1.5",
        "+2e3",
        "plain",
        "",
    ]
    assert back["value_MNm"].tolist() == df["value_MNm"].tolist()  # numbers stay numbers, signs and all
    assert "'-1.5" not in text and ",'-0.25" not in text
    for line in text.split("\r\n")[1:]:  # no row starts with a formula (plain numbers such as +2e3 may)
        assert not re.match(r"[=@\t\r]|[+-](?![0-9.])", line), line


def test_data_csv_of_a_figure_table():
    r = results()
    out = exceedance_figure(r.curves_baseline, r.curves_tlac, r.compare)
    back = pd.read_csv(io.StringIO(exports.data_csv(out.data)))
    assert list(back.columns) == list(out.data.columns)
    pd.testing.assert_series_equal(back["load_MNm"], out.data["load_MNm"], check_exact=False, rtol=1e-12)


def test_no_browser_means_no_image_and_no_server(monkeypatch):
    monkeypatch.setattr(exports, "browser_path", lambda: None)
    assert exports.kaleido_available() is False
    assert exports.figure_image(small_figure(), "png") is None
    with pytest.raises(ValueError, match="fmt"):
        exports.figure_image(small_figure(), "eps")


@pytest.mark.skipif(not CHROMIUM.is_file(), reason="needs Debian's Chromium at /usr/bin/chromium for kaleido")
def test_kaleido_png_and_svg_from_one_server_and_none_in_a_fork(monkeypatch):
    monkeypatch.setenv("BROWSER_PATH", str(CHROMIUM))
    monkeypatch.setenv("CHOREO_PROXY_SERVER", exports.LOOPBACK_PROXY)
    assert exports.kaleido_available()
    try:
        png = exports.figure_image(small_figure(), "png")
        assert png is not None and png[:8] == b"\x89PNG\r\n\x1a\n"
        # width 400 px at scale 2 (the PNG header's IHDR holds width, height as big-endian ints)
        assert int.from_bytes(png[16:20], "big") == 800 and int.from_bytes(png[20:24], "big") == 600
        started = exports._state["started_pid"]
        assert started == os.getpid()
        fig = coherence_figure(results().coherence).figure
        svg = exports.figure_image(fig.to_dict(), "svg")  # a dcc.Graph figure dict works too
        assert svg is not None and b"<svg" in svg[:200] and b"coherence" in svg
        assert exports._state["started_pid"] == started  # the same persistent server
        # a forked child (a Dash background job) must neither hang nor start a server
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # child
            try:
                os.write(write, pickle.dumps((exports.kaleido_available(), exports.figure_image(fig, "png"))))
            finally:
                os._exit(0)
        os.close(write)
        with os.fdopen(read, "rb") as f:
            available, image = pickle.loads(f.read())
        os.waitpid(pid, 0)
        assert available is False and image is None
    finally:
        exports.stop_image_server()


def _child_can_render() -> bool:
    from app import exports as fresh

    return fresh.kaleido_available()


def test_a_worker_process_never_renders_even_if_it_imports_exports_itself():
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")  # a fresh import: no fork flag, only the worker check
    with ctx.Pool(1) as pool:
        assert pool.apply(_child_can_render) is False


def test_graph_config_hides_send_to_cloud():
    cfg = graph_config("exceedance_3f2a9c1b0d4e")
    assert cfg["displaylogo"] is False and cfg["showSendToCloud"] is False
    assert {"sendDataToCloud", "sendChartToCloud"} <= set(cfg["modeBarButtonsToRemove"])
    assert cfg["toImageButtonOptions"] == {"format": "png", "filename": "exceedance_3f2a9c1b0d4e", "scale": 2}
    assert "/" not in graph_config("../../etc/passwd")["toImageButtonOptions"]["filename"]


def test_export_name_examples():
    assert export_name("exceedance", "3f2a9c1b0d4e", "png") == "exceedance_3f2a9c1b0d4e.png"
    assert export_name("Closed loop", "ABC", ".CSV") == "closed_loop_abc.csv"
    assert export_name("../../etc/passwd", "..", "/sh") == "etc_passwd.sh"
    assert export_name("", "", "") == "figure.dat"


SAFE = re.compile(r"[a-z0-9_-]+(\.[a-z0-9]+)")


@given(st.text(max_size=300), st.text(max_size=300), st.text(max_size=40))
def test_export_name_is_safe_for_any_input(view, digest, ext):
    name = export_name(view, digest, ext)
    assert SAFE.fullmatch(name), name
    assert "/" not in name and "\\" not in name and ".." not in name
    assert not name.startswith((".", "-")) and 3 <= len(name) <= 72
