"""Discrete filters and buffers for controllers, batched over cases (state arrays of shape (n,)).

Second-order sections use the bilinear (Tustin) transform with the frequency pre-warped at the
filter's own frequency, so the digital response equals the analogue one exactly there: a
low-pass of damping zeta has gain 1/(2 zeta) at its natural frequency (-3.01 dB for 0.7071,
-2.92 dB for 0.7).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "Biquad",
    "lowpass2",
    "notch",
    "LowPass1",
    "RateLimiter",
    "rate_limited",
    "RunningWindow",
    "RunningWindows",
    "window_statistics",
]


class Biquad:
    """y[k] = b0 x[k] + b1 x[k-1] + b2 x[k-2] - a1 y[k-1] - a2 y[k-2], batched (direct form II
    transposed)."""

    def __init__(self, b: tuple[float, float, float], a: tuple[float, float], shape: int | tuple = 1):
        self.b0, self.b1, self.b2 = b
        self.a1, self.a2 = a
        self.z1 = np.zeros(shape)
        self.z2 = np.zeros(shape)

    @property
    def dc_gain(self) -> float:
        return (self.b0 + self.b1 + self.b2) / (1.0 + self.a1 + self.a2)

    def reset(self, value) -> None:
        """Start in steady state with input (and output x dc gain) ``value``."""
        x = np.broadcast_to(np.asarray(value, float), self.z1.shape)
        y = self.dc_gain * x
        self.z1 = (self.b1 + self.b2) * x - (self.a1 + self.a2) * y
        self.z2 = self.b2 * x - self.a2 * y

    def step(self, x: np.ndarray) -> np.ndarray:
        y = self.b0 * x + self.z1
        self.z1 = self.b1 * x - self.a1 * y + self.z2
        self.z2 = self.b2 * x - self.a2 * y
        return y

    def settled_run(self, x: np.ndarray) -> np.ndarray:
        """Offline twin of ``reset(x[..., 0])`` then one ``step`` per sample, along the last axis
        of ``x``: the same arithmetic, stepped along time for all rows at once (so bit-identical
        to the online filter); the filter's own state is left as it was."""
        a = np.asarray(x, float)
        if a.size == 0:
            return a.copy()
        rows = np.ascontiguousarray(a.reshape(-1, a.shape[-1]).T)  # (n_t, rows): one step is one row
        out = np.empty_like(rows)
        b0, b1, b2, a1, a2 = self.b0, self.b1, self.b2, self.a1, self.a2
        x0 = rows[0]
        y0 = self.dc_gain * x0
        z1 = (b1 + b2) * x0 - (a1 + a2) * y0  # reset
        z2 = b2 * x0 - a2 * y0
        for v, y in zip(rows, out, strict=True):  # step
            np.add(b0 * v, z1, out=y)
            z1 = b1 * v - a1 * y + z2
            z2 = b2 * v - a2 * y
        return out.T.reshape(a.shape)

    def response(self, frequency: np.ndarray, dt: float) -> np.ndarray:
        """Complex frequency response at ``frequency`` [Hz] for sample interval ``dt`` [s]."""
        z = np.exp(-2j * np.pi * np.asarray(frequency) * dt)
        return (self.b0 + self.b1 * z + self.b2 * z * z) / (1.0 + self.a1 * z + self.a2 * z * z)


def _bilinear(num: tuple[float, float, float], den: tuple[float, float, float], k: float):
    """Map s-domain n2 s^2 + n1 s + n0 over d2 s^2 + d1 s + d0 with s = k (1 - z^-1)/(1 + z^-1)."""
    n2, n1, n0 = num
    d2, d1, d0 = den
    a0 = d2 * k * k + d1 * k + d0
    b = ((n2 * k * k + n1 * k + n0) / a0, (2 * n0 - 2 * n2 * k * k) / a0, (n2 * k * k - n1 * k + n0) / a0)
    a = ((2 * d0 - 2 * d2 * k * k) / a0, (d2 * k * k - d1 * k + d0) / a0)
    return b, a


def _prewarp(frequency: float, dt: float) -> tuple[float, float]:
    if not 0 < frequency < 0.5 / dt:
        raise ValueError(f"frequency: got {frequency} Hz; allowed: 0 < f < {0.5 / dt:g} Hz (Nyquist)")
    w = 2 * math.pi * frequency
    return w, w / math.tan(w * dt / 2)


