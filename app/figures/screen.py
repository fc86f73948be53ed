"""Figures as the screen draws them: a long line trace is sent with the samples a plot can show.

A 700-second case recorded at 10 Hz is 7,001 samples per trace, six to eight traces a figure:
more points than the plot has pixel columns, and drawing them is what the browser spends the
first tab's time on. :func:`on_screen` sends each such trace as its first and last sample and
the minimum and maximum of each of ``SCREEN_POINTS / 2`` runs of consecutive samples, so every
peak and trough stays drawn (a stride would drop them). Zooming re-draws the visible x range from
every sample (:func:`zoomed_traces`, called by app.views.zoom) with a coarse line around it, so a
pan still shows the rest. Exports and CSV take the full figure (app.views.exports).

Only traces drawn as lines alone are reduced: markers, per-point text or colours, and x that is not
increasing are left as they are.
"""

from __future__ import annotations

import base64
from collections.abc import Mapping

import numpy as np
import plotly.graph_objects as go

__all__ = ["SCREEN_POINTS", "minmax_indices", "on_screen", "zoomed_traces", "trace_arrays", "typed_array"]

#: points a reduced trace is drawn with: about two per pixel column of a full-width plot
SCREEN_POINTS = 2000
#: points of the coarse line drawn around a zoomed window
CONTEXT_POINTS = 400


