"""Downloads of every figure: PNG and SVG rendered server-side (kaleido, in this server process,
never in a background job), a standalone HTML file, and the data behind the figure as CSV. All
generated in memory and sent through dcc.Download; file names from export_name with the
parameter set's digest. The modebar's camera button exports a PNG client-side as well.

What is seen is what is exported: a click goes through a clientside callback that reads the
figure's on-screen axis ranges (app.export_view) into the export request, and PNG, SVG and HTML
are drawn with them; CSV holds all the data and says so in the file when the view was zoomed."""

from __future__ import annotations

from collections.abc import Mapping

from dash import ALL, Input, Output, dcc, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.export_view import READ_VIEW_JS, apply_view, csv_note, describe_view
from app.exports import data_csv, figure_html, figure_image
from app.figures.common import export_name
from app.ids import Ids
from app.views.built import FIGURE_VIEW, PAGE_STATE, built_figure
from app.views.common import make_state, modebar_config, set_name

__all__ = ["export_figure", "export_request", "register", "MIME"]

MIME = {"png": "image/png", "svg": "image/svg+xml", "html": "text/html", "csv": "text/csv"}


def export_figure(svc, trigger: Mapping | None, clicks, params_data, est_case=None, cl_case=None, probabilities=None,
                  hist_a=None, hist_b=None, image=figure_image, view=None, compare=()) -> list:
    """[dcc.Download data (or no update), export message] for the export button ``trigger``;
    ``view`` the figure's on-screen axis ranges (app.export_view); ``compare``: the Compare
    tab's (A, B, case, channel)."""
    if not isinstance(trigger, Mapping) or trigger.get("figure") not in FIGURE_VIEW or not clicks:
        raise PreventUpdate
    name, fmt = trigger["figure"], trigger.get("fmt")
    if fmt not in MIME:
        raise PreventUpdate
    state = make_state(params_data, est_case, cl_case, probabilities, hist_a, hist_b, *compare)
    fd = built_figure(svc, name, state)
    label = set_name(svc, state)
    filename = export_name(name, label, fmt)
    zoom = describe_view(view)
    if fmt == "csv":
        note = " (all data; the zoom applies to PNG, SVG and HTML)" if zoom else ""
        return [dcc.send_string(csv_note(view) + data_csv(fd.data), filename, type=MIME[fmt]),
                f"Saved {filename}{note}."]
    figure = apply_view(fd.figure, view)
    seen = f" (as on screen: {zoom})" if zoom else ""
    if fmt == "html":
        return [dcc.send_string(figure_html(figure, modebar_config(name, label)), filename, type=MIME[fmt]),
                f"Saved {filename}{seen}."]
    data = image(figure, fmt)
    if data is None:
        return [no_update, f"Server-side {fmt.upper()} export is not available here (kaleido needs Chromium); use the "
                           "camera button of the figure for a PNG, or HTML for a vector copy."]
    return [dcc.send_bytes(data, filename, type=MIME[fmt]), f"Saved {filename}{seen}."]


def export_request(actx, request: Mapping | None, params_data, est_case, cl_case, probabilities, hist_a,
                   hist_b, compare=()) -> list:
    """The server side of an export click: ``request`` is what the clientside callback sent
    ({"figure", "fmt", "clicks", "view"})."""
    if not isinstance(request, Mapping):
        raise PreventUpdate
    trigger = {"figure": request.get("figure"), "fmt": request.get("fmt")}
    return export_figure(actx.svc, trigger, request.get("clicks"), params_data, est_case, cl_case, probabilities,
                         hist_a, hist_b, view=request.get("view"), compare=compare)


def register(app, actx) -> None:
    app.clientside_callback(READ_VIEW_JS, Output(Ids.EXPORT_REQUEST, "data"),
                            Input({"type": ids.EXPORT, "figure": ALL, "fmt": ALL}, "n_clicks"),
                            prevent_initial_call=True)

    @app.callback(Output(Ids.DOWNLOAD, "data"), Output(Ids.EXPORT_MESSAGE, "children"),
                  Input(Ids.EXPORT_REQUEST, "data"), *PAGE_STATE, prevent_initial_call=True)
    def _export(request, params_data, est_case, cl_case, probabilities, hist_a, hist_b, *compare):
        return export_request(actx, request, params_data, est_case, cl_case, probabilities, hist_a, hist_b,
                              compare)
