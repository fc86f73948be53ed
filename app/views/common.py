"""What the views share: the page state a figure depends on, the figure card, and the guarded
rendering of FigureData into callback outputs.

A view module defines ``figures(svc, state) -> {figure name: thunk}`` (each thunk builds one
FigureData through services and the figure builders), ``layout(svc)`` and ``register(app,
ctx)``. The display callbacks evaluate every thunk of a view; the export callback only the one
asked for, so a download never rebuilds a whole view.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import pandas as pd
from dash import Output, dcc, html
from dash.exceptions import PreventUpdate
from plotly.io.json import to_json_plotly

from app import ids
from app.figures.common import FigureData, empty_figure, export_name, graph_config
from app.figures.screen import SCREEN_POINTS, on_screen
from app.figures.theme import for_scheme
from app.services import (
    DEFAULT_THRESHOLD_MODE,
    EXCEEDANCE_PROBABILITIES,
    THRESHOLD_MODES,
    BaselineMissing,
    ConfigError,
    StoreError,
    check_params,
    default_values,
    params_digest,
    saved_figures,
)
from app.services.memo import Memo
from app.views.color_scheme import request_scheme

__all__ = ["ViewState", "make_state", "figure_card", "figure_outputs", "render", "guarded", "display",
           "modebar_config", "memoised", "set_name", "drawn", "drawn_figure", "FORMAT_TITLES",
           "BASELINE_ONLY", "first_view", "first_value", "first_set_name"]

log = logging.getLogger("tlac.app")

#: shown until a figure's callback answers (a plain dict: building 14 go.Figure per page load costs ~0.4 s)
PLACEHOLDER = {"data": [], "layout": {"xaxis": {"visible": False}, "yaxis": {"visible": False}, "height": 300,
                                      "paper_bgcolor": "rgba(0,0,0,0)", "plot_bgcolor": "rgba(0,0,0,0)",
                                      "annotations": [{"text": "computing…", "showarrow": False, "xref": "paper",
                                                       "yref": "paper", "x": 0.5, "y": 0.5}]}}

FORMAT_TITLES = {"png": "PNG image (server-side render)", "svg": "SVG vector image (server-side render)",
                 "html": "standalone interactive HTML (works offline)", "csv": "the data behind the figure (CSV)"}


@dataclasses.dataclass(frozen=True)
class ViewState:
    """Everything a figure of the page depends on besides the store."""

    params: Any  #: TlacParams (the last valid set of the panel)
    digest: str  #: params_digest(params): names exports
    est_case: int = 0
    cl_case: int = 0
    probabilities: tuple[float, ...] = (0.1, 0.01)
    hist_a: str | None = None
    hist_b: str | None = None
    thresholds: str = DEFAULT_THRESHOLD_MODE  #: "held-out" or "in-sample"
    cmp_a: str | None = None  #: the Compare tab's sets A and B (setup digests), case and channel
    cmp_b: str | None = None
    cmp_case: int = 0
    cmp_channel: str = "tower_base_fa"


def _case(value, default: int = 0) -> int:
    return value if isinstance(value, int) and not isinstance(value, bool) and value >= 0 else default


def make_state(params_data: Mapping | None, est_case=None, cl_case=None, probabilities=None, hist_a=None,
               hist_b=None, cmp_a=None, cmp_b=None, cmp_case=None, cmp_channel=None) -> ViewState:
    """The ViewState of the page's stores and pickers (anything unusable falls back to defaults)."""
    values = (params_data or {}).get("values") if isinstance(params_data, Mapping) else None
    check = check_params(values) if isinstance(values, Mapping) else None
    params = check.params if check is not None and check.ok else check_params(default_values()).params
    probs = tuple(sorted({float(p) for p in (probabilities or ()) if p in EXCEEDANCE_PROBABILITIES},
                         reverse=True)) or (0.1, 0.01)
    mode = (params_data or {}).get("thresholds") if isinstance(params_data, Mapping) else None
    return ViewState(params, params_digest(params), _case(est_case), _case(cl_case), probs,
                     hist_a if isinstance(hist_a, str) else None, hist_b if isinstance(hist_b, str) else None,
                     mode if mode in THRESHOLD_MODES else DEFAULT_THRESHOLD_MODE,
                     *(v if isinstance(v, str) else None for v in (cmp_a, cmp_b)), _case(cmp_case),
                     cmp_channel if isinstance(cmp_channel, str) else "tower_base_fa")


