"""Extremes, plotting positions, Gumbel/GEV fits, the seed bootstrap and baseline/TLAC comparison."""

import numpy as np
import pytest
from analysis_synthetic import TIME, make_runs
from scipy import stats

from tlac_core.analysis import (
    Extremes,
    compare,
    exceedance,
    exceedance_curve,
    extremes,
    fit_extremes,
    plotting_positions,
    segment_table,
)
from tlac_core.schema import ConfigError

LOC, SCALE = 5.0e7, 4.0e6  # a tower-moment-like Gumbel [N m]


def test_plotting_positions():
    n = 9
    np.testing.assert_allclose(plotting_positions(n), np.arange(1, 10) / 10)
    np.testing.assert_allclose(plotting_positions(n, "gringorten"), (np.arange(1, 10) - 0.44) / 9.12)
    x = np.array([3.0, 9.0, 1.0, 7.0, 5.0])
    c = exceedance_curve(x, n_boot=0, plotting_position="gringorten")
    np.testing.assert_array_equal(c.values, [9.0, 7.0, 5.0, 3.0, 1.0])  # largest first
    np.testing.assert_allclose(c.probability, (np.arange(1, 6) - 0.44) / 5.12)
    with pytest.raises(ConfigError, match="plotting_position"):
        plotting_positions(3, "hazen")


def test_gumbel_fit_recovers_parameters_and_isf():
    x = stats.gumbel_r.rvs(LOC, SCALE, size=1000, random_state=np.random.default_rng(1))
    loc, scale = fit_extremes(x)
    # MLE standard errors at n = 1000: 1.05 beta / sqrt(n) = 0.033 beta (loc), 0.78 beta / sqrt(n) =
    # 0.025 beta (scale); 4 sigma tolerances
    assert loc == pytest.approx(LOC, abs=0.13 * SCALE)
    assert scale == pytest.approx(SCALE, rel=0.10)
    c = exceedance_curve(x, n_boot=0, probabilities=(0.1, 0.01))
    assert c.params == pytest.approx((loc, scale))
    np.testing.assert_allclose(c.target_loads, stats.gumbel_r.isf([0.1, 0.01], loc, scale), rtol=1e-12)
    np.testing.assert_allclose(c.fitted, stats.gumbel_r.isf(c.p_grid, loc, scale), rtol=1e-12)
    assert c.load_at(0.01) == pytest.approx(stats.gumbel_r.isf(0.01, loc, scale), rel=1e-12)
    assert np.all(np.isnan(c.band_lower)) and np.all(np.diff(c.p_grid) < 0)


def test_gev_fit_recovers_parameters():
    c_true = 0.1  # scipy's shape: xi = -0.1, a bounded upper tail
    x = stats.genextreme.rvs(c_true, LOC, SCALE, size=2000, random_state=np.random.default_rng(2))
    c, loc, scale = fit_extremes(x, "gev")
    # standard errors at n = 2000 (xi = -0.1): about 0.015 (shape), 0.025 beta (loc), 0.018 beta (scale)
    assert c == pytest.approx(c_true, abs=0.06)
    assert loc == pytest.approx(LOC, abs=0.1 * SCALE)
    assert scale == pytest.approx(SCALE, rel=0.08)
    curve = exceedance_curve(x, distribution="gev", groups=np.arange(x.size) % 10, n_boot=20, seed=3)
    assert curve.load_at(0.01) == pytest.approx(stats.genextreme.isf(0.01, c, loc, scale), rel=1e-9)
    assert np.all(curve.band_lower <= curve.band_upper)


def test_seed_bootstrap_band_covers_the_true_curve_and_is_reproducible():
    groups = np.repeat(np.arange(12), 18)  # 12 seeds x 18 segments = 216 blocks
    coverage = []
    for k in range(20):
        x = stats.gumbel_r.rvs(LOC, SCALE, size=groups.size, random_state=np.random.default_rng(100 + k))
        c = exceedance_curve(x, groups=groups, n_boot=100, seed=1, confidence=0.9)
        true = stats.gumbel_r.isf(c.p_grid, LOC, SCALE)
        coverage.append(np.mean((c.band_lower <= true) & (true <= c.band_upper)))
    # a 90 % band: over many data sets the true curve lies inside at ~90 % of (set, probability)
    # points; a single set is either mostly in or mostly out, so the check is on the average.
    assert 0.75 <= np.mean(coverage) <= 1.0
    assert np.median(coverage) > 0.9
    a = exceedance_curve(x, groups=groups, n_boot=50, seed=42)
    b = exceedance_curve(x, groups=groups, n_boot=50, seed=np.random.default_rng(42))
    other = exceedance_curve(x, groups=groups, n_boot=50, seed=43)
    np.testing.assert_array_equal(a.band_lower, b.band_lower)
    np.testing.assert_array_equal(a.target_upper, b.target_upper)
    assert not np.array_equal(a.band_upper, other.band_upper)
    assert np.all(a.target_lower <= a.target_loads) and np.all(a.target_loads <= a.target_upper)


