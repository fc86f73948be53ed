"""Figure and data exports: standalone HTML, server-side PNG/SVG through kaleido, safe CSV.

Server-side images (kaleido 1.x)
--------------------------------
One persistent kaleido server renders every image of the process: it is started lazily, on the
first :func:`figure_image` call, *in the process that calls it* and reused afterwards (a browser
start costs seconds, a render on a warm server a few tenths). It is started with

- ``mathjax=False``: kaleido's page would otherwise load MathJax from a public CDN (our figures use
  no LaTeX; plotly.js itself comes from the plotly package as a ``file://`` URL);
- ``proxy_server="http://127.0.0.1:9"`` (:data:`LOOPBACK_PROXY`): Chromium sends every HTTP(S)
  request to a dead loopback port, so nothing leaves the machine. This is the same as setting
  ``CHOREO_PROXY_SERVER=http://127.0.0.1:9`` in the environment (the variable choreographer reads);
  we pass it explicitly so no environment setting can turn it off. Extensions are disabled too;
- the browser of :func:`browser_path` (choreographer's own search: ``BROWSER_PATH``, then
  ``chromium`` & co. on PATH; Debian's is ``/usr/bin/chromium``). Nothing is ever downloaded.

Traps handled here (see the Dash stack notes, section 5):

- Never render in a forked child. Dash's DiskcacheManager runs background callbacks in processes
  forked from the web server; a fork inherits the server's bookkeeping but not its thread, and a
  render there hangs. :func:`figure_image` therefore returns None in any process forked after
  this module was imported, and in any multiprocessing/multiprocess worker (and never starts a
  server there). Do exports in ordinary callbacks of the server process. (A WSGI server that
  forks its workers after importing the app, e.g. gunicorn --preload, gets the client-side
  fallback for the same reason.)
- No browser: :func:`kaleido_available` is False and :func:`figure_image` returns None, so the
  caller can fall back to the client-side modebar export (``graph_config``). A render error or a
  render that takes longer than ``timeout`` also gives None (and is logged), never a hang of the
  caller: kaleido's sync server waits forever on a browser that died at start-up.
- Calls are serialised by a lock: kaleido's sync server hands results back through one shared
  queue and is not safe for concurrent callers (Flask serves requests on threads).
"""

from __future__ import annotations

import io
import logging
import numbers
import os
import re
import sys
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import plotly.graph_objects as go

__all__ = [
    "figure_html",
    "figure_image",
    "data_csv",
    "kaleido_available",
    "browser_path",
    "LOOPBACK_PROXY",
    "IMAGE_FORMATS",
    "stop_image_server",
]

_log = logging.getLogger(__name__)

LOOPBACK_PROXY = "http://127.0.0.1:9"
IMAGE_FORMATS = ("png", "svg")
DEFAULT_SIZE = (1100, 600)  # [px] when the figure's layout sets no width/height
RENDER_TIMEOUT = 60.0  # [s]

_lock = threading.Lock()
_state = {"started_pid": None, "broken": False}
_forked = False


def _mark_forked() -> None:
    global _forked
    _forked = True


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_mark_forked)


def _in_child_process() -> bool:
    """A fork after this module was imported, or a worker of multiprocessing / multiprocess (the
    library Dash's DiskcacheManager forks its jobs with) even when it imported us only later."""
    if _forked:
        return True
    for name in ("multiprocessing", "multiprocess"):
        mod = sys.modules.get(name)
        parent = getattr(mod, "parent_process", None)
        if parent is not None and parent() is not None:
            return True
    return False


def figure_html(fig: go.Figure, config: dict | None = None) -> str:
    """A standalone HTML page of ``fig`` with plotly.js embedded (works offline, no CDN, no
    MathJax); ``config`` is the plotly config (e.g. :func:`app.figures.common.graph_config`)."""
    return fig.to_html(
        include_plotlyjs=True,
        include_mathjax=False,
        full_html=True,
        config=config or {"displaylogo": False, "showSendToCloud": False},
    )


def browser_path() -> str | None:
    """The Chromium-based browser kaleido would use, or None (no download is ever attempted)."""
    try:
        from choreographer.browsers.chromium import Chromium
    except ImportError:
        return None
    path = Chromium.find_browser(skip_local=False)
    return path if path and Path(path).is_file() and os.access(path, os.X_OK) else None


def kaleido_available() -> bool:
    """True when this process can render images server-side: kaleido is installed, a browser is
    found, the process is not a fork child and the server has not failed."""
    if _state["broken"] or _in_child_process():
        return False
    try:
        import kaleido  # noqa: F401
    except ImportError:
        return False
    return browser_path() is not None