def set_name(svc, state: ViewState) -> str:
    """The one name of the page's parameter set wherever it shows (status line, History, result
    strip, TOML, export and modebar file names): the setup digest of its parameters and threshold
    mode on this baseline, which names its stored runs. Before the baseline runs exist (no setup
    yet): the parameter digest."""
    try:
        return svc.setup_digest(state.params, state.thresholds)
    except (BaselineMissing, ConfigError, StoreError):
        return state.digest


def modebar_config(name: str, digest: str) -> dict:
    """The graph config whose camera button saves ``<figure>_<digest>.png``."""
    return graph_config(export_name(name, digest, "png").rsplit(".", 1)[0])


def figure_card(name: str, title: str, note: str = "", drawn: Sequence | None = None) -> html.Section:
    """A figure with its title, export buttons (PNG, SVG, HTML, CSV) and caption; ``drawn``: its
    [figure, caption, config] as a callback would set them (else a placeholder until one does)."""
    figure, caption, config = drawn if drawn is not None else (PLACEHOLDER, None, modebar_config(name, ""))
    buttons = [html.Button(fmt.upper(), id=ids.export(name, fmt), n_clicks=0, className=f"export export-{fmt}",
                           title=f"Download {FORMAT_TITLES[fmt]}") for fmt in ids.EXPORT_FORMATS]
    return html.Section(id=ids.card(name), className="figure-card", children=[
        html.Div(className="figure-head", children=[
            html.H3(title), html.Div(buttons, className="export-buttons", role="group",
                                     **{"aria-label": f"export {title}"})]),
        html.P(note, className="figure-note") if note else None,
        dcc.Loading(dcc.Graph(id=ids.graph(name), config=config, figure=figure), type="dot", delay_show=500),
        html.P(caption, id=ids.caption(name), className="caption"),
        dcc.Store(id=ids.zoom(name)) if name in ids.RESAMPLED else None,
    ])


def figure_outputs(names: Sequence[str]) -> list[Output]:
    """figure, caption and config of each figure in ``names``."""
    out = []
    for n in names:
        out += [Output(ids.graph(n), "figure"), Output(ids.caption(n), "children"), Output(ids.graph(n), "config")]
    return out


#: figures that depend only on the baseline runs and the page state, never on closed-loop runs:
#: built once per state (the same state gives the same figure until the process ends)
BASELINE_ONLY = frozenset({"replay-summary", "estimation-timeseries", "coherence", "error-histograms",
                           "separation-scatter", "separability", "replay-timeseries"})
_BUILT = Memo(48)


def memoised(svc, state: ViewState, thunks: Mapping[str, Callable[[], FigureData]]) -> dict:
    """``thunks`` with the :data:`BASELINE_ONLY` ones memoised per (services, figure, state); a
    build that raises is not kept (it is retried, e.g. once the first-use build is done)."""
    out = dict(thunks)
    for name, thunk in thunks.items():
        if name in BASELINE_ONLY:
            out[name] = lambda name=name, thunk=thunk: _BUILT.get((id(svc), name, state), thunk)
    return out


def _placeholder(message: str, caption: str) -> FigureData:
    return FigureData(empty_figure(message), pd.DataFrame(), caption)


def guarded(build: Callable[[], FigureData]) -> FigureData:
    """``build()``, or a blank figure that says why there is nothing to show."""
    try:
        return build()
    except BaselineMissing as err:
        return _placeholder("baseline runs are being built…", f"The view opens when the first-use build is done "
                            f"({err}).")
    except (ConfigError, StoreError) as err:
        return _placeholder(str(err)[:120], f"Cannot show this figure: {err}")
    except Exception as err:  # a bug must not take the page down: say so, log the traceback
        log.exception("figure build failed")
        return _placeholder(f"internal error: {type(err).__name__}", f"This figure failed ({type(err).__name__}: "
                            f"{err}); the server log has the traceback.")


#: said under a figure whose lines are drawn reduced (app.figures.screen)
SCREEN_NOTE = (f"Long lines are drawn with about {SCREEN_POINTS:,} points each (every stretch's minimum and maximum "
               "kept); zoom in to see every sample. Exports hold all of them.")


#: id(full figure) -> (the full figure, as drawn): the entry holds the figure, so no other object
#: can have its id while the entry is there
_DRAWN = Memo(16)


