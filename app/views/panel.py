"""The control panel: one control per TlacParams field (unit, range and help from its metadata),
validation with the ConfigError text next to the offending control, TOML download and upload.

Only a valid parameter set reaches the page's ``params`` store (written by the preview callback
with the same check); an invalid value leaves the last valid set in place (nothing is previewed
or run with it) and says why under the control.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from dash import ALL, Input, Output, State, ctx, dcc, html, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.ids import Ids
from app.services import (
    DEFAULT_THRESHOLD_MODE,
    THRESHOLD_MODES,
    BaselineMissing,
    ConfigError,
    ParamCheck,
    check_params,
    decode_upload,
    default_values,
    param_fields,
    params_digest,
    params_from_toml,
    params_toml,
    preset_name,
    preset_names,
    preset_values,
    values_of,
)

__all__ = ["layout", "register", "panel_values", "panel_check", "params_store", "validate_panel", "load_panel",
           "download_toml", "toggle_fields", "preset_note", "LABELS", "GROUPS"]

#: field -> label shown to the engineer (the paper's symbols)
LABELS = {
    "quantile": "q (threshold quantile)", "population": "threshold population", "statistics": "statistics used",
    "p_lim": "p_lim", "ub_mode": "δ_UB mode", "ub_factor": "δ_UB factor", "ub_mean": "δ_UB of the mean",
    "ub_std": "δ_UB of the std", "t_bs": "T_BS (short buffer)", "t_bl": "T_BL (long buffer)",
    "cutoff": "filter cut-off", "u_lb": "U_LB", "u_ub": "U_UB", "strategy": "down-regulation",
    "rate_limit": "P_sp rate limit", "long_buffer": "long-buffer mode", "long_hysteresis": "long-mode hysteresis",
    "long_pitch_gain": "long-mode pitch gain",
}
GROUPS = (
    ("Thresholds", ("quantile", "population", "statistics")),
    ("Derating law", ("p_lim", "ub_mode", "ub_factor", "ub_mean", "ub_std", "rate_limit", "strategy")),
    ("Filter and buffers", ("cutoff", "t_bs", "t_bl")),
    ("Active wind-speed band", ("u_lb", "u_ub")),
    ("Long buffer", ("long_buffer", "long_hysteresis", "long_pitch_gain")),
)
_ON = "on"


def _control(f, value):
    pid = ids.param(f.name)
    if f.name == "quantile":
        return html.Div(className="slider-with-readout", children=[
            dcc.Slider(id=pid, min=f.lo, max=f.hi, step=0.001, value=value, updatemode="mouseup",
                       marks={v: f"{v:g}" for v in (0.5, 0.7, 0.9, 0.999)},
                       tooltip={"placement": "bottom", "always_visible": False}, className="param-slider"),
            html.Output(quantile_readout(value), id=Ids.Q_READOUT, className="slider-readout",
                        **{"aria-live": "polite"})])
    if f.kind == "choice":
        return dcc.RadioItems(id=pid, options=[{"label": str(c), "value": c} for c in f.choices], value=value,
                              inline=True, className="param-radio")
    if f.kind == "bool":
        return dcc.Checklist(id=pid, options=[{"label": "enabled", "value": _ON}],
                             value=[_ON] if value else [], inline=True, className="param-check")
    box = dcc.Input(id=pid, type="number", value=value, step="any", debounce=True, className="param-input",
                    placeholder="auto" if f.optional else None, inputMode="decimal")
    if f.name == "cutoff":
        return html.Div(className="cutoff-control", children=[
            dcc.RadioItems(id=Ids.CUTOFF_MODE, value="auto" if value is None else "value", inline=True,
                           options=[{"label": "auto (coherence 0.5)", "value": "auto"},
                                    {"label": "value", "value": "value"}], className="param-radio"), box])
    return box


def quantile_readout(value) -> str:
    """The q slider's value as a number beside it."""
    return f"q = {value:.3f}" if isinstance(value, int | float) else "q = –"


