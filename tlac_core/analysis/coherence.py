"""Magnitude-squared coherence between the estimator's outputs and the actual rotor average
(DESIGN.md 4.6; the paper's validation of the estimation), and the frequency where it first
falls to 0.5 (the basis of the TLAC low-pass cut-off, about 0.07-0.09 Hz for the DTU 10 MW).

Spectra are Welch estimates (``scipy.signal.csd`` / ``welch``: Hann window, 50 % overlap, mean
removed per segment) of each case's post-transient signal. The set's coherence is formed from
the cross- and auto-spectra *averaged over cases* (each case weighted equally),
``|<P_xy>|^2 / (<P_xx> <P_yy>)``, not by averaging per-case coherences: averaging first pools
all Welch segments of the set, which lowers the positive bias of the coherence estimate (about
``(1 - C)^2 / n_segments``) and keeps one consistent estimator for the whole set. The per-case
curves (``scipy.signal.coherence`` of each case) are kept for the spread.

Default ``nperseg`` = 1024 samples: at 10 Hz a 102.4 s window, 0.0098 Hz resolution, and about
ten 50 %-overlapping windows in a 600 s case (about 360 over the 36-case set). That resolves the
interesting 0.01-0.5 Hz range with the 0.5 crossing a few bins above the lowest non-zero bin;
2048 samples would halve the bin width but leave only four windows per case, so per-case curves
would be strongly biased upwards.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import _finite, post_transient_start
from tlac_core.schema import ConfigError

__all__ = ["CoherenceResult", "estimation_coherence", "crossing_frequency", "DEFAULT_PAIRS"]

DEFAULT_PAIRS = (("u_eff", "est_u_eff"), ("delta_v", "est_delta_v"), ("delta_h", "est_delta_h"))


@dataclass(frozen=True, eq=False)
class CoherenceResult:
    """Coherence of estimate vs actual, keyed by the actual channel's name.

    ``freq`` [Hz] (n_f,), from 0 to the Nyquist frequency; ``coherence[name]`` [-] (n_f,): the
    set's coherence from case-averaged spectra; ``per_case[name]`` [-] (n_cases, n_f), rows in
    the order of ``cases``; ``crossing[name]`` [Hz]: :func:`crossing_frequency` of the set's curve
    at ``level`` (None if it never falls to it); ``pairs``: (actual, estimate) channel names;
    ``nperseg`` [samples] and ``fs`` [Hz] of the Welch estimate. The 0 Hz bin is NaN (the mean is
    removed, so there is nothing to correlate there).
    """

    freq: np.ndarray
    coherence: Mapping[str, np.ndarray]
    per_case: Mapping[str, np.ndarray]
    crossing: Mapping[str, float | None]
    pairs: tuple[tuple[str, str], ...]
    cases: pd.DataFrame
    level: float
    nperseg: int
    fs: float

    def table(self) -> pd.DataFrame:
        """The set's curves as columns (``freq`` [Hz], one column per actual channel)."""
        return pd.DataFrame({"freq": self.freq} | {k: v for k, v in self.coherence.items()})


def _check_level(level: float) -> float:
    if not (isinstance(level, (int, float)) and 0.0 < level < 1.0):
        raise ConfigError("level", level, "a number in (0, 1)")
    return float(level)


