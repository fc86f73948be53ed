"""Estimation coherence against analytic coherences of synthetic signals, and the 0.5 crossing."""

import math

import numpy as np
import pytest
from analysis_synthetic import TIME, make_runs
from scipy import optimize, signal

from tlac_core.analysis import crossing_frequency, estimation_coherence
from tlac_core.schema import ConfigError

N_CASES = 24
SPECS = [("NTM", 12.0, i, 0.0) for i in range(N_CASES)]


def test_common_white_signal_plus_independent_noise():
    # x = s + n1, y = s + n2 (white, independent): C = ss^4 / ((ss^2 + s1^2)(ss^2 + s2^2)) at all f
    rng = np.random.default_rng(11)
    shape = (N_CASES, TIME.size)
    s, t = rng.normal(0, 1.0, shape), rng.normal(0, 2.0, shape)
    ch = {"u_eff": s + rng.normal(0, 0.5, shape), "est_u_eff": s + rng.normal(0, 1.0, shape),
          "delta_v": t + rng.normal(0, 1.0, shape), "est_delta_v": t + rng.normal(0, 1.0, shape)}
    pairs = (("u_eff", "est_u_eff"), ("delta_v", "est_delta_v"))
    res = estimation_coherence(make_runs(ch, SPECS), pairs=pairs)
    expected = {"u_eff": 1.0 / (1.25 * 2.0), "delta_v": 16.0 / (5.0 * 5.0)}  # 0.40 and 0.64
    assert np.isnan(res.coherence["u_eff"][0]) and res.freq[0] == 0
    assert res.freq[1] == pytest.approx(10.0 / 1024) and res.freq[-1] == pytest.approx(5.0)
    for name, c in expected.items():
        est = res.coherence[name][1:]
        # 24 cases x 10 Hann windows (50 % overlap) ~ n = 240 averages per bin: the estimate's std
        # is about sqrt(2 C (1 - C)^2 / n) = 0.035 (C = 0.4) and its bias (1 - C)^2 / n < 0.002;
        # the mean over 512 bins is then good to ~0.01, and no bin strays more than ~6 sigma.
        assert est.mean() == pytest.approx(c, abs=0.015)
        assert np.abs(est - c).max() < 0.2
    assert res.crossing["u_eff"] == pytest.approx(res.freq[1])  # 0.40: below 0.5 from the first bin
    assert res.crossing["delta_v"] is None  # 0.64 is 5 sigma above 0.5: never falls to it
    assert res.per_case["u_eff"].shape == (N_CASES, res.freq.size)


def test_per_case_curves_are_scipy_coherence_of_each_case():
    rng = np.random.default_rng(3)
    shape = (3, TIME.size)
    s = rng.normal(size=shape)
    ch = {"u_eff": s + rng.normal(size=shape), "est_u_eff": s + rng.normal(size=shape)}
    runs = make_runs(ch, SPECS[:3])
    res = estimation_coherence(runs, pairs=(("u_eff", "est_u_eff"),), nperseg=512)
    for i in range(3):
        f, c = signal.coherence(runs["u_eff"][i, 1000:], runs["est_u_eff"][i, 1000:], fs=10.0, nperseg=512)
        np.testing.assert_allclose(res.freq, f)
        np.testing.assert_allclose(res.per_case["u_eff"][i, 1:], c[1:], rtol=1e-10)


def test_low_passed_common_signal_crosses_half_where_computed():
    # s = 4th-order Butterworth(0.06 Hz) of unit white noise; x = s + n1, y = s + n2 with white noises of
    # variance sn2: C(f) = (S/(S+N))^2 with S/N = |H(f)|^2 / sn2, so C = 0.5 where |H|^2 = (1 + sqrt 2) sn2.
    sos = signal.butter(4, 0.06, fs=10.0, output="sos")

    def h2(f):
        return float(np.abs(signal.sosfreqz(sos, worN=[f], fs=10.0)[1][0]) ** 2)

    sn2 = h2(0.09) / (1.0 + math.sqrt(2.0))
    f_half = optimize.brentq(lambda f: (h2(f) / (h2(f) + sn2)) ** 2 - 0.5, 0.02, 0.3)
    assert f_half == pytest.approx(0.09)
    rng = np.random.default_rng(5)
    shape = (N_CASES, TIME.size)
    s = signal.sosfilt(sos, rng.normal(size=(N_CASES, TIME.size + 2000)), axis=1)[:, 2000:]  # settled
    runs = make_runs({"delta_h": s + math.sqrt(sn2) * rng.normal(size=shape),
                      "est_delta_h": s + math.sqrt(sn2) * rng.normal(size=shape)}, SPECS)
    res = estimation_coherence(runs, pairs=(("delta_h", "est_delta_h"),))
    # Tolerance: half a bin (0.0049 Hz). Repeated draws scatter by ~0.0013 Hz; the Hann window's
    # smoothing of the steep spectrum biases the crossing up by ~0.002 Hz.
    assert res.crossing["delta_h"] == pytest.approx(f_half, abs=0.5 * 10.0 / 1024)
    low = res.coherence["delta_h"][(res.freq > 0) & (res.freq < 0.04)]
    assert np.all(low > 0.9)  # S/N ~ 60 there: C ~ 0.97


def test_crossing_finder_interpolates_and_reports_no_crossing():
    f = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    assert crossing_frequency(f, [np.nan, 0.9, 0.7, 0.3, 0.8]) == pytest.approx(0.25)  # 0.2 + 0.1 * 0.2/0.4
    # exactly at a bin; the 0 Hz bin is ignored
    assert crossing_frequency(f, [1.0, 0.9, 0.5, 0.3, 0.2]) == pytest.approx(0.2)
    assert crossing_frequency(f, [np.nan, 0.9, 0.8, 0.7, 0.6]) is None
    # starts below the level: the first bin's frequency (an upper bound of the crossing)
    assert crossing_frequency(f, [np.nan, 0.4, 0.3, 0.2, 0.1]) == pytest.approx(0.1)
    assert crossing_frequency(f, [np.nan, 0.9, 0.8, 0.7, 0.6], level=0.75) == pytest.approx(0.25)
    with pytest.raises(ConfigError, match="level"):
        crossing_frequency(f, [1, 1, 1, 1, 1], level=1.5)
    with pytest.raises(ConfigError, match="coh"):
        crossing_frequency(f, [1, 1, 1])


def test_bad_input_raises_config_error():
    rng = np.random.default_rng(0)
    runs = make_runs({"u_eff": rng.normal(size=(2, TIME.size)), "est_u_eff": rng.normal(size=(2, TIME.size))},
                     SPECS[:2])
    with pytest.raises(ConfigError, match="pairs"):
        estimation_coherence(runs)  # delta_v missing
    with pytest.raises(ConfigError, match="nperseg"):
        estimation_coherence(runs, pairs=(("u_eff", "est_u_eff"),), nperseg=100000)
    bad = runs.channels["u_eff"].copy()
    bad[1, 2000] = np.inf
    with pytest.raises(ConfigError, match="u_eff"):
        estimation_coherence(make_runs({"u_eff": bad, "est_u_eff": runs["est_u_eff"]}, SPECS[:2]),
                             pairs=(("u_eff", "est_u_eff"),))