def _ensure_server() -> None:
    import kaleido

    if _state["started_pid"] == os.getpid():
        return
    kaleido.start_sync_server(
        mathjax=False,
        path=browser_path(),
        proxy_server=LOOPBACK_PROXY,
        enable_extensions=False,
        silence_warnings=True,
    )
    _state["started_pid"] = os.getpid()


def _size(spec: dict, width: int | None, height: int | None) -> tuple[int, int]:
    layout = spec.get("layout") or {}
    w = width or layout.get("width") or DEFAULT_SIZE[0]
    h = height or layout.get("height") or DEFAULT_SIZE[1]
    return int(w), int(h)


def figure_image(
    fig: go.Figure | dict,
    fmt: str = "png",
    *,
    width: int | None = None,
    height: int | None = None,
    scale: float | None = None,
    timeout: float = RENDER_TIMEOUT,
) -> bytes | None:
    """PNG or SVG bytes of ``fig`` rendered by the process's persistent kaleido server, or None
    when server-side rendering is unavailable here (no browser, a forked child, a failed or
    timed-out render): the caller then falls back to the modebar's client-side export. Size
    [px] defaults to the figure's layout, else 1100 x 600; ``scale`` defaults to 2 for PNG.
    ``fig`` may also be a figure dict (e.g. a dcc.Graph ``figure`` State)."""
    if fmt not in IMAGE_FORMATS:
        raise ValueError(f"fmt: got {fmt!r}; allowed: one of {', '.join(IMAGE_FORMATS)}")
    if not kaleido_available():
        return None
    spec = fig if isinstance(fig, dict) else fig.to_dict()
    w, h = _size(spec, width, height)
    opts = dict(format=fmt, width=w, height=h, scale=scale or (2 if fmt == "png" else 1))
    with _lock:
        if _state["broken"]:
            return None
        try:
            _ensure_server()
        except Exception:  # kaleido or the browser failed to start
            _log.exception("kaleido server did not start; image export falls back to the browser")
            _state["broken"] = True
            return None
        import kaleido

        result: dict = {}

        def render() -> None:
            try:
                result["image"] = kaleido.calc_fig_sync(spec, opts=opts)
            except Exception as err:  # a render error comes back as an exception from the server
                result["error"] = err

        worker = threading.Thread(target=render, name="tlac-kaleido-render", daemon=True)
        worker.start()
        worker.join(timeout)
        if worker.is_alive():
            _log.error("kaleido render did not finish in %.0f s; server-side export disabled", timeout)
            _state["broken"] = True  # the server is wedged: never queue behind it again
            return None
    if "error" in result:
        _log.warning("kaleido render failed: %s", result["error"])
        return None
    image = result.get("image")
    return bytes(image) if image is not None else None


def stop_image_server() -> None:
    """Stop this process's kaleido server (it also stops at interpreter exit)."""
    import kaleido

    with _lock:
        if _state["started_pid"] == os.getpid() and not _state["broken"]:
            kaleido.stop_sync_server(silence_warnings=True)
        _state["started_pid"] = None


_PLAIN_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?")
_TRIGGERS = ("=", "+", "-", "@", "\t", "\r")


def _neutralise(value):
    """A text cell that a spreadsheet would read as a formula gets a leading apostrophe, unless it
    is a plain number (such as ``-1.5``); numbers, booleans and missing values are left alone."""
    if isinstance(value, str):
        if value.startswith(_TRIGGERS) and not _PLAIN_NUMBER.fullmatch(value):
            return "'" + value
        return value
    if value is None or isinstance(value, (bool, np.bool_, numbers.Number)):
        return value
    try:
        if bool(pd.isna(value)):
            return value
    except (TypeError, ValueError):  # containers have no single missing flag
        pass
    return _neutralise(str(value))


def data_csv(df: pd.DataFrame, index: bool = False) -> str:
    """``df`` as CSV text with formula-injection cells neutralised (text cells and column names
    starting with =, +, -, @, tab or CR get a leading apostrophe unless they are plain numbers;
    numeric columns are written as they are). Rows end with CRLF (RFC 4180)."""
    out = df.copy()
    out.columns = [_neutralise(str(c)) for c in out.columns]
    for k in range(out.shape[1]):
        series = out.iloc[:, k]
        if not (
            pd.api.types.is_numeric_dtype(series)
            or pd.api.types.is_bool_dtype(series)
            or pd.api.types.is_datetime64_any_dtype(series)
        ):
            out.isetitem(k, series.astype(object).map(_neutralise))
    if index:
        out.index = out.index.map(_neutralise)
    buf = io.StringIO()
    # RFC 4180 line ends: with CRLF as the terminator the csv writer quotes any cell holding a CR
    # or LF, so a stray carriage return cannot split a row
    out.to_csv(buf, index=index, lineterminator="\r\n")
    return buf.getvalue()
