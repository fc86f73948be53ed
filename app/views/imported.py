"""The set to view and the Imported tab: other tools' runs (``tlac runs import``) shown read-only.

The chooser above the tabs lists tlac's simulated case set and every imported set of the store
(grouped by import label, format and turbine), each imported one under its one name
``imported: <label>, <format>, <file>``, which also heads every figure title and names every
download. Choosing an imported set opens the Imported tab (time series of the chosen channels,
segment statistics, exceedance, DELs, energy), disables Run (imported runs are never run,
simulated or replayed) and puts a line atop every other tab saying that it does not apply to the
imported set and shows the simulated one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import pandas as pd
from dash import ALL, Input, Output, State, ctx, dcc, html, no_update
from dash.exceptions import PreventUpdate

from app import ids
from app.exports import data_csv, figure_html, figure_image
from app.figures.common import FigureData, empty_figure, graph_config
from app.figures.imported import (
    dels_figure,
    imported_energy_figure,
    imported_exceedance_figure,
    imported_export_name,
    segments_figure,
    series_figure,
)
from app.ids import FIRST_TAB, Ids
from app.services import SIMULATED, ConfigError, StoreError
from app.services.memo import Memo
from app.views.common import drawn, figure_card, figure_outputs, guarded

__all__ = ["VIEW", "FIGURES", "STATE", "NOT_APPLICABLE", "ImportedState", "set_options", "chooser", "tab_note",
           "layout", "set_notes", "run_controls", "channel_controls", "figures", "built", "update", "export_figure",
           "register", "DEFAULT_CHANNELS", "MAX_CHANNELS"]

VIEW = "imported"
#: the Imported tab's figures, in page order
FIGURES = ("imported-timeseries", "imported-segments", "imported-exceedance", "imported-dels", "imported-energy")
#: tab -> why it does not apply to an imported set
NOT_APPLICABLE = {
    "estimation": "it compares the wind estimator with the actual rotor-average wind, which only tlac's own "
                  "simulations record",
    "separation": "it needs the actual and estimated wind statistics of tlac's own NTM and ETM runs",
    "closed-loop": "it needs closed-loop TLAC runs, and imported runs are read-only (no Run, no replay)",
    "exceedance": "it compares the baseline with TLAC; the imported set's exceedance is in the Imported tab",
    "energy": "it is TLAC's energy loss against the baseline; the imported set's energy per run is in the "
              "Imported tab",
    "history": "it lists tlac's own closed-loop parameter sets",
}
#: mapped tlac channels shown first when a run has them
DEFAULT_CHANNELS = ("blade_root_moop_1", "tower_base_fa", "rotor_speed", "pitch", "power_electrical",
                    "hub_wind_speed")
MAX_CHANNELS = 8
_CHOOSE = "choose an imported set in 'Set to view'"
#: built figures per (services, figure, state, the set's runs): stored runs never change under a key
_BUILT = Memo(64)


@dataclasses.dataclass(frozen=True)
class ImportedState:
    set_id: str | None
    run: int = 0
    channels: tuple[str, ...] = ()


#: the controls this tab's figures are built from, in the order :func:`built` takes them
STATE = (State(Ids.DATA_SET, "value"), State(Ids.IMP_RUN, "value"), State(Ids.IMP_CHANNELS, "value"))


def _state(set_id, run, channels) -> ImportedState:
    sid = set_id if isinstance(set_id, str) and set_id != SIMULATED else None
    r = run if isinstance(run, int) and not isinstance(run, bool) and run >= 0 else 0
    chans = tuple(c for c in (channels or ()) if isinstance(c, str))[:MAX_CHANNELS]
    return ImportedState(sid, r, chans)


# ----------------------------------------------------------------------------- layout
def set_options(svc) -> list[dict]:
    """The chooser's options: the simulated case set, then each imported set by its name."""
    out = [{"label": f"simulated: {svc.case_set_description()}", "value": SIMULATED}]
    try:
        out += [{"label": s.title, "value": s.set_id} for s in svc.imported_sets()]
    except StoreError:  # an unreadable store still shows the simulated set (its own views say why)
        pass
    return out