def lowpass2(frequency: float, damping: float, dt: float, shape: int | tuple = 1) -> Biquad:
    """Second-order low-pass w^2 / (s^2 + 2 zeta w s + w^2) at ``frequency`` [Hz]."""
    w, k = _prewarp(frequency, dt)
    return Biquad(*_bilinear((0.0, 0.0, w * w), (1.0, 2 * damping * w, w * w), k), shape)


def notch(frequency: float, damping: float, dt: float, shape: int | tuple = 1, depth: float = 0.0) -> Biquad:
    """Notch (s^2 + 2 depth zeta w s + w^2) / (s^2 + 2 zeta w s + w^2) at ``frequency`` [Hz]."""
    w, k = _prewarp(frequency, dt)
    return Biquad(*_bilinear((1.0, 2 * depth * damping * w, w * w), (1.0, 2 * damping * w, w * w), k), shape)


class LowPass1:
    """First-order low-pass with time constant ``tau`` [s] (exact for piecewise-constant input)."""

    def __init__(self, tau: float, dt: float, shape: int | tuple = 1):
        self.alpha = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
        self.y = np.zeros(shape)

    def reset(self, value) -> None:
        self.y = np.broadcast_to(np.asarray(value, float), self.y.shape).copy()

    def step(self, x: np.ndarray) -> np.ndarray:
        self.y = self.y + self.alpha * (x - self.y)
        return self.y


class RateLimiter:
    """Limit the change of a signal to ``rate`` per second (``rate`` scalar or (n,))."""

    def __init__(self, rate, dt: float, shape: int | tuple = 1):
        self.max_step = np.asarray(rate, float) * dt
        self.y = np.zeros(shape)

    def reset(self, value) -> None:
        self.y = np.broadcast_to(np.asarray(value, float), self.y.shape).copy()

    def step(self, x: np.ndarray) -> np.ndarray:
        self.y = self.y + np.clip(x - self.y, -self.max_step, self.max_step)
        return self.y


def rate_limited(demand: np.ndarray, max_step: float, start: float = 1.0) -> np.ndarray:
    """Offline twin of :class:`RateLimiter` along the last axis of ``demand`` (n, n_t): each
    sample moves at most ``max_step`` from the previous output, starting from ``start`` (stepped
    along time for all rows at once)."""
    d = np.ascontiguousarray(np.atleast_2d(np.asarray(demand, float)).T)  # (n_t, n)
    out = np.empty_like(d)
    y = np.full(d.shape[1], float(start))
    lo, hi = np.full_like(y, -float(max_step)), np.full_like(y, float(max_step))
    for dk, yk in zip(d, out, strict=True):  # RateLimiter.step: y + clip(x - y, -step, step)
        y = y + np.minimum(np.maximum(dk - y, lo), hi)
        yk[:] = y
    return out.T.reshape(np.shape(demand))


