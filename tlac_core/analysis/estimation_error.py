"""Estimation error distributions over the post-transient segments (the paper's validation
histograms of the shear estimation error, DESIGN.md 4.6).

The error is *estimate minus actual*, per sample and as the mean over each segment of
:func:`tlac_core.analysis.segments.segment_bounds` (so exactly the samples of the segment table
enter). Statistics are population ones: ``bias = mean(e)``, ``std = std(e, ddof=0)``,
``rms = sqrt(mean(e^2))``, hence ``rms^2 = bias^2 + std^2``.

Binning: an integer ``bins`` gives that many equal-width bins over the symmetric range
``[-max|e|, +max|e|]`` (odd counts put a bin centre on zero, so the histogram shows a bias as an
offset from the middle bar; every sample is counted). Explicit edges are passed to
``numpy.histogram`` as they are (samples outside them are not counted; ``n_outside`` says how
many).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import _finite, segment_bounds
from tlac_core.schema import ConfigError

__all__ = ["ErrorStats", "EstimationError", "estimation_errors", "error_stats", "DEFAULT_ERROR_CHANNELS"]

DEFAULT_ERROR_CHANNELS = ("delta_v", "delta_h", "u_eff")


@dataclass(frozen=True, eq=False)
class ErrorStats:
    """Distribution of an error sample, in the channel's unit (``unit``).

    ``bias``, ``std``, ``rms``: mean, population std and root mean square; ``counts`` (n_bins,)
    and ``edges`` (n_bins + 1,) of the histogram; ``n``: sample size; ``n_outside``: samples
    outside explicit edges (0 for an integer ``bins``)."""

    bias: float
    std: float
    rms: float
    counts: np.ndarray
    edges: np.ndarray
    n: int
    n_outside: int
    unit: str


@dataclass(frozen=True, eq=False)
class EstimationError:
    """Estimation error of one channel: ``channel`` (actual) and ``estimate`` names; ``samples``:
    per-sample error statistics; ``segments``: statistics of the per-segment mean error;
    ``segment_mean_error`` (n_segments,) in the order of the segment table (``case``,
    ``segment`` give the rows)."""

    channel: str
    estimate: str
    unit: str
    samples: ErrorStats
    segments: ErrorStats
    segment_mean_error: np.ndarray
    case: np.ndarray
    segment: np.ndarray


def error_stats(error, bins: int | Sequence[float] = 51, unit: str = "") -> ErrorStats:
    """Bias, std, RMS and histogram of an error sample (see the module docstring for ``bins``)."""
    e = np.asarray(error, float).ravel()
    if e.size == 0:
        raise ConfigError("error", "empty", "at least one value")
    _finite("error", e)
    if isinstance(bins, (int, np.integer)) and not isinstance(bins, bool):
        if bins < 1:
            raise ConfigError("bins", bins, "a positive integer or increasing bin edges")
        r = float(np.max(np.abs(e)))
        r = r if r > 0 else 1.0  # all-zero error: one unit-wide range around zero
        counts, edges = np.histogram(e, bins=int(bins), range=(-r, r))
    else:
        edges = np.asarray(bins, float)
        if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0) or not np.all(np.isfinite(edges)):
            raise ConfigError("bins", bins, "a positive integer or increasing bin edges")
        counts, edges = np.histogram(e, bins=edges)
    return ErrorStats(bias=float(e.mean()), std=float(e.std()), rms=float(np.sqrt(np.mean(e * e))),
                      counts=counts, edges=edges, n=e.size, n_outside=int(e.size - counts.sum()), unit=unit)


def estimation_errors(runs: RunData, channels: Sequence[str] = DEFAULT_ERROR_CHANNELS,
                      segment_length: float = 100.0, sample_bins: int | Sequence[float] = 51,
                      segment_bins: int | Sequence[float] = 15) -> dict[str, EstimationError]:
    """Error of ``est_<channel>`` against ``<channel>`` for each of ``channels``, over all
    complete post-transient segments. Channels without an estimate raise ConfigError."""
    channels = tuple(channels)
    if not channels:
        raise ConfigError("channels", channels, "at least one of " + ", ".join(DEFAULT_ERROR_CHANNELS))
    for c in channels:
        if not (runs.has(c) and runs.has(f"est_{c}")):
            have = sorted(k for k in runs.channels if runs.has(f"est_{k}"))
            raise ConfigError("channels", c, "channels with an estimate: " + (", ".join(have) or "none"))
    bounds = segment_bounds(runs, segment_length)
    m = int(bounds["i_stop"].iloc[0] - bounds["i_start"].iloc[0])
    case = bounds["case"].to_numpy()
    # (n_segments, m) index of every sample of every segment
    idx = bounds["i_start"].to_numpy()[:, None] + np.arange(m)[None, :]
    out = {}
    for c in channels:
        rows = case[:, None]
        err = np.asarray(runs[f"est_{c}"], float)[rows, idx] - np.asarray(runs[c], float)[rows, idx]
        _finite(f"channel {c} / est_{c}", err)
        unit = runs.units.get(c, ("",))[0]
        seg_mean = err.mean(axis=1)
        out[c] = EstimationError(channel=c, estimate=f"est_{c}", unit=unit,
                                 samples=error_stats(err, sample_bins, unit),
                                 segments=error_stats(seg_mean, segment_bins, unit),
                                 segment_mean_error=seg_mean, case=case,
                                 segment=bounds["segment"].to_numpy())
    return out
