"""Headless Chromium against a live ``tlac app`` on the small set: the Closed-loop view opens on
the case where TLAC derates most and the ranking's buttons switch cases; the keyboard reaches Run
from the top of the page in two presses; an invalid field is marked invalid (aria-invalid, red
border) with the summary beside Run; a browser that prefers dark gets a dark page and dark
figures."""

from __future__ import annotations

import numpy as np
import pytest
from playwright.sync_api import Page, expect

from app import ids
from app.ids import Ids
from tests.app.test_browser import _open, _param, _set, _wait_figure, errors  # noqa: F401 - errors is a fixture

pytestmark = pytest.mark.browser


def _expected_top(env) -> tuple[str, str]:
    """(label of the case the default set's replay derates longest, label of the first case),
    straight from tlac_core: the replay of the held-out thresholds on the baseline runs."""
    from tlac_core.analysis.replay import replay
    from tlac_core.control.tlac import TlacParams
    from tlac_core.simulation.setup import default_setup
    from tlac_core.store import Store
    from tlac_core.workflow.runs import load_runs
    from tlac_core.workflow.tlac import prepare_tlac

    store, setup = Store(env.cache, readonly=True), default_setup()
    base = load_runs(store, setup, env.case_set.cases())
    thr = load_runs(store, setup, env.threshold_set.cases())
    params = TlacParams()
    prep = prepare_tlac(params, setup, thr)
    rep = replay(base, params, prep.thresholds.table, prep.cutoff, float(setup.turbine.generator.rated_power))
    labels = list(base.cases["label"])
    return labels[int(np.argmax(rep.derated_fraction))], labels[0]


def test_the_closed_loop_view_opens_on_the_top_ranked_case(page: Page, live_app, env, errors):  # noqa: F811
    top, first = _expected_top(env)
    assert top != first  # the small set's first case is not where the default set derates most
    _open(page, live_app.url)
    page.click("#tab-closed-loop")
    rows = page.locator(f"#{Ids.CASE_RANKING} tbody tr")
    expect(rows.first.locator("th")).to_have_text(top, timeout=30_000)
    expect(page.locator(f"#{Ids.CL_CASE}")).to_contain_text(top)
    _wait_figure(page, "closed-loop-timeseries")
    title = page.evaluate(f"() => document.querySelector('#{ids.graph('closed-loop-timeseries')} .js-plotly-plot')"
                          ".layout.title.text")
    assert top in title
    expect(rows.first.locator("button")).to_be_disabled()  # the shown case
    second = rows.nth(1).locator("th").inner_text()
    rows.nth(1).locator("button").click()
    expect(page.locator(f"#{Ids.CL_CASE}")).to_contain_text(second)
    expect(rows.nth(1)).to_have_class("current")


def test_tab_from_the_top_of_the_page_reaches_run_in_two_presses(page: Page, live_app, errors):  # noqa: F811
    _open(page, live_app.url)
    page.evaluate("() => document.activeElement && document.activeElement.blur()")
    page.keyboard.press("Tab")
    expect(page.locator(f"#{Ids.SKIP_TO_RUN}")).to_be_focused()
    expect(page.locator(f"#{Ids.SKIP_TO_RUN}")).to_be_visible()  # shown while focused
    page.keyboard.press("Enter")
    expect(page.locator(f"#{Ids.RUN}")).to_be_focused()
    # the q slider's thumb has an accessible name and a numeric readout beside it
    expect(page.get_by_role("slider", name="q (threshold quantile)")).to_have_attribute("aria-valuenow", "0.8")
    expect(page.locator(f"#{Ids.Q_READOUT}")).to_have_text("q = 0.800")


def test_an_invalid_field_is_marked_and_summarised_next_to_run(page: Page, live_app, errors):  # noqa: F811
    _open(page, live_app.url)
    box = page.locator(_param("p_lim"))
    wrapper = page.locator("#row-p_lim .param-input")
    normal = wrapper.evaluate("e => getComputedStyle(e).borderTopColor")
    _set(page, "p_lim", 0.1)
    expect(box).to_have_attribute("aria-invalid", "true")
    expect(wrapper).to_have_css("border-top-color", "rgb(176, 0, 32)")  # --error of app.css
    assert normal != "rgb(176, 0, 32)"
    summary = page.locator(f"#{Ids.INVALID_SUMMARY}")
    expect(summary).to_contain_text("1 invalid value (p_lim)")
    run, note = page.locator(f"#{Ids.RUN}").bounding_box(), summary.bounding_box()
    assert abs(note["y"] - run["y"]) < 80  # beside Run, not at the end of the panel
    _set(page, "p_lim", 0.8)
    expect(box).not_to_have_attribute("aria-invalid", "true")
    expect(summary).to_be_hidden()


def _colours(page: Page, url: str) -> tuple[str, str]:
    _open(page, url)
    body = page.evaluate("() => getComputedStyle(document.body).backgroundColor")
    # the figure's paper colour as the browser resolves it (plotly keeps the string it was given)
    paper = page.evaluate("(sel) => { const c = document.querySelector(sel)._fullLayout.paper_bgcolor; "
                          "const d = document.createElement('div'); d.style.color = c; document.body.appendChild(d); "
                          "const v = getComputedStyle(d).color; d.remove(); return v; }",
                          f"#{ids.graph('replay-summary')} .js-plotly-plot")
    return body, paper


def test_a_browser_that_prefers_dark_gets_a_dark_page_and_dark_figures(browser, live_app):
    seen = {}
    for scheme in ("light", "dark"):
        context = browser.new_context(color_scheme=scheme, viewport={"width": 1500, "height": 1000})
        try:
            seen[scheme] = _colours(context.new_page(), live_app.url)
        finally:
            context.close()
    assert seen["light"] == ("rgb(246, 247, 248)", "rgb(255, 255, 255)")  # --bg of app.css, white paper
    assert seen["dark"] == ("rgb(21, 23, 26)", "rgb(30, 33, 38)")  # theme-dark.css, theme.DARK_COLORS["white"]
