"""Discrete filters and buffers against their analytic responses."""

import math

import numpy as np
import pytest

from tlac_core.control import filters


@pytest.mark.parametrize("damping, gain_db", [(1 / math.sqrt(2), -10 * math.log10(2)), (0.7, 20 * math.log10(1 / 1.4))])
def test_lowpass2_gain_at_its_frequency(damping, gain_db):
    """Analogue |H(j w_n)| = 1 / (2 zeta); the pre-warped bilinear filter keeps it exactly."""
    lp = filters.lowpass2(0.08, damping, 0.05)
    g = abs(lp.response(0.08, 0.05))
    assert 20 * math.log10(g) == pytest.approx(gain_db, abs=1e-9)
    assert lp.dc_gain == pytest.approx(1.0)


def test_lowpass2_time_domain_matches_the_response():
    dt, f = 0.05, 0.2
    lp = filters.lowpass2(0.5, 0.7, dt, 1)
    t = np.arange(0, 200, dt)
    y = np.array([lp.step(np.array([math.sin(2 * math.pi * f * tk)]))[0] for tk in t])
    amp = np.abs(y[len(t) // 2:]).max()
    assert amp == pytest.approx(abs(lp.response(f, dt)), rel=2e-3)


def test_notch_removes_its_frequency():
    n = filters.notch(1.8, 0.2, 0.02)
    assert abs(n.response(1.8, 0.02)) < 1e-9
    assert abs(n.response(0.05, 0.02)) == pytest.approx(1.0, abs=0.01)


def test_reset_starts_in_steady_state():
    lp = filters.lowpass2(0.4, 0.7, 0.05, 3)
    lp.reset(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(lp.step(np.array([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0], rtol=1e-12)


def test_first_order_lowpass_is_exact_for_a_step():
    f = filters.LowPass1(2.0, 0.1, 1)
    for _ in range(10):
        y = f.step(np.array([1.0]))
    assert y[0] == pytest.approx(1 - math.exp(-1.0 / 2.0), rel=1e-12)


def test_rate_limiter():
    r = filters.RateLimiter(np.array([0.1, 1.0]), 0.5, 2)
    y = r.step(np.array([1.0, 1.0]))
    np.testing.assert_allclose(y, [0.05, 0.5])


def test_running_window_equals_numpy_at_every_step():
    rng = np.random.default_rng(3)
    x = rng.normal(0.02, 0.01, (5000, 4))
    w = filters.RunningWindow(600, 4)
    for k in range(x.shape[0]):
        mean, std = w.step(x[k])
        seg = x[max(0, k - 599): k + 1]
        np.testing.assert_allclose(mean, seg.mean(axis=0), rtol=0, atol=1e-14)
        np.testing.assert_allclose(std, seg.std(axis=0), rtol=0, atol=1e-12)
    assert w.full
    off_mean, off_std = filters.window_statistics(x.T, 600)
    np.testing.assert_allclose(off_mean[:, -1], mean, atol=1e-13)
    np.testing.assert_allclose(off_std[:, 100], x[:101].std(axis=0), atol=1e-12)


def test_running_windows_per_case_lengths_equal_numpy_over_each_window():
    rng = np.random.default_rng(4)
    lengths = np.array([3, 600, 250, 600, 1])
    x = rng.normal(0.02, 0.01, (1500, lengths.size))
    w = filters.RunningWindows(lengths, lengths.size)
    for k in range(x.shape[0]):
        mean, std = w.step(x[k])
        for c, n in enumerate(lengths):
            seg = x[max(0, k - n + 1): k + 1, c]
            assert abs(mean[c] - seg.mean()) <= 1e-14 and abs(std[c] - seg.std()) <= 1e-12, (k, c)
        np.testing.assert_array_equal(w.full, k + 1 >= lengths)


def test_settled_run_is_reset_then_step_and_scipys_lfilter_from_steady_state():
    """The offline twin used by the detector: bit for bit the online filter (reset on the first
    sample, one step per sample), and scipy's lfilter started in steady state within rounding."""
    from scipy import signal

    rng = np.random.default_rng(3)
    x = rng.standard_normal((4, 2000)).cumsum(axis=1) + 10.0
    f = filters.lowpass2(0.08, 0.7, 0.05)
    y = f.settled_run(x)
    online = filters.lowpass2(0.08, 0.7, 0.05, 4)
    online.reset(x[:, 0])
    assert np.array_equal(y, np.stack([online.step(x[:, k]) for k in range(x.shape[1])], axis=1))
    b, a = np.array([f.b0, f.b1, f.b2]), np.array([1.0, f.a1, f.a2])
    expected, _ = signal.lfilter(b, a, x, axis=-1, zi=signal.lfilter_zi(b, a)[None, :] * x[:, :1])
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-13 * np.abs(x).max())
    assert f.settled_run(x[0]).shape == (2000,) and np.array_equal(f.settled_run(x[0]), y[0])
    assert f.settled_run(np.empty((3, 0))).shape == (3, 0)  # nothing to filter, nothing read


def test_settled_run_of_stacked_channels_equals_each_channel_alone():
    """The detector filters its three estimates in one call, stacked on a leading axis."""
    rng = np.random.default_rng(5)
    x = rng.standard_normal((3, 4, 500)).cumsum(axis=-1)
    f = filters.lowpass2(0.1, 0.7, 0.1)
    y = f.settled_run(x)
    assert y.shape == x.shape
    for k in range(3):
        assert np.array_equal(y[k], f.settled_run(x[k]))


def test_rate_limited_is_the_online_rate_limiter_stepped_from_its_start():
    """Bit for bit RateLimiter.step from ``start``, each case on its own (steps in both
    directions, moves smaller than the limit passed unchanged)."""
    rng = np.random.default_rng(6)
    demand = np.clip(1.0 - np.abs(rng.standard_normal((5, 800)).cumsum(axis=1)) * 0.01, 0.6, 1.0)
    demand[2, 300:] = 0.6  # a step larger than the limit
    y = filters.rate_limited(demand, 0.02 * 0.1)
    online = filters.RateLimiter(0.02, 0.1, 5)
    online.reset(1.0)
    assert np.array_equal(y, np.stack([online.step(demand[:, k]).copy() for k in range(demand.shape[1])], axis=1))
    assert np.abs(np.diff(y[2])).max() <= 0.002 + 1e-15 and y[2, -1] == 0.6
    assert filters.rate_limited(demand[0], 0.002).shape == (800,)
