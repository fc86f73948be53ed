"""Headless Chromium against a live ``tlac app``: a server-side export of a figure the user
zoomed is drawn with the on-screen ranges (the clientside callback reads them from the plotted
figure), and its CSV holds all data and says so."""

from __future__ import annotations

from pathlib import Path

import pytest
from export_checks import html_figure, read_export_csv
from playwright.sync_api import Page

from app import ids
from tests.app.test_browser import _open, _wait_figure, errors  # noqa: F401 - errors is a fixture

pytestmark = pytest.mark.browser


def test_an_export_of_a_zoomed_figure_is_what_is_seen(page: Page, live_app, errors):  # noqa: F811
    _open(page, live_app.url)
    _wait_figure(page, "coherence")
    gd = f"document.querySelector('#{ids.graph('coherence')} .js-plotly-plot')"
    # a zoom as the mouse makes it: plotly.js's relayout with the new ranges (log axis: log10)
    page.evaluate(f"() => Plotly.relayout({gd}, {{'xaxis.range': [-1.3, -0.7], 'yaxis.range': [0.4, 0.9]}})")
    with page.expect_download(timeout=60_000) as dl:
        page.click(f"#{ids.card('coherence')} .export-html")
    layout = html_figure(Path(dl.value.path()).read_text())["layout"]
    assert layout["xaxis"]["range"] == [-1.3, -0.7] and layout["yaxis"]["range"] == [0.4, 0.9]
    with page.expect_download() as dl:
        page.click(f"#{ids.card('coherence')} .export-csv")
    notes, table = read_export_csv(Path(dl.value.path()).read_text())
    assert notes and "all data" in notes[0] and "xaxis -1.3 to -0.7" in notes[0]
    assert table["freq_Hz"].max() > 0.2  # not cut to the view
    page.evaluate(f"() => Plotly.relayout({gd}, {{'xaxis.autorange': true, 'yaxis.autorange': true}})")
    with page.expect_download() as dl:
        page.click(f"#{ids.card('coherence')} .export-html")
    layout = html_figure(Path(dl.value.path()).read_text())["layout"]
    assert layout["xaxis"].get("autorange") is not False  # autoscaled again: the figure's own ranges