def chooser(svc) -> html.Div:
    return html.Div(className="set-chooser", children=[
        html.Label("Set to view", htmlFor=Ids.DATA_SET, className="param-name"),
        dcc.Dropdown(id=Ids.DATA_SET, options=set_options(svc), value=SIMULATED, clearable=False,
                     searchable=False, className="set-dropdown"),
        html.Div(id=Ids.DATA_SET_NOTE, className="param-help", role="status"),
    ])


def tab_note(tab: str) -> html.P:
    """The line atop tab ``tab`` (empty while the simulated set is chosen)."""
    return html.P(id=ids.set_note(tab), className="set-note", role="status")


def layout(svc) -> html.Div:
    return html.Div(className="view", children=[
        html.Div(className="view-controls", children=[
            html.Label("run", htmlFor=Ids.IMP_RUN),
            dcc.Dropdown(id=Ids.IMP_RUN, options=[], value=0, clearable=False, className="case-picker"),
            html.Label(f"channels (at most {MAX_CHANNELS})", htmlFor=Ids.IMP_CHANNELS),
            dcc.Dropdown(id=Ids.IMP_CHANNELS, options=[], value=[], multi=True, className="channel-picker")]),
        figure_card("imported-timeseries", "Time series of the imported run"),
        figure_card("imported-segments", "Segment statistics"),
        figure_card("imported-exceedance", "Extreme-load exceedance of the segment maxima"),
        figure_card("imported-dels", "Damage-equivalent loads"),
        figure_card("imported-energy", "Energy per run"),
    ])


# ----------------------------------------------------------------------------- callback bodies
def set_notes(svc, set_id, tabs: Sequence[str]) -> list:
    """[chooser note, tab to open (or no update), then a note per tab of ``tabs``]. (Run's
    enabled state is the run bar's: app.views.run.run_bar keeps it off for an imported set.)"""
    st = _state(set_id, 0, ())
    if st.set_id is None:
        return ["Simulated set: every tab applies; Run runs it closed loop.", no_update, *[""] * len(tabs)]
    try:
        s = svc.imported_set(st.set_id)
    except (ConfigError, StoreError) as err:
        return [html.Span(f"Cannot open this set: {err}", className="error"), no_update, *[""] * len(tabs)]
    if s.known_turbine:
        turbine = f"turbine {s.turbine} is one tlac models, but the replay of imported runs is not in the dashboard"
    elif s.turbine:
        turbine = f"turbine {s.turbine} is not one tlac models, so no replay"
    else:
        turbine = "no turbine was given at import, so no replay"
    note = (f"{s.title} ({len(s.keys)} run{'s' if len(s.keys) > 1 else ''}): read-only, shown in the Imported tab. "
            f"Run is off; the preview strip replays the simulated set ({turbine}).")
    notes = [f"Not for {s.title}: {NOT_APPLICABLE[t]}. This tab shows the simulated set." if t in NOT_APPLICABLE
             else "" for t in tabs]
    return [note, VIEW, *notes]


def run_controls(svc, set_id) -> list:
    """[run picker options, its value] of the chosen set (one run per imported file)."""
    st = _state(set_id, 0, ())
    if st.set_id is None:
        return [[], 0]
    try:
        s = svc.imported_set(st.set_id)
    except (ConfigError, StoreError):
        return [[], 0]
    return [[{"label": f, "value": i} for i, f in enumerate(s.files)], 0]


def channel_controls(svc, set_id, run, current) -> list:
    """[channel picker options, its value] of the chosen run: the file's own channels under
    their names and units, then the mapped tlac channels ('tlac: ...'); the current choice is kept
    where the run has it, else the mapped defaults (or the file's first three channels)."""
    st = _state(set_id, run, current)
    if st.set_id is None:
        return [[], []]
    try:
        table = svc.imported_channels(st.set_id, st.run)
    except (ConfigError, StoreError):
        return [[], []]
    options = [{"label": ("tlac: " if c["mapped"] else "") + (f"{c['name']} [{c['unit']}]" if c["unit"] else c["name"]),
                "value": c["array"]} for c in table]
    present = {o["value"] for o in options}
    keep = [c for c in st.channels if c in present]
    if not keep:
        keep = [c for c in DEFAULT_CHANNELS if c in present][:4] or [o["value"] for o in options[:3]]
    return [options, keep]


def _placeholder(message: str, caption: str) -> FigureData:
    return FigureData(empty_figure(message), pd.DataFrame(), caption)


