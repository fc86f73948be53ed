"""Every component id of the dashboard, declared once. Layout and callbacks import them from here.

Plain ids are strings (usable as CSS selectors: ``#run``); the parameter controls and the
export buttons are pattern-matching ids built by the functions below.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["Ids", "PARAM", "PARAM_ERROR", "EXPORT", "PRESET", "preset", "param", "param_error", "export", "graph",
           "caption", "card", "zoom", "set_note", "case_jump", "CASE_JUMP", "FIGURES", "VIEWS", "EXPORT_FORMATS",
           "RESAMPLED"]


class Ids(StrEnum):
    # page state (dcc.Store / dcc.Interval / dcc.Download)
    PARAMS = "params"  #: the last valid parameter set {"values": ..., "digest": ...}, written with the
    #: preview (so the views, triggered by it, recompute after the preview has answered)
    JOB_REQUEST = "job-request"  #: {"job": id, "app": uid, "kind": ...} of the job this page started
    JOB_RESULT = "job-result"  #: what the last job of this page returned
    BASELINE = "baseline-state"  #: {"ready": bool, "missing": n, "total": n}
    CANCEL_ACK = "cancel-ack"
    STORE_VERSION = "store-version"  #: changes when any job of the app finishes (the store grew)
    JOB_POLL = "job-poll"
    URL_IN = "url-in"  #: the page URL as read (a link's parameters, back/forward)
    URL_OUT = "url-out"  #: the page URL as written (the panel's last valid set)
    URL_RESTORED = "url-restored"  #: True once this page has read its URL (before, nothing is written)
    URL_MESSAGE = "url-message"  #: what a link asked for that was refused
    DOWNLOAD = "download"
    EXPORT_REQUEST = "export-request"  #: {"figure", "fmt", "clicks", "view"} of the last export click
    TOML_DOWNLOAD = "toml-download"
    # control panel
    PANEL = "panel"
    CUTOFF_MODE = "cutoff-mode"
    THRESHOLD_MODE = "threshold-mode"  #: held-out (default) or in-sample thresholds
    Q_READOUT = "quantile-readout"  #: the q slider's numeric value
    THRESHOLD_NOTE = "threshold-note"  #: where the thresholds come from, with both seed lists
    RESULT_STRIP = "result-strip"  #: the closed-loop outcome of the current set next to Run
    REFERENCE_SET = "reference-set"  #: the set the result strip compares with
    RESULT_POLL = "result-poll"  #: polls while the strip's report is computed in the background
    RESET = "reset-params"
    PRESET_MATCH = "preset-match"  #: which preset the panel's last valid set equals
    TOML_BUTTON = "download-toml"
    UPLOAD = "upload-toml"
    UPLOAD_MESSAGE = "upload-message"
    PANEL_MESSAGE = "panel-message"
    # preview strip and jobs
    KPI = "kpi"
    CLOSED_LOOP_STATUS = "closed-loop-status"
    RUN = "run"
    CANCEL = "cancel"
    PROGRESS = "progress"
    PROGRESS_LABEL = "progress-label"
    RUN_MESSAGE = "run-message"
    JOB_OUTCOME = "job-outcome"
    JOB_WATCH = "job-watch"
    JOB_END = "job-end"  #: the end of this page's job when its result did not reach the page (reloaded)
    EXPORT_MESSAGE = "export-message"
    FIRST_USE = "first-use"
    # views
    TABS = "tabs"
    EST_CASE = "estimation-case"
    CL_CASE = "closed-loop-case"
    EXC_PROBS = "exceedance-probabilities"
    HIST_A = "history-a"
    HIST_B = "history-b"
    HIST_LOAD = "history-load"
    HIST_MESSAGE = "history-message"
    # the set to view (app.views.imported): tlac's simulated set or an imported one
    DATA_SET = "data-set"
    DATA_SET_NOTE = "data-set-note"
    IMP_RUN = "imported-run"
    IMP_CHANNELS = "imported-channels"
    # case picker (app.views.case_picker)
    RANK_BY = "rank-cases-by"  #: what the case ranking orders by
    CASE_RANKING = "case-ranking"  #: the ranked table of the set's cases
    CASE_AUTO = "case-auto"  #: {"cl": case, "est": case} the pickers were last set to by default
    # help and accessibility (app.views.help)
    HELP_BUTTON = "help-button"
    SKIP_TO_RUN = "skip-to-run"
    INVALID_SUMMARY = "invalid-summary"  #: "N invalid values" next to Run
    CMP_A = "compare-a"  #: the Compare tab's set A (a setup digest)
    CMP_B = "compare-b"
    CMP_CASE = "compare-case"
    CMP_CHANNEL = "compare-channel"
    CMP_MESSAGE = "compare-message"


PARAM = "param"
PRESET = "preset"
PARAM_ERROR = "param-error"
CASE_JUMP = "case-jump"
EXPORT = "export"
EXPORT_FORMATS = ("png", "svg", "html", "csv")

#: the tab a page opens on: its callbacks alone run when the page loads (the others when their tab opens)
FIRST_TAB = "estimation"

#: view (tab value) -> its figures, in page order
VIEWS = {
    "estimation": ("estimation-timeseries", "coherence", "error-histograms"),
    "separation": ("separation-scatter", "separability"),
    "closed-loop": ("closed-loop-timeseries", "replay-timeseries"),
    "exceedance": ("exceedance", "load-change"),
    "energy": ("energy-wind", "energy"),
    "history": ("tradeoff", "compare-runs"),
    "compare": ("compare-exceedance", "compare-energy", "compare-dels", "compare-timeseries"),
}
#: every figure of the page, including the replay preview above the tabs
FIGURES = ("replay-summary",) + tuple(f for figs in VIEWS.values() for f in figs)
#: the time series: drawn at the screen's resolution, re-drawn from every sample on zoom
#: (app.figures.screen, app.views.zoom); the last on the Imported tab (app.views.imported)
RESAMPLED = ("estimation-timeseries", "closed-loop-timeseries", "replay-timeseries", "compare-timeseries",
             "imported-timeseries")


def preset(name: str) -> dict:
    """The button that loads preset ``name`` into the panel."""
    return {"type": PRESET, "name": name}


def param(name: str) -> dict:
    """The control of TlacParams field ``name``."""
    return {"type": PARAM, "name": name}


def param_error(name: str) -> dict:
    """The message line under the control of ``name``."""
    return {"type": PARAM_ERROR, "name": name}


def export(figure: str, fmt: str) -> dict:
    """The export button of ``figure`` in ``fmt`` (one of EXPORT_FORMATS)."""
    return {"type": EXPORT, "figure": figure, "fmt": fmt}


def set_note(tab: str) -> str:
    """The line atop tab ``tab`` saying whether it applies to the chosen set."""
    return f"set-note-{tab}"


def case_jump(case: int) -> dict:
    """The button of the case ranking that shows ``case`` in the case views."""
    return {"type": CASE_JUMP, "case": int(case)}


def graph(figure: str) -> str:
    return f"fig-{figure}"


def caption(figure: str) -> str:
    return f"caption-{figure}"


def zoom(figure: str) -> str:
    """The store of ``figure``'s x ranges after a zoom or pan (one of RESAMPLED)."""
    return f"zoom-{figure}"


def card(figure: str) -> str:
    return f"card-{figure}"
