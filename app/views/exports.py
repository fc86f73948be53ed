"""Downloads of every figure: PNG and SVG rendered server-side (kaleido, in this server process,
never in a background job), a standalone HTML file, and the data behind the figure as CSV. All
generated in memory and sent through dcc.Download; file names from export_name with the
parameter set's digest. The modebar's camera button exports a PNG client-side as well."""

from __future__ import annotations

from collections.abc import Mapping

from dash import ALL, Input, Output, State, ctx, dcc, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.exports import data_csv, figure_html, figure_image
from app.figures.common import export_name
from app.ids import Ids
from app.views import figure_builders
from app.views.common import guarded, make_state, memoised, modebar_config, set_name

__all__ = ["export_figure", "register", "FIGURE_VIEW", "MIME"]

#: figure -> the view (figure builder module) that builds it
FIGURE_VIEW = {"replay-summary": "preview"} | {f: v for v, figs in ids.VIEWS.items() for f in figs}
MIME = {"png": "image/png", "svg": "image/svg+xml", "html": "text/html", "csv": "text/csv"}


def export_figure(svc, trigger: Mapping | None, clicks, params_data, est_case=None, cl_case=None, probabilities=None,
                  hist_a=None, hist_b=None, image=figure_image, compare=()) -> list:
    """[dcc.Download data (or no update), export message] for the export button ``trigger``;
    ``compare``: the Compare tab's (A, B, case, channel)."""
    if not isinstance(trigger, Mapping) or trigger.get("figure") not in FIGURE_VIEW or not clicks:
        raise PreventUpdate
    name, fmt = trigger["figure"], trigger.get("fmt")
    if fmt not in MIME:
        raise PreventUpdate
    state = make_state(params_data, est_case, cl_case, probabilities, hist_a, hist_b, *compare)
    fd = guarded(memoised(svc, state, figure_builders()[FIGURE_VIEW[name]](svc, state))[name])
    label = set_name(svc, state)
    filename = export_name(name, label, fmt)
    if fmt == "csv":
        return [dcc.send_string(data_csv(fd.data), filename, type=MIME[fmt]), f"Saved {filename}."]
    if fmt == "html":
        return [dcc.send_string(figure_html(fd.figure, modebar_config(name, label)), filename, type=MIME[fmt]),
                f"Saved {filename}."]
    data = image(fd.figure, fmt)
    if data is None:
        return [no_update, f"Server-side {fmt.upper()} export is not available here (kaleido needs Chromium); use the "
                           "camera button of the figure for a PNG, or HTML for a vector copy."]
    return [dcc.send_bytes(data, filename, type=MIME[fmt]), f"Saved {filename}."]


def register(app, actx) -> None:
    @app.callback(Output(Ids.DOWNLOAD, "data"), Output(Ids.EXPORT_MESSAGE, "children"),
                  Input({"type": ids.EXPORT, "figure": ALL, "fmt": ALL}, "n_clicks"),
                  State(Ids.PARAMS, "data"), State(Ids.EST_CASE, "value"), State(Ids.CL_CASE, "value"),
                  State(Ids.EXC_PROBS, "value"), State(Ids.HIST_A, "value"), State(Ids.HIST_B, "value"),
                  State(Ids.CMP_A, "value"), State(Ids.CMP_B, "value"), State(Ids.CMP_CASE, "value"),
                  State(Ids.CMP_CHANNEL, "value"), prevent_initial_call=True)
    def _export(_clicks, params_data, est_case, cl_case, probabilities, hist_a, hist_b, *compare):
        clicked = ctx.triggered[0]["value"] if ctx.triggered else None
        return export_figure(actx.svc, ctx.triggered_id, clicked, params_data, est_case, cl_case, probabilities,
                             hist_a, hist_b, compare=compare)