def figures(svc, st: ImportedState) -> dict:
    """figure name -> thunk building its FigureData for the chosen imported set (looked up in the
    store once, by the first thunk that runs)."""
    if st.set_id is None:
        def choose():
            return _placeholder(_CHOOSE, "This tab shows runs imported with `tlac runs import`: choose one in 'Set "
                                         "to view' above. The simulated set is in the other tabs.")
        return {n: choose for n in FIGURES}
    found: list = []

    def the_set():
        if not found:
            found.append(svc.imported_set(st.set_id))
        return found[0]

    def series():
        s = the_set()
        if not 0 <= st.run < len(s.keys):
            raise ConfigError("run", st.run, f"a run index in 0..{len(s.keys) - 1}")
        if not st.channels:
            return _placeholder("choose channels", f"{s.title}: choose one or more channels above.")
        time, chans = svc.imported_series(the_set(), st.run, st.channels)
        fd = series_figure(s.title, s.files[st.run], time, chans)
        return fd._replace(caption=f"{s.title}, run {s.files[st.run]}: the stored channels as imported (the file's "
                                   "own in its units, the channel map's tlac channels in SI, shown in MN m, deg, "
                                   "rpm, MW).")

    def segments():
        a, s = svc.imported_analysis(the_set()), the_set()
        length = svc.imported_segment_length(the_set())
        fd = segments_figure(s.title, a.segments, length, s.files)
        if fd.data.shape[1] <= 4:  # run, segment, t_start, t_end: nothing mapped to summarise
            return _placeholder("no mapped load or power channel", f"Not for {s.title}: the segment statistics need "
                                "mapped loads or electrical power (import with --channel-map); the time series "
                                "above shows the file's own channels.")
        return fd._replace(caption=f"{s.title}: per {length:g} s segment, the maxima and minima of the mapped loads "
                                   "and the energy (columns only for the channels the channel map gave).")

    def exceedance():
        a, s = svc.imported_analysis(the_set()), the_set()
        if not a.curves:
            return _placeholder("no mapped extreme-load channel", f"Not for {s.title}: the exceedance needs a "
                                "mapped tower-bottom fore-aft, blade-root flap or shaft moment (import with "
                                "--channel-map).")
        fd = imported_exceedance_figure(s.title, a.curves, "per segment")
        band = "with the run-bootstrap band" if len(s.keys) > 1 else "(one run: no bootstrap band)"
        return fd._replace(caption=f"{s.title}: the segment maxima with their fitted extreme-value law {band}.")

    def dels():
        a, s = svc.imported_analysis(the_set()), the_set()
        if not any(c in a.dels.columns for c in ("tower_fa", "blade_flap", "shaft")):
            return _placeholder("no mapped fatigue channel", f"Not for {s.title}: the DELs need a mapped tower-bottom "
                                "fore-aft moment, blade-root flap moments or shaft moments with azimuth (import with "
                                "--channel-map).")
        fd = dels_figure(s.title, a.dels, s.files)
        return fd._replace(caption=f"{s.title}: 1 Hz damage-equivalent loads of each run (rainflow, whole run).")

    def energy():
        a, s = svc.imported_analysis(the_set()), the_set()
        if a.energy is None:
            return _placeholder("no mapped electrical power", f"Not for {s.title}: the energy needs a mapped "
                                "electrical power (import with --channel-map).")
        fd = imported_energy_figure(s.title, a.energy, s.files)
        return fd._replace(caption=f"{s.title}: the energy of each run (trapezoid of the electrical power).")

    return {"imported-timeseries": series, "imported-segments": segments, "imported-exceedance": exceedance,
            "imported-dels": dels, "imported-energy": energy}


def _title(svc, st: ImportedState) -> str:
    try:
        return svc.imported_set(st.set_id).title if st.set_id else "imported"
    except (ConfigError, StoreError):
        return "imported"


def _config(title: str, name: str) -> dict:
    return graph_config(imported_export_name(name, title, "png").rsplit(".", 1)[0])


def _memoised(svc, st: ImportedState, thunks: Mapping) -> dict:
    """``thunks`` memoised per (services, figure, state, the set's runs); as they are when the set
    cannot be read (their builds then say why). A build that raises is not kept."""
    try:
        keys = svc.imported_set(st.set_id).keys if st.set_id else ()
    except (ConfigError, StoreError):
        return dict(thunks)
    return {n: lambda n=n, thunk=thunk: _BUILT.get((id(svc), n, st, keys), thunk) for n, thunk in thunks.items()}


