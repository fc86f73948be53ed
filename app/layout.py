"""The page: header, the always-visible control panel, the run bar and replay preview, the tabs,
and the page-state stores. Built per page load (so a first visit after a first-use build, or a
second browser, starts from the store's current state)."""

from __future__ import annotations

from dash import dcc, html

from app.ids import FIRST_TAB, Ids
from app.services import check_params, default_values
from app.views import (
    closed_loop,
    compare,
    energy,
    estimation,
    exceedance,
    help,
    history,
    imported,
    panel,
    preview,
    run,
    separation,
    url_state,
)
from app.views.case_picker import default_case
from app.views.panel import params_store

__all__ = ["shell", "TABS"]

#: tab value -> (label, layout builder)
TABS = {
    "estimation": ("Estimation", estimation.layout),
    "separation": ("Separation", separation.layout),
    "closed-loop": ("Closed loop", closed_loop.layout),
    "exceedance": ("Exceedance", exceedance.layout),
    "energy": ("Energy", energy.layout),
    "history": ("History", history.layout),
    "compare": ("Compare", compare.layout),
    "imported": ("Imported", imported.layout),
    help.TAB: ("Help", help.layout),
}


def _stores(actx, params: dict, baseline: dict) -> list:
    return [
        dcc.Store(id=Ids.PARAMS, data=params),
        dcc.Store(id=Ids.BASELINE, data=baseline),
        dcc.Store(id=Ids.JOB_REQUEST, storage_type="session"),  # a reloaded page reattaches to its job
        *url_state.layout(),
        dcc.Store(id=Ids.JOB_RESULT),
        dcc.Store(id=Ids.CANCEL_ACK),
        dcc.Store(id=Ids.STORE_VERSION, data=actx.records.store_version()),
        dcc.Interval(id=Ids.JOB_POLL, interval=1000),
        dcc.Download(id=Ids.DOWNLOAD),
        dcc.Store(id=Ids.EXPORT_REQUEST),
    ]


def _header(svc) -> html.Header:
    ro = " (read-only)" if not svc.writable else ""
    return html.Header(className="header", children=[
        html.H1(["tlac", html.Span(" · turbulence-based load alleviation control, DTU 10 MW", className="subtitle")]),
        html.Div(className="header-meta", children=[
            html.Span(svc.case_set_description()), html.Span(f"store {svc.store_root}{ro}", className="store-path"),
            help.button()]),
    ])


def _skip_links() -> html.Nav:
    """The first stops of the Tab key: straight to Run, or to the parameters."""
    return html.Nav(className="skip-links", **{"aria-label": "skip links"}, children=[
        html.A("Skip to Run", href=f"#{Ids.RUN}", id=Ids.SKIP_TO_RUN, className="skip-link"),
        html.A("Skip to the parameters", href=f"#{Ids.PANEL}", className="skip-link")])


#: the views with a case picker: they start on the default case
CASE_TABS = ("estimation", "closed-loop", "compare")


def shell(actx, settle: bool = True) -> html.Div:
    """The page. ``settle``: come with the default set's replay preview, and start the case pickers
    on its top case with the first tab's figures drawn for it (computed here, waited for while the
    warm-up computes them, or read from an earlier start's: app.views.common.first_value), so
    that the first view waits for no callback; without, with placeholders and the pickers on the
    first case."""
    svc = actx.svc
    missing, total = svc.baseline_status()
    ready = missing == 0
    baseline = {"ready": ready, "missing": missing, "total": total}
    params = params_store(check_params(default_values()).params)
    # the pickers' start (0 when the runs cannot say: the figures then tell why)
    case = default_case(svc) if settle and ready else None
    tabs = dcc.Tabs(id=Ids.TABS, value=FIRST_TAB, className="tabs", children=[
        dcc.Tab(label=label, value=value, children=[imported.tab_note(value),
                                                    build(svc, case) if value in CASE_TABS else build(svc)],
                id=f"tab-{value}", className="tab", selected_className="tab-selected")
        for value, (label, build) in TABS.items()])
    return html.Div(className="app", children=[
        _skip_links(),
        *_stores(actx, params, baseline),
        _header(svc),
        html.Div(className="body", children=[
            panel.layout(upload_max_bytes=actx.settings.upload_max_bytes, threshold_note=svc.threshold_note()),
            html.Main(className="main", children=[
                imported.chooser(svc),
                run.layout(),
                html.Div(id=Ids.FIRST_USE, className="first-use", children=run.first_use_banner(baseline)),
                preview.layout(drawn=None if case is None else preview.update_preview(svc, params, baseline,
                                                                                      first=True)),
                html.Div(id=Ids.EXPORT_MESSAGE, className="export-message", role="status"),
                tabs,
            ]),
        ]),
    ])