def _row(f, value) -> html.Div:
    unit = html.Span(f" [{f.unit}]", className="unit") if f.unit else None
    rng = f" Range {f.range_text}." if f.kind == "float" else ""
    return html.Div(className=f"param param-{f.kind}", id=f"row-{f.name}", children=[
        html.Label([html.Span(LABELS.get(f.name, f.name), className="param-name"), unit], className="param-label",
                   id=f"label-{f.name}"),  # assets/a11y.js names the row's controls by it
        _control(f, value),
        html.Div(f"{f.help[:1].upper()}{f.help[1:]}.{rng}", className="param-help"),
        html.Div(id=ids.param_error(f.name), className="param-error", role="alert"),
    ])


#: the threshold modes as the panel labels them
MODE_LABELS = {"held-out": "held out (threshold set's own seeds)",
               "in-sample": "in-sample (the evaluated runs; optimistic)"}


def threshold_mode_control(mode: str = DEFAULT_THRESHOLD_MODE, note: str = "") -> html.Div:
    """Where the thresholds are fitted (not a TLAC parameter: it chooses the baseline runs)."""
    return html.Div(className="param param-choice", id="row-threshold-mode", children=[
        html.Label(html.Span("thresholds fitted on", className="param-name"), className="param-label",
                   htmlFor=Ids.THRESHOLD_MODE),
        dcc.RadioItems(id=Ids.THRESHOLD_MODE, value=mode, className="param-radio",
                       options=[{"label": MODE_LABELS[m], "value": m} for m in THRESHOLD_MODES]),
        html.Div(note, id=Ids.THRESHOLD_NOTE, className="param-help threshold-note", role="status"),
    ])


def layout(values: Mapping | None = None, upload_max_bytes: int = 64 * 1024, threshold_note: str = "") -> html.Aside:
    values = dict(default_values() if values is None else values)
    fields = {f.name: f for f in param_fields()}
    groups = [html.Fieldset([html.Legend(title)] + [_row(fields[n], values.get(n)) for n in names]
                            + ([threshold_mode_control(note=threshold_note)] if title == "Thresholds" else []),
                            className="param-group") for title, names in GROUPS]
    presets = html.Fieldset(className="param-group presets", children=[
        html.Legend("Presets"),
        html.Div(className="preset-buttons", role="group", children=[
            html.Button(name, id=ids.preset(name), n_clicks=0, className="secondary",
                        title=f"load the '{name}' parameter set into the panel") for name in preset_names()]),
        html.Div(id=Ids.PRESET_MATCH, className="param-help", role="status"),
    ])
    return html.Aside(id=Ids.PANEL, className="panel", children=[
        html.H2("TLAC parameters"),
        presets,
        *groups,
        html.Div(id=Ids.PANEL_MESSAGE, className="panel-message", role="status"),
        html.Div(id=Ids.URL_MESSAGE, className="url-message", role="alert"),  # app.views.url_state
        html.Div(className="panel-actions", children=[
            html.Button("Reset to defaults", id=Ids.RESET, n_clicks=0, className="secondary"),
            html.Button("Download TOML", id=Ids.TOML_BUTTON, n_clicks=0, className="secondary",
                        title="the parameter set as a file for tlac simulate --controller tlac --params"),
            dcc.Upload(id=Ids.UPLOAD, children=html.Button("Upload TOML", className="secondary", type="button"),
                       accept=".toml,text/plain,application/toml", multiple=False, className="upload",
                       # the server checks the size and says so (the browser would drop a file silently)
                       max_size=8 * upload_max_bytes),
        ]),
        html.Div(id=Ids.UPLOAD_MESSAGE, className="upload-message", role="status"),
        dcc.Download(id=Ids.TOML_DOWNLOAD),
    ])


# ----------------------------------------------------------------------------- callback bodies
def panel_values(values: Sequence, id_list: Sequence[Mapping], cutoff_mode: str | None) -> dict:
    """The panel's raw values by field name (checkboxes as bool, the automatic cut-off as None)."""
    out = {}
    for v, i in zip(values, id_list, strict=True):
        name = i["name"]
        if name == "long_buffer":
            v = _ON in (v or [])
        out[name] = v
    if cutoff_mode != "value":
        out["cutoff"] = None
    return out


def panel_check(values: Sequence, id_list: Sequence[Mapping], cutoff_mode: str | None) -> ParamCheck:
    """The panel's values checked by tlac_core (a chosen but empty cut-off is an error too)."""
    raw = panel_values(values, id_list, cutoff_mode)
    if cutoff_mode == "value" and raw.get("cutoff") is None:
        return ParamCheck(None, {"cutoff": "cutoff: empty; allowed: a number in Hz, or choose auto"})
    return check_params(raw)


