"""ROC AUC of ETM vs NTM segment statistics against known distributions and hand counts."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tlac_core.analysis import roc_auc, separation
from tlac_core.schema import ConfigError


def test_shifted_normals_give_phi_of_d_over_sqrt2():
    rng = np.random.default_rng(4)
    for d in (0.5, 1.0, 2.0):
        ntm, etm = rng.normal(0, 1, 3000), rng.normal(d, 1, 3000)
        # X_ETM - X_NTM ~ N(d, 2): P(> 0) = Phi(d / sqrt 2); the estimate's std is < 0.01 at n = 3000
        assert roc_auc(ntm, etm) == pytest.approx(stats.norm.cdf(d / math.sqrt(2)), abs=0.03)
    assert roc_auc(etm, ntm) == pytest.approx(1 - roc_auc(ntm, etm))


def test_identical_samples_and_ties_count_half():
    x = np.array([3.0, 1.0, 2.0, 2.0])
    assert roc_auc(x, x) == 0.5
    # etm 2 beats 1, ties 2, loses to 3 -> 1.5; etm 3 -> 2.5; etm 4 -> 3: 7 / 9
    assert roc_auc([1, 2, 3], [2, 3, 4]) == pytest.approx(7 / 9)
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 5, 40), rng.integers(1, 6, 30)
    brute = np.mean((b[:, None] > a[None, :]) + 0.5 * (b[:, None] == a[None, :]))
    assert roc_auc(a, b) == pytest.approx(brute, abs=1e-12)
    assert math.isnan(roc_auc([], [1.0])) and math.isnan(roc_auc([1.0, np.nan], [np.nan]))


def _table():
    rng = np.random.default_rng(9)
    rows = []
    for v, models in ((10.0, ("NTM", "ETM")), (12.0, ("NTM", "ETM")), (14.0, ("NTM",))):
        for model in models:
            for seg in range(30):
                shift = 1.0 if model == "ETM" else 0.0
                rows.append(dict(model=model, wind_speed=v, seed=seg % 6, case=seg // 6, segment=seg % 6,
                                 direction_deg=0.0, label="x", I_eff=0.1 + rng.normal(0, 0.01),
                                 delta_mean=shift * 0.01 + rng.normal(0.03, 0.002),
                                 delta_std=0.01 + shift * 0.001 * (v == 12.0),
                                 est_I_eff=np.nan, est_delta_mean=shift + rng.normal(), est_delta_std=1.0))
    return pd.DataFrame(rows)


def test_separation_per_wind_speed():
    res = separation(_table())
    t = res.table.set_index(["statistic", "wind_speed"])
    assert len(res.table) == 9 and set(t.index.get_level_values(1)) == {10.0, 12.0, 14.0}
    assert t.loc[("delta_mean", 10.0), "auc"] == 1.0  # shift 5 sigma: all ETM above all NTM
    assert t.loc[("delta_std", 10.0), "auc"] == 0.5  # all equal: every pair a tie
    assert t.loc[("delta_std", 12.0), "auc"] == 1.0
    assert math.isnan(t.loc[("I_eff", 14.0), "auc"]) and t.loc[("I_eff", 14.0), "n_etm"] == 0
    assert t.loc[("I_eff", 12.0), "n_ntm"] == 30 and t.loc[("I_eff", 12.0), "n_etm"] == 30
    assert t.loc[("delta_std", 12.0), "median_etm"] == pytest.approx(0.011)
    vals = res.values
    assert len(vals) == 3 * 150 and set(vals["model"]) == {"NTM", "ETM"}
    sel = vals[(vals["statistic"] == "delta_mean") & (vals["wind_speed"] == 12.0) & (vals["model"] == "ETM")]
    tab = _table()
    expected = tab.loc[(tab["wind_speed"] == 12.0) & (tab["model"] == "ETM"), "delta_mean"]
    np.testing.assert_allclose(np.sort(sel["value"]), np.sort(expected))
    assert res.auc("delta_mean", 10.0) == 1.0


def test_estimated_variant_and_bad_input():
    res = separation(_table(), statistics=("delta_mean", "delta_std"), estimated=True)
    assert set(res.table["column"]) == {"est_delta_mean", "est_delta_std"}
    with pytest.raises(ConfigError, match="est_I_eff"):
        separation(_table(), estimated=True)  # the estimated I_eff column is all NaN
    with pytest.raises(ConfigError, match="statistics"):
        separation(_table(), statistics=("power",))
    with pytest.raises(ConfigError, match="segments"):
        separation(pd.DataFrame())
