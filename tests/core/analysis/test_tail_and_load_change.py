"""Tail fits and goodness of fit, the empirical quantile, the 2/n warning, and the paired-seed
bootstrap of a load change (coverage on synthetic data with a known effect)."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tlac_core.analysis.exceedance import Extremes
from tlac_core.analysis.load_change import evaluate_loads, paired_blocks, paired_change
from tlac_core.analysis.tail import (
    better_fit,
    empirical_load_at,
    fit_tails,
    qq_table,
    refit,
    resolution_warning,
)
from tlac_core.schema import ConfigError

LOC, SCALE = 5.0e7, 4.0e6  # a tower-moment-like Gumbel [N m]


def test_fits_recover_known_parameters_and_the_better_fit():
    rng = np.random.default_rng(11)
    x = stats.gumbel_r.rvs(LOC, SCALE, size=2000, random_state=rng)
    f = fit_tails(x)
    # MLE standard errors at n = 2000: 0.023 beta (loc), 0.017 beta (scale); 4 sigma
    assert f["gumbel"].params[0] == pytest.approx(LOC, abs=0.1 * SCALE)
    assert f["gumbel"].params[1] == pytest.approx(SCALE, rel=0.07)
    # scipy's own Anderson-Darling test of a Gumbel fit gives the same A^2
    a2 = stats.anderson(x, "gumbel_r", method="interpolate").statistic
    assert f["gumbel"].anderson_darling == pytest.approx(a2, rel=1e-3)
    # GEV data with a heavy tail (xi = +0.25, scipy c = -0.25): GEV recovers it and wins on AIC
    y = stats.genextreme.rvs(-0.25, LOC, SCALE, size=2000, random_state=rng)
    g = fit_tails(y)
    assert g["gev"].params[0] == pytest.approx(-0.25, abs=0.06)
    assert g["gev"].params[1] == pytest.approx(LOC, abs=0.12 * SCALE)
    assert g["gev"].params[2] == pytest.approx(SCALE, rel=0.08)
    assert better_fit(g) == "gev" and g["gev"].anderson_darling < g["gumbel"].anderson_darling
    # on Gumbel data the nested GEV wins AIC only when 2 dlnL > 2: chi2(1) tail = 15.7 %
    picks = [better_fit(fit_tails(stats.gumbel_r.rvs(LOC, SCALE, size=200, random_state=rng)))
             for _ in range(60)]
    assert 0.02 <= np.mean(np.array(picks) == "gev") <= 0.35
    q = qq_table(y, g)
    assert q["empirical"][0] == y.max() and q["probability"][0] == pytest.approx(1 / 2001)


def test_warm_started_refit_is_the_same_maximum_likelihood_fit():
    rng = np.random.default_rng(5)
    x = stats.genextreme.rvs(0.1, LOC, SCALE, size=300, random_state=rng)
    start = fit_tails(x)["gev"].params
    sub = x[rng.integers(0, x.size, x.size)]
    mine = refit(sub, "gev", start)
    mu, sd = sub.mean(), sub.std()  # scipy's optimiser needs the sample standardised
    c, loc, scale = stats.genextreme.fit((sub - mu) / sd)
    scipy_fit = (c, mu + sd * loc, sd * scale)
    ll = [np.sum(stats.genextreme.logpdf(sub, *p)) for p in (mine, scipy_fit)]
    assert ll[0] >= ll[1] - 1e-6  # at least as likely as scipy's own optimum
    np.testing.assert_allclose(stats.genextreme.isf(0.01, *mine), stats.genextreme.isf(0.01, *scipy_fit), rtol=2e-3)


def test_empirical_quantile_by_hand_and_the_warning_below_two_over_n():
    x = np.arange(1.0, 10.0)  # 9 values: the i-th largest at p = i / 10
    assert empirical_load_at(x, 0.1) == 9.0
    assert empirical_load_at(x, 0.15) == pytest.approx(8.5)
    assert empirical_load_at(x, 0.5) == pytest.approx(5.0)
    assert resolution_warning(0.01, 216) is None  # 2/216 = 0.00926
    assert "below 2/n" in resolution_warning(0.009, 216)
    assert resolution_warning(0.01, 108) is not None
    ch = paired_change(np.arange(108.0), np.arange(108.0) * 0.9, np.arange(108) % 6, (0.1, 0.01), "empirical",
                       n_boot=0)
    assert len(ch.warnings) == 1 and "p = 0.01" in ch.warnings[0]


def _synthetic(rng, n_seeds=12, per_seed=18, rho=0.8):
    """Paired block maxima: baseline Gumbel(50, 4), TLAC Gumbel(48, 3.6), joined by a Gaussian
    copula (correlation rho): the marginals, so the true change, are exact."""
    n = n_seeds * per_seed
    z1 = rng.standard_normal(n)
    z2 = rho * z1 + np.sqrt(1 - rho ** 2) * rng.standard_normal(n)
    base = stats.gumbel_r.ppf(stats.norm.cdf(z1), 50.0, 4.0)
    tlac = stats.gumbel_r.ppf(stats.norm.cdf(z2), 48.0, 3.6)
    return base, tlac, np.repeat(np.arange(n_seeds), per_seed)


def _true_change(p):
    return 100 * (stats.gumbel_r.isf(p, 48.0, 3.6) / stats.gumbel_r.isf(p, 50.0, 4.0) - 1)


def _coverage(estimator, p, reps, n_boot):
    rng = np.random.default_rng(2024)
    hits, widths = [], []
    truth = _true_change(p)
    for r in range(reps):
        b, t, g = _synthetic(rng)
        ch = paired_change(b, t, g, (p,), estimator, n_boot=n_boot, seed=r)
        hits.append(ch.ci_low[0] <= truth <= ch.ci_high[0])
        widths.append(ch.ci_high[0] - ch.ci_low[0])
    print(f"{estimator} p={p}: coverage {np.mean(hits):.3f}, median width {np.median(widths):.2f} %")
    return np.mean(hits), np.median(widths)


def test_paired_bootstrap_covers_the_true_change_at_its_nominal_rate():
    cov, width = _coverage("empirical", 0.1, reps=150, n_boot=200)
    # nominal 90 %; binomial sd at 150 repetitions 2.4 %; a percentile bootstrap over 12
    # clusters runs a little narrow, so a slightly wider lower margin
    assert 0.82 <= cov <= 0.97, cov
    assert width < 6.0  # pairing: the interval is narrower than the change's scale


@pytest.mark.slow
def test_paired_bootstrap_coverage_with_the_gumbel_fit():
    cov, _ = _coverage("gumbel", 0.01, reps=80, n_boot=100)
    assert 0.80 <= cov <= 0.98, cov


def _extremes(values, seeds, models):
    n = len(values)
    table = pd.DataFrame({"model": models, "wind_speed": 10.0, "seed": seeds, "direction_deg": 0.0,
                          "segment": np.arange(n), "tower_base_fa": values})
    return Extremes(table=table, channels=("tower_base_fa",), per="segment")


def test_evaluate_per_dlc_and_pooled():
    rng = np.random.default_rng(3)
    b, t, g = _synthetic(rng)
    models = np.where(np.arange(b.size) % 2 == 0, "NTM", "ETM")
    eb, et = _extremes(b, g, models), _extremes(t, g, models)
    order = rng.permutation(b.size)  # pairing is by key, not by row order
    et = Extremes(et.table.iloc[order].reset_index(drop=True), et.channels, et.per)
    xb, xt, seeds = paired_blocks(eb, et, "tower_base_fa", "ETM")
    np.testing.assert_array_equal(xb, b[1::2])
    np.testing.assert_array_equal(xt, t[1::2])
    ev = evaluate_loads(eb, et, (0.1, 0.01), n_boot=30, seed=0)
    assert set(ev) == {"pooled", "ntm", "etm"}
    e = ev["pooled"]["tower_base_fa"]
    assert e.chosen in ("gumbel", "gev") and e.fitted.estimator == e.chosen
    assert e.fitted.n_blocks == b.size and ev["ntm"]["tower_base_fa"].fitted.n_blocks == b.size // 2
    # the TLAC sample is lower throughout: every interval excludes zero
    assert np.all(e.fitted.change_pct < 0) and np.all(e.fitted.excludes_zero)
    with pytest.raises(ConfigError, match="tlac"):
        paired_blocks(eb, _extremes(t[:-1], g[:-1], models[:-1]), "tower_base_fa")


def test_identical_runs_change_nothing():
    rng = np.random.default_rng(4)
    b, _, g = _synthetic(rng)
    ch = paired_change(b, b, g, (0.1, 0.01), "gev", n_boot=20)
    np.testing.assert_allclose(ch.change_pct, 0.0, atol=1e-9)
    np.testing.assert_allclose([ch.ci_low, ch.ci_high], 0.0, atol=1e-6)
    assert not ch.excludes_zero.any()