def params_store(params, thresholds: str | None = None) -> dict:
    """The ``params`` store's content for a valid parameter set and threshold mode."""
    mode = thresholds if thresholds in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE
    return {"values": values_of(params), "digest": params_digest(params), "thresholds": mode}


def validate_panel(values: Sequence, id_list: Sequence[Mapping], cutoff_mode: str | None) -> list:
    """[an error text per control, the panel message]. (The preview callback writes the params
    store with the same check, so an invalid value never gets past the panel.)"""
    check = panel_check(values, id_list, cutoff_mode)
    messages = [check.errors.get(i["name"], "") for i in id_list]
    if not check.ok:
        n = len(check.errors)
        names = ", ".join(LABELS.get(k, k) for k in check.errors)
        return [messages, f"{n} invalid value{'s' if n > 1 else ''} ({names}): the preview, the views and Run keep "
                          "the last valid parameter set."]
    return [messages, ""]


def _values_for(id_list: Sequence[Mapping], values: Mapping) -> tuple[list, str]:
    out = []
    for i in id_list:
        v = values.get(i["name"])
        out.append(([_ON] if v else []) if i["name"] == "long_buffer" else v)
    return out, ("auto" if values.get("cutoff") is None else "value")


def load_panel(trigger: str | None, contents: str | None, id_list: Sequence[Mapping], max_bytes: int,
               history_params=None, history_name: str | None = None) -> list:
    """[control values, cut-off mode, upload message] after Reset, a preset button, an upload or
    History's load."""
    if isinstance(trigger, Mapping) and trigger.get("type") == ids.PRESET:
        try:
            values = preset_values(trigger.get("name"))
        except ConfigError as err:
            return [[no_update] * len(id_list), no_update, html.Span(str(err), className="error")]
        vals, mode = _values_for(id_list, values)
        return [vals, mode, f"Preset '{trigger['name']}' loaded."]
    if trigger == Ids.RESET:
        vals, mode = _values_for(id_list, default_values())
        return [vals, mode, "Defaults restored."]
    if trigger == Ids.UPLOAD:
        try:
            params = params_from_toml(decode_upload(contents, max_bytes))
        except ConfigError as err:
            return [[no_update] * len(id_list), no_update, html.Span(upload_error(err), className="error")]
        vals, mode = _values_for(id_list, values_of(params))
        return [vals, mode, "Loaded the uploaded parameter set (its setup name is on the status line)."]
    if trigger == Ids.HIST_LOAD and history_params is not None:
        vals, mode = _values_for(id_list, values_of(history_params))
        name = f" setup {history_name}" if history_name else ""
        return [vals, mode, f"Loaded the parameter set of the History run{name}."]
    raise PreventUpdate


def upload_error(err: ConfigError) -> str:
    """The upload's refusal in the engineer's words (what is wrong, what is accepted)."""
    if err.field == "file":
        return f"Upload rejected: the file is {err.value}; accepted: {err.allowed}."
    return f"Upload rejected: {err.field} is {err.value!r} in the file; allowed: {err.allowed}."


def download_toml(values: Sequence, id_list: Sequence[Mapping], cutoff_mode: str | None, name_of=None,
                  thresholds: str | None = None) -> list:
    """[the TOML download (or no update), the panel message]; ``name_of(params, thresholds)``
    gives the set's one name (the setup digest; default: the parameter digest)."""
    check = panel_check(values, id_list, cutoff_mode)
    if not check.ok:
        return [no_update, "Not downloaded: fix the invalid values first."]
    mode = thresholds if thresholds in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE
    try:
        label = name_of(check.params, mode) if name_of else params_digest(check.params)
    except ConfigError:
        label = params_digest(check.params)
    name = f"tlac-params-{label}.toml"
    text = params_toml(check.params, label, f"thresholds {mode}") if name_of else params_toml(check.params)
    return [dcc.send_string(text, name, type="application/toml"), ""]


def preset_note(params_data) -> str:
    """Which preset the panel's last valid parameter set is (or that it is a custom set)."""
    values = (params_data or {}).get("values")
    if not values:
        return ""
    check = check_params(values)
    name = preset_name(check.params) if check.ok else None
    return f"Current set: preset '{name}'." if name else "Current set: custom (no preset)."


