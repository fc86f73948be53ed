"""Thresholds and the instant replay on synthetic estimator signals with known statistics."""

import numpy as np
import pandas as pd
import pytest

from tlac_core.analysis.detector import detector_statistics, filtered_estimates
from tlac_core.analysis.energy import wind_speed_bins
from tlac_core.analysis.replay import replay
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.thresholds import compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError


def _runs(shears, speeds, models, duration=200.0, dt=0.1, power=8e6):
    """Cases with a constant estimated wind speed and a constant vertical shear each."""
    t = np.arange(0, duration + 1e-9, dt)
    n = len(shears)
    ch = {
        "est_u_eff": np.repeat(np.asarray(speeds, float)[:, None], t.size, 1),
        "est_delta_v": np.repeat(np.asarray(shears, float)[:, None], t.size, 1),
        "est_delta_h": np.zeros((n, t.size)),
        "power_electrical": np.full((n, t.size), power),
    }
    rows = [{"model": m, "dlc": "1.2" if m == "NTM" else "1.3", "wind_speed": u, "seed": i, "direction_deg": 0.0,
             "turbulence_class": "A", "transient": 50.0, "label": f"c{i}"}
            for i, (u, m) in enumerate(zip(speeds, models, strict=True))]
    return RunData(t, ch, pd.DataFrame(rows), {})


def test_quantile_per_bin_is_right():
    """Constant shears give running means equal to the shear, stds of zero: the q-quantile per
    bin is the quantile of the cases' shears (each case contributes the same sample count)."""
    rng = np.random.default_rng(1)
    s10, s14 = rng.uniform(0.01, 0.03, 40), rng.normal(0.04, 0.005, 40)
    runs = _runs(np.concatenate([s10, s14]), [10.0] * 40 + [14.0] * 40, ["NTM", "ETM"] * 40)
    params = TlacParams(quantile=0.8, t_bs=30.0, t_bl=100.0)
    res = compute_thresholds(runs, params, cutoff=0.1)
    assert res.table.wind_speeds == (10.0, 14.0)
    assert res.table.mean[0] == pytest.approx(np.quantile(s10, 0.8), abs=1e-12)
    assert res.table.mean[1] == pytest.approx(np.quantile(s14, 0.8), abs=1e-12)
    assert max(res.table.std) < 1e-10
    ntm = compute_thresholds(runs, params.replace(population="ntm"), cutoff=0.1)
    assert ntm.table.mean[0] == pytest.approx(np.quantile(s10[0::2], 0.8), abs=1e-12)
    # every post-transient sample with a full buffer is counted once
    per_case = int(np.sum(runs.time >= 50.0))
    assert res.counts.tolist() == [40 * per_case, 40 * per_case]


def test_bin_edges_and_empty_selection():
    np.testing.assert_allclose(wind_speed_bins(np.array([10.0, 12.0, 14.0])), [9.0, 11.0, 13.0, 15.0])
    np.testing.assert_allclose(wind_speed_bins([12.0]), [11.0, 13.0])
    runs = _runs([0.02], [12.0], ["ETM"])
    with pytest.raises(ConfigError, match="population"):
        compute_thresholds(runs, TlacParams(population="ntm", t_bs=30.0, t_bl=100.0), cutoff=0.1)


def test_replay_triggers_where_the_statistic_exceeds_and_costs_what_it_cuts():
    runs = _runs([0.01, 0.05, 0.05], [12.0, 12.0, 20.0], ["NTM", "ETM", "ETM"])
    params = TlacParams(t_bs=30.0, t_bl=100.0, p_lim=0.8, ub_mode="absolute", ub_mean=0.04, ub_std=0.02,
                        statistics="mean", rate_limit=10.0, long_buffer=False)
    thr = compute_thresholds(runs.select([True, False, False]), params, cutoff=0.1).table  # threshold 0.01
    res = replay(runs, params, thr, cutoff=0.1, rated_power=10e6)
    assert np.isnan(res.first_trigger[0])  # at the threshold: P_sp = 1
    assert res.first_trigger[1] == pytest.approx(50.0)  # above the upper bound: p_lim from the start
    assert np.isnan(res.first_trigger[2])  # outside the wind-speed band
    after = runs.time >= 50.0
    np.testing.assert_allclose(res.power_setpoint[1, after], 0.8)
    # the baseline made 8 MW, the set-point allows 8 MW: nothing is cut
    assert res.energy_cost[1] == pytest.approx(0.0, abs=1e-6)
    assert res.by_dlc["etm"]["derated_fraction"] == pytest.approx(0.5, abs=0.01)


def test_detector_filter_starts_in_steady_state():
    runs = _runs([0.02], [12.0], ["NTM"])
    st = detector_statistics(runs, cutoff=0.08, t_bs=30.0, t_bl=100.0)
    np.testing.assert_allclose(st.delta, 0.02, rtol=1e-12)
    np.testing.assert_allclose(st.u_f, 12.0, rtol=1e-12)


def test_statistics_from_shared_filtered_estimates_equal_their_own_and_check_the_shape():
    """Sets with the same cut-off share the low-passed estimates (app, sweep): the statistics are
    the same as computed alone; estimates of other runs are refused before any work."""
    rng = np.random.default_rng(7)
    runs = _runs([0.02, 0.05, 0.01], [8.0, 12.0, 16.0], ["NTM", "ETM", "NTM"])
    runs = RunData(runs.time, {k: v + rng.normal(0, 0.01, v.shape) for k, v in runs.channels.items()},
                   runs.cases, {})
    shared = filtered_estimates(runs, 0.08)
    assert shared.shape == (3, 3, runs.time.size)
    for t_bs in (10.0, 30.0):
        alone, from_shared = (detector_statistics(runs, 0.08, t_bs, 100.0, filtered=f) for f in (None, shared))
        for name in ("u_f", "delta", "mean", "std", "long_mean", "long_std"):
            assert np.array_equal(getattr(alone, name), getattr(from_shared, name)), name
    with pytest.raises(ConfigError, match="filtered"):
        detector_statistics(runs, 0.08, 30.0, 100.0, filtered=shared[:, :2])


def test_replay_energy_estimate_counts_only_derated_time_and_is_zero_without_derating():
    # 10.5 MW, above rated: the baseline's own excursion is no cost of TLAC
    runs = _runs([0.01, 0.05], [12.0, 12.0], ["NTM", "ETM"], power=10.5e6)
    base = dict(t_bs=30.0, t_bl=100.0, ub_mode="absolute", ub_mean=0.04, ub_std=0.02, statistics="mean",
                rate_limit=10.0, long_buffer=False)
    thr = compute_thresholds(runs.select([True, False]), TlacParams(**base), cutoff=0.1).table  # threshold 0.01
    none = replay(runs, TlacParams(**base, p_lim=1.0), thr, cutoff=0.1, rated_power=10e6)
    np.testing.assert_array_equal(none.energy_cost, 0.0)
    assert none.by_dlc["ntm"]["energy_cost_pct"] == 0.0 and none.by_dlc["etm"]["energy_cost_pct"] == 0.0
    res = replay(runs, TlacParams(**base, p_lim=0.8), thr, cutoff=0.1, rated_power=10e6)
    assert res.energy_cost[0] == 0.0  # at the threshold: never derated
    # the ETM case derates to 8 MW from t = 50 s (full buffer, p_lim at once): (10.5 - 8) MW x 150 s,
    # by the trapezoid over the derated samples (the first one counts half)
    assert res.energy_cost[1] == pytest.approx(2.5e6 * 150.0, rel=1e-3)
