"""The TLAC supervisor: the set-point law, its gating, buffers, rate limit and parameters."""

import math

import numpy as np
import pytest

from tlac_core.control import filters
from tlac_core.control.tlac import (
    ThresholdTable,
    TlacParams,
    TlacSupervisor,
    combine_setpoints,
    long_mode_update,
    psp_law,
)
from tlac_core.schema import ConfigError, dump_toml, load_toml


def test_psp_law_exact_at_and_between_break_points():
    thr, ub, p_lim = np.array([0.03]), np.array([0.05]), 0.8
    x = np.array([0.0, 0.03, 0.035, 0.04, 0.05, 0.2])
    np.testing.assert_allclose(psp_law(x, thr, ub, p_lim), [1.0, 1.0, 0.95, 0.9, 0.8, 0.8], rtol=1e-14)


def test_minimum_over_statistics_and_band_and_readiness():
    p = TlacParams(ub_mode="absolute", ub_mean=0.05, ub_std=0.02, u_lb=8.0, u_ub=16.0)
    thr_m, thr_s = np.full(4, 0.03), np.full(4, 0.01)
    mean = np.array([0.04, 0.02, 0.04, 0.04])  # mean law: 0.9, 1, 0.9, 0.9
    std = np.array([0.0125, 0.015, 0.02, 0.0125])  # std law: 0.95, 0.9, 0.8, 0.95
    u = np.array([12.0, 12.0, 12.0, 17.0])
    got = combine_setpoints(p, mean, std, thr_m, thr_s, u, True)
    np.testing.assert_allclose(got, [0.9, 0.9, 0.8, 1.0])
    only_mean = combine_setpoints(p.replace(statistics="mean"), mean, std, thr_m, thr_s, u, True)
    np.testing.assert_allclose(only_mean, [0.9, 1.0, 0.9, 1.0])
    np.testing.assert_allclose(combine_setpoints(p, mean, std, thr_m, thr_s, np.full(4, 7.9), True), 1.0)
    np.testing.assert_allclose(combine_setpoints(p, mean, std, thr_m, thr_s, u, False), 1.0)


def test_factor_upper_bound():
    p = TlacParams(ub_mode="factor", ub_factor=2.0, statistics="mean")
    got = combine_setpoints(p, np.array([0.045]), np.array([0.0]), np.array([0.03]), np.array([0.01]),
                            np.array([12.0]), True)
    assert got[0] == pytest.approx(1 - 0.2 * 0.015 / 0.03)


def test_long_mode_hysteresis():
    on = np.array([False, False, True, True])
    x_m = np.array([0.031, 0.029, 0.028, 0.026])
    x_s = np.array([0.0, 0.011, 0.0095, 0.0])
    got = long_mode_update(on, x_m, x_s, np.full(4, 0.03), np.full(4, 0.01), True, 0.9)
    np.testing.assert_array_equal(got, [True, True, True, False])


def _table(mean=0.02, std=0.006):
    return ThresholdTable(wind_speeds=(10.0, 14.0), mean=(mean, mean), std=(std, std), long_mean=(1.0, 1.0),
                          long_std=(1.0, 1.0))


def _drive(params, table, delta_v, u=12.0, dt=0.05, cutoff=0.2):
    """Feed the stage constant wind and a given delta_v history; return its outputs per step."""
    n = 1
    sup = TlacSupervisor(params, table, cutoff)
    sig = {"est_u_eff": np.full(n, u), "est_delta_v": np.zeros(n), "est_delta_h": np.zeros(n)}
    sup.reset(sig, dt)
    out = []
    for dv in delta_v:
        sig["est_delta_v"] = np.full(n, dv)
        sup.step(sig)
        out.append({k: float(v[0]) for k, v in sig.items()})
    return out


def test_stage_rate_limit_buffers_and_trigger():
    params = TlacParams(t_bs=10.0, t_bl=60.0, rate_limit=0.05, long_buffer=False)
    dt = 0.05
    dv = np.concatenate([np.full(400, 0.01), np.full(1200, 0.06)])  # a jump in shear at 20 s
    out = _drive(params, _table(), dv, dt=dt)
    psp = np.array([o["power_setpoint"] for o in out])
    assert np.all(np.abs(np.diff(psp)) <= params.rate_limit * dt + 1e-12)
    assert psp[:400].min() == 1.0 and psp[-1] == pytest.approx(params.p_lim)
    # the short-buffer statistics are numpy's over the last T_BS of the filtered resultant
    delta = np.array([o["tlac_delta_filtered"] for o in out])
    mean = np.array([o["tlac_delta_mean"] for o in out])
    std = np.array([o["tlac_delta_std"] for o in out])
    n = round(params.t_bs / dt)
    for k in range(n - 1, len(out), 97):
        seg = delta[k - n + 1: k + 1]
        assert mean[k] == pytest.approx(seg.mean(), abs=1e-12)
        assert std[k] == pytest.approx(seg.std(), abs=1e-12)


def test_stage_is_inactive_outside_the_band():
    params = TlacParams(t_bs=10.0, t_bl=60.0, long_buffer=False)
    out = _drive(params, _table(), np.full(800, 0.08), u=18.0)
    assert all(o["power_setpoint"] == 1.0 for o in out)


def test_stage_needs_a_resolved_cutoff():
    with pytest.raises(ConfigError, match="cutoff"):
        TlacSupervisor(TlacParams(), _table(), None)


def test_params_toml_round_trip_and_bad_values():
    p = TlacParams(quantile=0.9, cutoff=0.1, statistics="std")
    assert load_toml(TlacParams, dump_toml(p)) == p
    for text, field in [("quantile = 1.5", "quantile"), ("p_lim = 0.1", "p_lim"), ('statistics = "max"', "statistics"),
                        ("u_lb = 16.0\nu_ub = 8.0", "u_lb"), ("t_bs = 500.0\nt_bl = 400.0", "t_bl"),
                        ("cutoff = -1.0", "cutoff"), ("rate_limit = nan", "rate_limit"), ("speed = 3", "speed")]:
        with pytest.raises(ConfigError) as err:
            load_toml(TlacParams, text)
        assert err.value.field == field


def test_lowpass_of_the_supervisor_at_its_cutoff():
    """-3.01 dB at the cut-off for damping 0.7071, 1/(2 * 0.7) = -2.92 dB for the supervisor's 0.7."""
    f = filters.lowpass2(0.09, 0.7, 0.05)
    assert 20 * math.log10(abs(f.response(0.09, 0.05))) == pytest.approx(20 * math.log10(1 / 1.4), abs=1e-9)


def test_per_case_parameters_need_one_per_case():
    sup = TlacSupervisor([TlacParams(), TlacParams(t_bs=30.0)], _table(), 0.2)
    sig = {"est_u_eff": np.full(3, 12.0), "est_delta_v": np.zeros(3), "est_delta_h": np.zeros(3)}
    with pytest.raises(ConfigError, match="params: got 2; allowed: one for all cases or one per case"):
        sup.reset(sig, 0.05)
    with pytest.raises(ConfigError, match="cutoff"):
        TlacSupervisor(TlacParams(), _table(), [0.1, None])