def test_bootstrap_resamples_whole_seeds():
    # two seeds, each with identical values: a resample holds whole seeds, so every resample is
    # seed A twice, B twice, or A + B; the band's edges are then fits to those three samples.
    x = np.r_[np.full(5, 1.0) + np.arange(5) * 0.1, np.full(5, 3.0) + np.arange(5) * 0.1]
    g = np.repeat([7, 9], 5)
    c = exceedance_curve(x, groups=g, n_boot=200, seed=0, probabilities=(0.1,))
    fits = [stats.gumbel_r.isf(0.1, *fit_extremes(s)) for s in (x[:5], x[5:], x)]
    assert c.target_lower[0] == pytest.approx(min(fits), rel=1e-9)
    assert c.target_upper[0] == pytest.approx(max(fits), rel=1e-9)
    assert c.n_groups == 2


def _runs(scale=1.0):
    rng = np.random.default_rng(8)
    specs = [(m, 12.0, s, 0.0) for m in ("NTM", "ETM") for s in range(1, 4)]
    n = len(specs)
    ch = {name: scale * rng.gumbel(1e7, 1e6, (n, TIME.size)) for name in
          ("tower_base_fa", "blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3", "shaft_resultant")}
    return make_runs(ch, specs)


def test_extremes_per_segment_and_per_run():
    runs = _runs()
    table = segment_table(runs)
    seg = extremes(runs)
    assert seg.channels == ("tower_base_fa", "blade_root_moop", "shaft_resultant") and len(seg.table) == 36
    np.testing.assert_array_equal(seg.values("tower_base_fa"), table["tower_base_fa_max"])
    blades = np.max([table[f"blade_root_moop_{b}_max"] for b in (1, 2, 3)], axis=0)
    np.testing.assert_array_equal(seg.values("blade_root_moop"), blades)
    run = extremes(runs, per="run")
    assert len(run.table) == 6 and (run.table["duration"] == 600.0).all()
    post = TIME >= 100 - 1e-9
    by_run = runs["shaft_resultant"][:, post][:, :-1].max(axis=1)  # the 6000 samples of the six segments
    np.testing.assert_array_equal(run.values("shaft_resultant"), by_run)
    etm = Extremes(seg.table[seg.table["model"] == "ETM"], seg.channels, "segment")
    curves = exceedance(etm, n_boot=20)
    assert set(curves) == set(seg.channels) and curves["tower_base_fa"].n_groups == 3
    with pytest.raises(ConfigError, match="per"):
        extremes(runs, per="hour")
    with pytest.raises(ConfigError, match="channels"):
        extremes(runs, channels=("thrust",))


def test_compare_gives_relative_change():
    base, tlac = extremes(_runs()), extremes(_runs(scale=0.9))  # TLAC: every load 10 % lower
    out = compare(base, tlac, probabilities=(0.1, 0.01))
    assert len(out) == 6 and set(out["probability"]) == {0.1, 0.01}
    # Gumbel MLE is scale-equivariant: the fitted quantiles scale with the data
    np.testing.assert_allclose(out["change_percent"], -10.0, atol=1e-6)
    np.testing.assert_allclose(out["tlac"], 0.9 * out["baseline"], rtol=1e-8)
    curves = compare(exceedance(base, n_boot=0), exceedance(tlac, n_boot=0))
    np.testing.assert_allclose(curves["change_percent"], out["change_percent"], rtol=1e-9)


def test_bad_input_raises_config_error():
    x = stats.gumbel_r.rvs(size=50, random_state=np.random.default_rng(0))
    with pytest.raises(ConfigError, match="probabilities"):
        exceedance_curve(x, probabilities=(0.1, 1.0), n_boot=0)
    with pytest.raises(ConfigError, match="values"):
        exceedance_curve([1.0, np.nan, 2.0, 3.0])
    with pytest.raises(ConfigError, match="values"):
        fit_extremes([2.0, 2.0, 2.0])
    with pytest.raises(ConfigError, match="distribution"):
        fit_extremes(x, "weibull")
    with pytest.raises(ConfigError, match="groups"):
        exceedance_curve(x, groups=np.zeros(50), n_boot=10)
    with pytest.raises(ConfigError, match="p"):
        exceedance_curve(x, n_boot=0).load_at(-0.1)
