"""Convergence statistics and their relative errors against hand-computed values."""

import numpy as np
import pytest

from tlac_core.analysis.convergence import outcome_standard_errors, outcome_terms, outcomes, relative_errors, statistics


def test_statistics_after_the_transient():
    t = np.arange(6) * 1.0
    x = np.array([[100.0, 100.0, 1.0, 3.0, 1.0, 3.0]])
    s = statistics(t, {"a": x}, transient=2.0, names=("a",))
    assert s[("a", "mean")][0] == 2.0 and s[("a", "std")][0] == 1.0 and s[("a", "max")][0] == 3.0
    with pytest.raises(ValueError):
        statistics(t, {"a": x}, transient=10.0, names=("a",))


def test_relative_errors_by_hand():
    ref = {("a", "mean"): np.array([10.0, 30.0]), ("a", "std"): np.array([1.0, 3.0]),
           ("a", "max"): np.array([20.0, 40.0]),
           ("b", "mean"): np.array([0.001, -0.001]), ("b", "std"): np.array([2.0, 2.0]),
           ("b", "max"): np.array([5.0, 5.0])}
    val = dict(ref)
    val[("a", "max")] = np.array([21.0, 39.0])  # set average unchanged (30), cases 5 % and 2.5 % off
    val[("a", "std")] = np.array([1.1, 3.1])  # set average 2 -> 2.1: 5 %; worst case 10 %
    val[("b", "mean")] = np.array([0.101, 0.099])  # near-zero mean: judged against the std (2): 5 %
    c = relative_errors(val, ref)
    assert c.set[("a", "max")] == 0.0 and c.worst_case[("a", "max")] == pytest.approx(0.05)
    assert c.set[("a", "std")] == pytest.approx(0.05) and c.worst_case[("a", "std")] == pytest.approx(0.1)
    assert c.set[("b", "mean")] == pytest.approx(0.05) and c.worst_case[("b", "mean")] == pytest.approx(0.05)
    assert c.set[("a", "mean")] == 0.0


def _paired_runs(rng, n_strata=6, per=3, n_t=50):
    """Baseline and TLAC channels of ``n_strata`` x ``per`` cases whose levels differ between strata
    far more than within them (as wind speeds do), and the cases' strata."""
    level = np.repeat(np.linspace(5e6, 1e7, n_strata), per)
    loss = np.repeat(np.linspace(0.0, 0.08, n_strata), per)  # the loss grows with the stratum's speed
    p_b = level[:, None] * (1.0 + 0.05 * rng.standard_normal((level.size, 1))) * np.ones(n_t)
    p_t = p_b * (1.0 - loss[:, None] * (1.0 + 0.2 * rng.standard_normal((level.size, 1))))
    active = (rng.random((level.size, n_t)) < rng.random((level.size, 1))).astype(float)
    m_b = np.repeat(np.linspace(1e8, 2e8, n_strata), per)[:, None] * (1.0 + 0.1 * rng.random((level.size, n_t)))
    m_t = m_b * (1.0 - 0.05 * rng.random((level.size, 1)))
    base = {"power_electrical": p_b, "tower_base_fa": m_b}
    tlac = {"power_electrical": p_t, "tower_base_fa": m_t, "tlac_active": active}
    return base, tlac, np.repeat(np.arange(n_strata), per)


def _stratified_se_of_mean(z, strata):
    """Hand formula: the plug-in (stratified bootstrap) standard error of the mean of z over all
    cases, sqrt(sum_h n_h var_h(z)) / n, var_h the within-stratum variance divided by n_h."""
    var = sum(np.sum(strata == h) * np.var(z[strata == h]) for h in np.unique(strata))
    return np.sqrt(var) / z.size


def test_outcome_terms_and_outcomes_by_hand():
    t = np.arange(4) >= 1  # the first sample is the transient
    base = {"power_electrical": np.array([[0.0, 10.0, 10.0, 10.0], [0.0, 20.0, 20.0, 20.0]]),
            "tower_base_fa": np.array([[9.0, 1.0, 4.0, 2.0], [9.0, 2.0, 6.0, 1.0]])}
    tlac = {"power_electrical": np.array([[0.0, 10.0, 7.0, 10.0], [0.0, 20.0, 20.0, 17.0]]),
            "tower_base_fa": np.array([[9.0, 1.0, 3.0, 2.0], [9.0, 2.0, 5.0, 1.0]]),
            "tlac_active": np.array([[1.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 1.0]])}
    out = outcomes(outcome_terms(base, tlac, t))
    assert out["energy_loss_pct"] == pytest.approx(100 * 6 / 90)  # 3 + 3 W lost of 90
    assert out["derated_pct"] == pytest.approx(100 / 3)
    assert out["tower_max_change_pct"] == pytest.approx(100 * (4 / 5 - 1))  # mean maxima 4 against 5


def test_outcome_standard_errors_match_the_stratified_formulas():
    rng = np.random.default_rng(7)
    base, tlac, strata = _paired_runs(rng)
    keep = np.ones(50, bool)
    terms = outcome_terms(base, tlac, keep)
    se = outcome_standard_errors(terms, strata, n_boot=40000, seed=3)
    p_b, p_t, derated, m_b, m_t = terms
    # a mean: exactly the formula (up to the resampling's own scatter, 1/sqrt(2 n_boot) = 0.4 %)
    assert se["derated_pct"] == pytest.approx(100 * _stratified_se_of_mean(derated, strata), rel=0.02)
    # a ratio of means: the delta method's linearisation, z = (num - ratio den) / mean(den)
    ratio = p_t.mean() / p_b.mean()
    z = (p_t - ratio * p_b) / p_b.mean()
    assert se["energy_loss_pct"] == pytest.approx(100 * _stratified_se_of_mean(z, strata), rel=0.05)
    ratio = m_t.mean() / m_b.mean()
    z = (m_t - ratio * m_b) / m_b.mean()
    assert se["tower_max_change_pct"] == pytest.approx(100 * _stratified_se_of_mean(z, strata), rel=0.05)
    # the levels' spread between strata is not sampling error: unstratified, the errors are far larger
    pooled = outcome_standard_errors(terms, np.zeros(strata.size), n_boot=4000, seed=3)
    assert pooled["energy_loss_pct"] > 1.5 * se["energy_loss_pct"]
    assert outcome_standard_errors(terms, strata, n_boot=500, seed=3) == outcome_standard_errors(
        terms, strata, n_boot=500, seed=3)
    with pytest.raises(ValueError, match="strata"):
        outcome_standard_errors(terms, strata[:-1])