def built(svc, name: str, set_id, run, channels) -> FigureData:
    """Figure ``name`` of this tab for the chosen set, run and channels, in full (every sample, as
    exported)."""
    st = _state(set_id, run, channels)
    return guarded(_memoised(svc, st, figures(svc, st))[name])


def update(svc, active, set_id, run, channels) -> list:
    """The Imported tab's outputs (figure, caption, config per figure) when it is the active tab."""
    if active != VIEW:
        raise PreventUpdate
    st = _state(set_id, run, channels)
    thunks, title = _memoised(svc, st, figures(svc, st)), _title(svc, st)
    out: list = []
    for n in FIGURES:
        figure, caption = drawn(n, guarded(thunks[n]))
        out += [figure, caption, _config(title, n)]
    return out


def export_figure(svc, trigger: Mapping | None, clicks, set_id, run, channels, image=figure_image) -> list:
    """[dcc.Download data (or no update), export message] for an export button of this tab."""
    if not isinstance(trigger, Mapping) or trigger.get("figure") not in FIGURES or not clicks:
        raise PreventUpdate
    name, fmt = trigger["figure"], trigger.get("fmt")
    if fmt not in ids.EXPORT_FORMATS:
        raise PreventUpdate
    fd, title = built(svc, name, set_id, run, channels), _title(svc, _state(set_id, run, channels))
    filename = imported_export_name(name, title, fmt)
    if fmt == "csv":
        return [dcc.send_string(data_csv(fd.data), filename, type="text/csv"), f"Saved {filename}."]
    if fmt == "html":
        return [dcc.send_string(figure_html(fd.figure, _config(title, name)), filename, type="text/html"),
                f"Saved {filename}."]
    data = image(fd.figure, fmt)
    if data is None:
        return [no_update, f"Server-side {fmt.upper()} export is not available here (kaleido needs Chromium); use the "
                           "camera button of the figure for a PNG, or HTML for a vector copy."]
    return [dcc.send_bytes(data, filename, type="image/png" if fmt == "png" else "image/svg+xml"),
            f"Saved {filename}."]


# ----------------------------------------------------------------------------- wiring
def register(app, actx, tabs: Sequence[str] = tuple(NOT_APPLICABLE)) -> None:
    tabs = tuple(tabs)

    @app.callback(Output(Ids.DATA_SET_NOTE, "children"), Output(Ids.TABS, "value", allow_duplicate=True),
                  [Output(ids.set_note(t), "children") for t in tabs],
                  Input(Ids.DATA_SET, "value"), prevent_initial_call=True)
    def _notes(set_id):
        return set_notes(actx.svc, set_id, tabs)

    @app.callback(Output(Ids.IMP_RUN, "options"), Output(Ids.IMP_RUN, "value"), Input(Ids.DATA_SET, "value"))
    def _runs(set_id):
        return run_controls(actx.svc, set_id)

    @app.callback(Output(Ids.IMP_CHANNELS, "options"), Output(Ids.IMP_CHANNELS, "value"),
                  Input(Ids.DATA_SET, "value"), Input(Ids.IMP_RUN, "value"), State(Ids.IMP_CHANNELS, "value"))
    def _channels(set_id, run, current):
        return channel_controls(actx.svc, set_id, run, current)

    @app.callback(*figure_outputs(FIGURES), Input(Ids.TABS, "value"), Input(Ids.DATA_SET, "value"),
                  Input(Ids.IMP_RUN, "value"), Input(Ids.IMP_CHANNELS, "value"),
                  prevent_initial_call=VIEW != FIRST_TAB)
    def _update(active, set_id, run, channels):
        return update(actx.svc, active, set_id, run, channels)

    @app.callback(Output(Ids.DOWNLOAD, "data", allow_duplicate=True),
                  Output(Ids.EXPORT_MESSAGE, "children", allow_duplicate=True),
                  Input({"type": ids.EXPORT, "figure": ALL, "fmt": ALL}, "n_clicks"),
                  *STATE, prevent_initial_call=True)
    def _export(_clicks, set_id, run, channels):
        clicked = ctx.triggered[0]["value"] if ctx.triggered else None
        return export_figure(actx.svc, ctx.triggered_id, clicked, set_id, run, channels)