class RunningWindow:
    """Mean and (population) standard deviation over the last ``length`` samples, O(1) per step.

    A sliding Welford update of the mean and the sum of squared deviations over a ring buffer
    (numerically stable: no difference of large sums), recomputed exactly once per ``length``
    steps so rounding cannot accumulate. Until the buffer is full the statistics cover the
    samples seen so far (``full`` tells when the window is complete).
    """

    def __init__(self, length: int, shape: int | tuple = 1):
        if length < 1:
            raise ValueError(f"length: got {length}; allowed: >= 1 sample")
        self.length = int(length)
        self.buffer = np.zeros((self.length, *np.atleast_1d(np.zeros(shape)).shape))
        self.mean = np.zeros(self.buffer.shape[1:])
        self.m2 = np.zeros(self.buffer.shape[1:])
        self.count = 0
        self.pos = 0

    @property
    def full(self) -> bool:
        return self.count >= self.length

    def step(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Push ``x``; return (mean, std) over the window."""
        x = np.asarray(x, float)
        if self.count < self.length:  # growing window: plain Welford
            self.count += 1
            d = x - self.mean
            self.mean = self.mean + d / self.count
            self.m2 = self.m2 + d * (x - self.mean)
        else:  # sliding: replace the oldest sample
            old = self.buffer[self.pos]
            new_mean = self.mean + (x - old) / self.length
            self.m2 = self.m2 + (x - old) * (x - new_mean + old - self.mean)
            self.mean = new_mean
            self.count += 1
        self.buffer[self.pos] = x
        self.pos = (self.pos + 1) % self.length
        n = min(self.count, self.length)
        if self.pos == 0:  # once per window: exact, so rounding cannot accumulate
            self.mean = self.buffer.mean(axis=0)
            self.m2 = np.square(self.buffer - self.mean).sum(axis=0)
        return self.mean, np.sqrt(np.maximum(self.m2, 0.0) / n)


class RunningWindows:
    """:class:`RunningWindow` with a window length per case (``lengths`` (n,) samples, or one for
    all), so cases of several parameter sets share one batch.

    Per case the same arithmetic in the same order as a :class:`RunningWindow` of that case's
    length (the growing and the sliding update are both computed and the case's own one kept); the
    exact recomputation once per window sums the case's samples in order (a cumulative sum, never
    numpy's pairwise reduction, which a lone column would get), as the compiled kernel does.
    """

    def __init__(self, lengths, n: int):
        self.length = np.broadcast_to(np.asarray(lengths), (n,)).astype(np.int64)
        if n < 1 or self.length.min() < 1:
            raise ValueError(f"lengths: got {np.unique(self.length).tolist()} for {n} cases; allowed: >= 1 sample")
        self.buffer = np.zeros((int(self.length.max()), n))
        self.mean = np.zeros(n)
        self.m2 = np.zeros(n)
        self.count = np.zeros(n, np.int64)
        self.pos = np.zeros(n, np.int64)
        self._cols = np.arange(n)

    @property
    def full(self) -> np.ndarray:
        """Per case: the window holds its full length."""
        return self.count >= self.length

    def step(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Push ``x`` (n,); return (mean, std) over each case's window."""
        x = np.asarray(x, float)
        growing = self.count < self.length
        self.count = self.count + 1
        d = x - self.mean
        mean_grow = self.mean + d / self.count  # plain Welford while the window grows
        m2_grow = self.m2 + d * (x - mean_grow)
        old = self.buffer[self.pos, self._cols]  # sliding: replace the oldest sample
        mean_slide = self.mean + (x - old) / self.length
        m2_slide = self.m2 + (x - old) * (x - mean_slide + old - self.mean)
        self.mean = np.where(growing, mean_grow, mean_slide)
        self.m2 = np.where(growing, m2_grow, m2_slide)
        self.buffer[self.pos, self._cols] = x
        self.pos = (self.pos + 1) % self.length
        for c in np.flatnonzero(self.pos == 0):  # once per window: exact, so rounding cannot accumulate
            samples = self.buffer[: self.length[c], c]
            self.mean[c] = np.cumsum(samples)[-1] / self.length[c]
            self.m2[c] = np.cumsum(np.square(samples - self.mean[c]))[-1]
        return self.mean, np.sqrt(np.maximum(self.m2, 0.0) / np.minimum(self.count, self.length))


def window_statistics(signal: np.ndarray, length: int) -> tuple[np.ndarray, np.ndarray]:
    """Offline twin of :class:`RunningWindow` along the last axis: the mean and std after every
    sample over the last ``length`` samples (fewer at the start), as the online buffer sees them.

    Cumulative sums of the signal less its row mean (which keeps the cancellation in
    E[x^2] - E[x]^2 small for offset signals such as a mean shear)."""
    x = np.asarray(signal, float)
    ref = x.mean(axis=-1, keepdims=True)
    z = x - ref
    pad = np.zeros(x.shape[:-1] + (1,))
    c1 = np.concatenate([pad, np.cumsum(z, axis=-1)], axis=-1)
    c2 = np.concatenate([pad, np.cumsum(z * z, axis=-1)], axis=-1)
    idx = np.arange(1, x.shape[-1] + 1)
    lo = np.maximum(idx - length, 0)
    n = idx - lo
    mean_z = (c1[..., idx] - c1[..., lo]) / n
    var = np.maximum((c2[..., idx] - c2[..., lo]) / n - mean_z * mean_z, 0.0)
    return mean_z + ref, np.sqrt(var)