def crossing_frequency(freq, coh, level: float = 0.5) -> float | None:
    """First frequency [Hz] where the coherence curve falls to ``level``.

    Bins at 0 Hz or with a NaN value are ignored. Between the last bin above ``level`` and the
    first bin at or below it the frequency is linearly interpolated. Returns None when the curve
    stays above ``level`` over all bins. When the curve is already at or below ``level`` at its
    first (lowest) bin, that bin's frequency is returned: the crossing lies at or below it, so it
    is an upper bound, and a caller can recognise the case as ``result == freq[first bin]``.
    """
    level = _check_level(level)
    f, c = np.asarray(freq, float), np.asarray(coh, float)
    if f.ndim != 1 or f.shape != c.shape or f.size == 0:
        raise ConfigError("coh", np.shape(coh), f"a 1-D array of the shape of freq {np.shape(freq)}")
    if np.any(np.diff(f) <= 0):
        raise ConfigError("freq", "not increasing", "strictly increasing frequencies")
    keep = (f > 0) & np.isfinite(c)
    f, c = f[keep], c[keep]
    if f.size == 0:
        raise ConfigError("coh", "no finite value above 0 Hz", "at least one finite bin above 0 Hz")
    below = np.flatnonzero(c <= level)
    if below.size == 0:
        return None
    k = int(below[0])
    if k == 0:
        return float(f[0])
    frac = (c[k - 1] - level) / (c[k - 1] - c[k])
    return float(f[k - 1] + frac * (f[k] - f[k - 1]))


def estimation_coherence(runs: RunData, nperseg: int = 1024,
                         pairs: Sequence[tuple[str, str]] = DEFAULT_PAIRS,
                         level: float = 0.5) -> CoherenceResult:
    """Coherence of each (actual, estimate) channel pair over the post-transient part of every
    case, per case and for the whole set (see the module docstring for the averaging)."""
    from scipy import signal  # deferred: importing scipy.signal costs the app ~0.8 s of start-up
    level = _check_level(level)
    pairs = tuple((str(a), str(e)) for a, e in pairs)
    if not pairs:
        raise ConfigError("pairs", pairs, "at least one (actual, estimate) pair of channel names")
    for a, e in pairs:
        for name in (a, e):
            if not runs.has(name):
                raise ConfigError("pairs", name, "channels present: " + ", ".join(sorted(runs.channels)))
    starts = post_transient_start(runs)
    shortest = runs.time.size - int(starts.max())
    if not (isinstance(nperseg, (int, np.integer)) and 8 <= nperseg <= shortest):
        raise ConfigError("nperseg", nperseg,
                          f"an integer in [8, {shortest}] (the shortest post-transient case)")
    fs = 1.0 / runs.dt
    kw = dict(fs=fs, window="hann", nperseg=int(nperseg), noverlap=int(nperseg) // 2, detrend="constant")
    n = runs.n_cases
    coherence, per_case, crossing = {}, {}, {}
    freq = None
    for a, e in pairs:
        pxy = pxx = pyy = None
        # cases sharing a transient are transformed together (scipy works along the last axis)
        for i0 in np.unique(starts):
            rows = np.flatnonzero(starts == i0)
            x = _finite(f"channel {a}", np.asarray(runs[a][rows, i0:], float))
            y = _finite(f"channel {e}", np.asarray(runs[e][rows, i0:], float))
            freq, sxy = signal.csd(x, y, **kw)
            _, sxx = signal.welch(x, **kw)
            _, syy = signal.welch(y, **kw)
            if pxy is None:
                pxy = np.empty((n, freq.size), complex)
                pxx, pyy = np.empty((n, freq.size)), np.empty((n, freq.size))
            pxy[rows], pxx[rows], pyy[rows] = sxy, sxx, syy
        with np.errstate(divide="ignore", invalid="ignore"):
            cases_c = np.abs(pxy) ** 2 / (pxx * pyy)
            mean_c = np.abs(pxy.mean(axis=0)) ** 2 / (pxx.mean(axis=0) * pyy.mean(axis=0))
        cases_c[:, freq == 0] = np.nan
        mean_c[freq == 0] = np.nan
        coherence[a], per_case[a] = mean_c, cases_c
        crossing[a] = crossing_frequency(freq, mean_c, level)
    return CoherenceResult(freq=freq, coherence=coherence, per_case=per_case, crossing=crossing, pairs=pairs,
                           cases=runs.cases.copy(), level=level, nperseg=int(nperseg), fs=fs)