def drawn_figure(name: str, figure):
    """Figure ``name`` as the page draws it: the screen's reduction of its long lines for the
    :data:`~app.ids.RESAMPLED` ones (app.figures.screen; computed once per built figure), else
    ``figure`` itself."""
    if name not in ids.RESAMPLED:
        return figure
    return _DRAWN.get(id(figure), lambda: (figure, on_screen(figure)))[1]


def drawn(name: str, fd: FigureData) -> tuple:
    """(figure, caption) of figure ``name`` as the page shows it (:func:`drawn_figure`; the caption
    says so when its lines are reduced)."""
    figure = drawn_figure(name, fd.figure)
    return figure, (fd.caption if figure is fd.figure else f"{fd.caption} {SCREEN_NOTE}")


#: (services, name, state) -> a value of the page's first view: a figure as drawn, the KPIs...
_FIRST_VIEW = Memo(16)


def first_value(svc, state: ViewState, name: str, compute: Callable[[], Any], valid: Callable[[Any], bool]) -> Any:
    """Value ``name`` of the page's first view for ``state``, which depends on the baseline runs,
    the state and the code only: saved on disk by an earlier start for the same inputs
    (app.services.saved_figures) when ``valid``, else ``compute()`` (a JSON value) and saved;
    kept in memory once shown. A computation that raises is neither kept nor saved."""
    return _FIRST_VIEW.get((id(svc), name, state), lambda: _saved_or_computed(svc, state, name, compute, valid))


def _saved_or_computed(svc, state: ViewState, name: str, compute: Callable[[], Any], valid) -> Any:
    key = saved_figures.figure_key(svc, state, name)
    saved = saved_figures.load(svc, key)
    if saved is not None and valid(saved):
        return saved
    value = compute()
    saved_figures.save(svc, key, to_json_plotly(value))
    return value


def first_set_name(svc, state: ViewState) -> str:
    """:func:`set_name` for the page's first view (:func:`first_value`: from disk after a start
    that computed it; the setup digest needs the thresholds and the cut-off, the warm-up's
    heaviest step)."""
    try:
        return first_value(svc, state, "set-name", lambda: svc.setup_digest(state.params, state.thresholds),
                           lambda v: isinstance(v, str))
    except (BaselineMissing, ConfigError, StoreError):
        return state.digest


def first_view(svc, state: ViewState, name: str, thunk: Callable[[], FigureData]) -> tuple:
    """(figure, caption) of the :data:`BASELINE_ONLY` figure ``name`` as the page's first view
    shows it (:func:`first_value`: from disk, else built and drawn). A failed build gives
    :func:`guarded`'s placeholder, neither kept nor saved."""
    try:
        value = first_value(svc, state, name, lambda: _drawn_value(name, thunk()), _is_drawn)
    except Exception:  # guarded says why on the page (and logs a bug)
        return drawn(name, guarded(thunk))
    return value["figure"], value["caption"]


def _drawn_value(name: str, fd: FigureData) -> dict:
    figure, caption = drawn(name, fd)
    return {"figure": figure, "caption": caption}


def _is_drawn(value) -> bool:
    return isinstance(value, dict) and isinstance(value.get("figure"), dict) and isinstance(value.get("caption"), str)


def render(thunks: Mapping[str, Callable[[], FigureData]], names: Sequence[str], digest: str,
           first: tuple | None = None) -> list:
    """Callback values (figure, caption, config per name) of a view; ``first`` = (services, state):
    for the page's first view, whose baseline-only figures may come from disk (:func:`first_view`)."""
    out: list = []
    scheme = request_scheme()  # the browser's light or dark (the exports stay light)
    for n in names:
        if first is not None and n in BASELINE_ONLY:
            figure, caption = first_view(*first, n, thunks[n])
        else:
            figure, caption = drawn(n, guarded(thunks[n]))
        out += [for_scheme(figure, scheme), caption, modebar_config(n, digest)]
    return out


def display(view: str, figures: Callable, svc, active: str | None, baseline_state: Mapping | None,
            state: ViewState) -> list:
    """The outputs of ``view`` when it is the active tab and the baseline is there; otherwise no
    update (a hidden tab is brought up to date when it is opened)."""
    if active != view or not (baseline_state or {}).get("ready"):
        raise PreventUpdate
    names = ids.VIEWS[view]
    return render(memoised(svc, state, figures(svc, state)), names, set_name(svc, state))