_DISABLE = ("ub_factor", "ub_mean", "ub_std", "long_hysteresis", "long_pitch_gain", "cutoff")


def toggle_fields(ub_mode: str | None, long_buffer, cutoff_mode: str | None) -> list[bool]:
    """disabled flags of :data:`_DISABLE`: only the controls that matter in the chosen modes."""
    absolute = ub_mode == "absolute"
    long_on = _ON in (long_buffer or [])
    return [absolute, not absolute, not absolute, not long_on, not long_on, cutoff_mode != "value"]


# ----------------------------------------------------------------------------- wiring
def register(app, actx) -> None:
    all_values = Input({"type": ids.PARAM, "name": ALL}, "value")
    all_ids = State({"type": ids.PARAM, "name": ALL}, "id")

    @app.callback(Output({"type": ids.PARAM_ERROR, "name": ALL}, "children"), Output(Ids.PANEL_MESSAGE, "children"),
                  Output(Ids.INVALID_SUMMARY, "children"),
                  all_values, Input(Ids.CUTOFF_MODE, "value"), all_ids, prevent_initial_call=True)
    def _validate(values, cutoff_mode, id_list):
        messages, note = validate_panel(values, id_list, cutoff_mode)
        return [messages, note, note]  # the summary is repeated next to Run, where it is seen

    @app.callback(Output({"type": ids.PARAM, "name": ALL}, "value"), Output(Ids.CUTOFF_MODE, "value"),
                  Output(Ids.UPLOAD_MESSAGE, "children"), Output(Ids.THRESHOLD_MODE, "value"),
                  Input(Ids.RESET, "n_clicks"), Input(Ids.UPLOAD, "contents"), Input(Ids.HIST_LOAD, "n_clicks"),
                  Input({"type": ids.PRESET, "name": ALL}, "n_clicks"),
                  all_ids, State(Ids.HIST_A, "value"), prevent_initial_call=True)
    def _load(_reset, contents, _hist, _presets, id_list, hist_a):
        trigger = ctx.triggered_id
        hist = actx.svc.params_of_setup(hist_a) if trigger == Ids.HIST_LOAD and hist_a else None
        out = load_panel(trigger, contents, id_list, actx.settings.upload_max_bytes, hist, hist_a)
        mode = actx.svc.mode_of_setup(hist_a, hist) if hist is not None else None
        return [*out, mode or no_update]

    @app.callback(Output(Ids.PRESET_MATCH, "children"), Input(Ids.PARAMS, "data"))
    def _preset_match(params_data):
        return preset_note(params_data)

    @app.callback(Output(Ids.Q_READOUT, "children"), Input(ids.param("quantile"), "value"), prevent_initial_call=True)
    def _q_readout(value):
        return quantile_readout(value)

    @app.callback(Output(Ids.THRESHOLD_NOTE, "children"), Input(Ids.THRESHOLD_MODE, "value"))
    def _threshold_note(mode):
        return actx.svc.threshold_note(mode if mode in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE)

    @app.callback(Output(Ids.TOML_DOWNLOAD, "data"), Output(Ids.PANEL_MESSAGE, "children", allow_duplicate=True),
                  Input(Ids.TOML_BUTTON, "n_clicks"), State({"type": ids.PARAM, "name": ALL}, "value"), all_ids,
                  State(Ids.CUTOFF_MODE, "value"), State(Ids.THRESHOLD_MODE, "value"), prevent_initial_call=True)
    def _download(_n, values, id_list, cutoff_mode, thresholds):
        def name_of(params, mode):
            try:
                return actx.svc.setup_digest(params, mode)
            except BaselineMissing:
                return params_digest(params)
        return download_toml(values, id_list, cutoff_mode, name_of, thresholds)

    @app.callback([Output(ids.param(n), "disabled") for n in _DISABLE],
                  Input(ids.param("ub_mode"), "value"), Input(ids.param("long_buffer"), "value"),
                  Input(Ids.CUTOFF_MODE, "value"))
    def _toggle(ub_mode, long_buffer, cutoff_mode):
        return toggle_fields(ub_mode, long_buffer, cutoff_mode)