def minmax_indices(y: np.ndarray, n_out: int = SCREEN_POINTS) -> np.ndarray:
    """Sorted indices of the samples of ``y`` drawn with at most ``n_out`` points (``n_out`` >= 4):
    the first and the last, and the minimum and maximum of each of at most ``(n_out - 2) // 2``
    runs of consecutive samples between them; a run holding a NaN (a gap in the line) keeps its
    first NaN too (one point more). All of them when ``y`` has at most ``n_out`` samples."""
    if n_out < 4:
        raise ValueError(f"n_out={n_out}: at least 4 (the two ends and one run's minimum and maximum)")
    y = np.asarray(y, dtype=float)
    n = y.size
    if n <= n_out:
        return np.arange(n)
    inner = y[1:-1]
    per = -(-inner.size // ((n_out - 2) // 2))  # samples per run, the last run shorter
    runs = -(-inner.size // per)
    pad = runs * per - inner.size
    nan = np.isnan(inner)
    low = np.pad(np.where(nan, np.inf, inner), (0, pad), constant_values=np.inf).reshape(runs, per)
    high = np.pad(np.where(nan, -np.inf, inner), (0, pad), constant_values=-np.inf).reshape(runs, per)
    start = np.arange(runs) * per
    keep = [np.zeros(1, dtype=np.intp), np.full(1, n - 1), 1 + start + low.argmin(axis=1),
            1 + start + high.argmax(axis=1)]
    gaps = np.pad(nan, (0, pad)).reshape(runs, per)
    has_gap = gaps.any(axis=1)
    keep.append(1 + start[has_gap] + gaps[has_gap].argmax(axis=1))
    # a run of only NaN (or the padding) gives its first sample for min and max: a real one, a NaN
    return np.unique(np.concatenate(keep))


def _array(value) -> np.ndarray | None:
    """A trace attribute as a 1-D array when it is one (a list, an ndarray, or plotly's typed-array
    spec ``{"dtype", "bdata"}``), else None."""
    if isinstance(value, Mapping) and "bdata" in value and "dtype" in value:
        if "shape" in value:  # plotly writes a shape for more than one dimension only
            return None
        return np.frombuffer(base64.b64decode(value["bdata"]), dtype=np.dtype(value["dtype"]))
    if isinstance(value, np.ndarray):
        return value if value.ndim == 1 else None
    if isinstance(value, (list, tuple)):
        return np.asarray(value)
    return None


def typed_array(a: np.ndarray) -> dict:
    """``a`` in plotly.js's typed-array form (base64 of little-endian float64), as plotly.py sends a
    figure's arrays (a figure patch would send them as JSON lists of numbers)."""
    return {"dtype": "f8", "bdata": base64.b64encode(np.ascontiguousarray(a, dtype="<f8")).decode("ascii")}


def _has_arrays(value) -> bool:
    if _array(value) is not None:
        return True
    return isinstance(value, Mapping) and any(_has_arrays(v) for v in value.values())


def trace_arrays(trace: Mapping) -> tuple[np.ndarray, np.ndarray] | None:
    """(x, y) of a trace that :func:`on_screen` may reduce: a scatter drawn as lines only, with
    numeric, increasing x and no per-point attribute besides x and y; None for any other."""
    if trace.get("type", "scatter") != "scatter":
        return None
    x, y = _array(trace.get("x")), _array(trace.get("y"))
    if x is None or y is None or x.size != y.size or x.size <= SCREEN_POINTS:
        return None
    if trace.get("mode") not in (None, "lines"):  # without a mode, plotly draws a long trace as lines
        return None
    if any(_has_arrays(v) for k, v in trace.items() if k not in ("x", "y")):
        return None
    if x.dtype.kind not in "iuf" or y.dtype.kind not in "iuf" or not np.all(np.diff(x) > 0):
        return None
    return x, y


def on_screen(fig: go.Figure) -> go.Figure:
    """``fig`` with its long line traces reduced to the samples the screen shows
    (:func:`minmax_indices`): a copy, or ``fig`` itself when it has none."""
    reduced = {}
    for i, trace in enumerate(fig.data):
        xy = trace_arrays(trace.to_plotly_json())
        if xy is not None:
            reduced[i] = xy
    if not reduced:
        return fig
    out = go.Figure(fig)
    for i, (x, y) in reduced.items():
        idx = minmax_indices(y)
        out.data[i].update(x=x[idx], y=y[idx])
    return out


def _axis_name(ref: str) -> str:
    """Layout key of the x axis ``ref`` ("x" -> "xaxis", "x3" -> "xaxis3")."""
    return "xaxis" + ref[1:]


def _group(layout: Mapping, name: str) -> str:
    """The x axis ``name`` moves with: the one it matches (shared x axes of subplots), else itself."""
    matches = (layout.get(name) or {}).get("matches")
    return _axis_name(matches) if isinstance(matches, str) and matches.startswith("x") else name


def _range_of(layout: Mapping, ref: str, view: Mapping) -> list[float] | None:
    """The on-screen range of x axis ``ref`` in ``view`` ({layout axis name: [lo, hi]}), its own or
    that of an axis it moves with; None when it is autoranged."""
    group = _group(layout, _axis_name(ref))
    for key, rng in view.items():
        if (str(key).startswith("xaxis") and _group(layout, key) == group
                and all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in rng)):
            return sorted(float(b) for b in rng)
    return None


def zoomed_traces(fig: go.Figure, view: Mapping) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """{trace index: (x, y)} of ``fig``'s reducible traces as drawn for ``view`` ({layout axis name:
    [lo, hi]}, the zoomed axes): every sample inside its x axis's range and one on each side, over a
    coarse line of the whole trace; as :func:`on_screen` draws it when that axis is not zoomed."""
    data = fig.to_dict()
    layout = data.get("layout") or {}
    out = {}
    for i, trace in enumerate(data["data"]):
        xy = trace_arrays(trace)
        if xy is None:
            continue
        x, y = xy
        rng = _range_of(layout, trace.get("xaxis", "x"), view)
        if rng is None:
            idx = minmax_indices(y)
        else:
            lo = max(int(np.searchsorted(x, rng[0], side="left")) - 1, 0)
            hi = min(int(np.searchsorted(x, rng[1], side="right")) + 1, x.size)
            window = lo + minmax_indices(y[lo:hi])
            idx = np.union1d(minmax_indices(y, CONTEXT_POINTS), window)
        out[i] = (x[idx], y[idx])
    return out
