"""The panel's values in the page URL (app.services.url_state): read when the page opens (a
shared link, a reload, back/forward) and written whenever the last valid parameter set or the
threshold mode changes.

Two Location components: ``url-in`` is only read and ``url-out`` only written, so the callback
graph has no cycle (writing url-out moves url-in too; :func:`restore` then finds the panel
already equal and changes nothing). Nothing is written before the page has read its URL, or the
default set would overwrite the link being opened.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from dash import ALL, Input, Output, State, dcc, html, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.ids import Ids
from app.services import DEFAULT_THRESHOLD_MODE, THRESHOLD_MODES
from app.services.url_state import decode_state, encode_state
from app.views.panel import panel_values

__all__ = ["layout", "restore", "url_of", "register"]

_ON = "on"  # the long-buffer checkbox's value (app.views.panel)


def layout() -> list:
    return [dcc.Location(id=Ids.URL_IN, refresh=False), dcc.Location(id=Ids.URL_OUT, refresh=False),
            dcc.Store(id=Ids.URL_RESTORED, data=False)]


def _control_values(id_list: Sequence[Mapping], values: Mapping) -> list:
    return [([_ON] if values.get(i["name"]) else []) if i["name"] == "long_buffer" else values.get(i["name"])
            for i in id_list]


def restore(search: str | None, id_list: Sequence[Mapping], current: Sequence, cutoff_mode: str | None,
            mode: str | None) -> list:
    """[control values, cut-off mode, threshold mode, message, restored flag] for the URL's query
    string ``search`` (no update where the panel already holds what the link asks)."""
    if search is None:
        raise PreventUpdate  # the Location has not read the address yet
    state = decode_state(search)
    msg = ""
    if state.errors:
        msg = html.Span(["From the link: " + "; ".join(state.errors) + ". Refused values were replaced by "
                         "their defaults."], className="error")
    if not state.given:
        return [[no_update] * len(id_list), no_update, no_update, msg, True]
    now = panel_values(current, id_list, cutoff_mode)
    same = all(now.get(k) == v or (isinstance(v, float) and now.get(k) is not None and not isinstance(now.get(k), str)
                                   and float(now.get(k)) == v) for k, v in state.values.items())
    vals = [no_update] * len(id_list) if same else _control_values(id_list, state.values)
    cut = "auto" if state.values.get("cutoff") is None else "value"
    return [vals, no_update if same and cut == cutoff_mode else cut,
            no_update if state.mode == mode else state.mode, msg, True]


def url_of(params_data: Mapping | None, mode: str | None, restored: bool) -> str:
    """The query string for the page's last valid set (nothing before the URL was read)."""
    if not restored or not (params_data or {}).get("values"):
        raise PreventUpdate
    return encode_state(params_data["values"], mode if mode in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE)


def register(app, actx) -> None:
    @app.callback(Output({"type": ids.PARAM, "name": ALL}, "value", allow_duplicate=True),
                  Output(Ids.CUTOFF_MODE, "value", allow_duplicate=True),
                  Output(Ids.THRESHOLD_MODE, "value", allow_duplicate=True),
                  Output(Ids.URL_MESSAGE, "children"), Output(Ids.URL_RESTORED, "data"),
                  Input(Ids.URL_IN, "search"), State({"type": ids.PARAM, "name": ALL}, "id"),
                  State({"type": ids.PARAM, "name": ALL}, "value"), State(Ids.CUTOFF_MODE, "value"),
                  State(Ids.THRESHOLD_MODE, "value"), prevent_initial_call="initial_duplicate")
    def _restore(search, id_list, current, cutoff_mode, mode):
        return restore(search, id_list, current, cutoff_mode, mode)

    @app.callback(Output(Ids.URL_OUT, "search"), Input(Ids.PARAMS, "data"), Input(Ids.THRESHOLD_MODE, "value"),
                  Input(Ids.URL_RESTORED, "data"), prevent_initial_call=True)
    def _write(params_data, mode, restored):
        return url_of(params_data, mode, restored)
