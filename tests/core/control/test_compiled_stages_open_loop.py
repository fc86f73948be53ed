"""The compiled stages against the Python stages in float64, open loop: the same random input
sequences (held-out windows wrapping several times, derating, the long mode, both strategies)
give bit-identical outputs every step. The closed-loop test (tests/core/simulation/
test_compiled_stages.py) compares stored float32 channels; this one sees the last bit."""

import numpy as np
import pytest

from tlac_core.control.baseline import BaselineController
from tlac_core.control.compiled import CompiledBaselineController
from tlac_core.control.compiled_tlac import CompiledTlacSupervisor
from tlac_core.control.tlac import ThresholdTable, TlacParams, TlacSupervisor
from tlac_core.simulation.setup import default_setup

N = 7
THR = ThresholdTable(wind_speeds=(8.0, 12.0, 16.0), mean=(0.02, 0.03, 0.02), std=(0.01, 0.012, 0.01),
                     long_mean=(0.02,) * 3, long_std=(0.01,) * 3)


def _drive(a, b, signals_at, steps, reset_extra=None):
    sa, sb = signals_at(0), signals_at(0)
    for s in (sa, sb):
        s.update(reset_extra or {})
    a.reset(sa, 0.05)
    b.reset(sb, 0.05)
    for k in range(1, steps):
        sa.update(signals_at(k))
        sb.update(signals_at(k))
        a.step(sa)
        b.step(sb)
        for name in a.outputs:
            assert np.array_equal(np.asarray(sa[name], float), sb[name]), (name, k)
    return sa


def _estimates(k):
    r = np.random.default_rng(k)
    return {"est_u_eff": 12 + 4 * np.sin(k / 300 + np.arange(N)) + r.normal(0, 1, N),
            "est_delta_v": 0.03 * np.sin(k / 100 + np.arange(N)) + r.normal(0, 0.02, N),
            "est_delta_h": r.normal(0.01, 0.02, N)}


@pytest.mark.parametrize("params", [TlacParams(t_bs=5.0, t_bl=31.0),
                                    TlacParams(t_bs=7.0, t_bl=40.0, ub_mode="absolute", statistics="mean",
                                               long_buffer=False),
                                    TlacParams(t_bs=5.0, t_bl=30.0, statistics="std")], ids=["both", "mean", "std"])
def test_supervisor_bit_identical(params):
    last = _drive(TlacSupervisor(params, THR, 0.1), CompiledTlacSupervisor(params, THR, 0.1), _estimates, 3000)
    assert last["tlac_active"].max() == 1.0  # the law derated


@pytest.mark.parametrize("strategy", ["torque", "speed"])
@pytest.mark.parametrize("tlac", [False, True])
def test_baseline_bit_identical(strategy, tlac):
    setup = default_setup()

    def signals(k):
        r = np.random.default_rng(k)
        s = {"rotor_speed": r.uniform(0.5, 1.1, N), "pitch": r.uniform(0, 0.25, N),
             "hub_wind_speed": r.uniform(5, 18, N)}
        if tlac:
            s["power_setpoint"] = np.where(r.uniform(size=N) > 0.5, r.uniform(0.8, 1.0, N), 1.0)
            s["pitch_gain_factor"] = r.choice([1.0, 1.3], N)
        return s

    eta = setup.turbine.generator.efficiency
    q0 = {"generator_torque_reference": np.random.default_rng(5).uniform(5e6, 1e7, N)}
    _drive(BaselineController(setup.controller, eta, strategy), CompiledBaselineController(setup.controller, eta,
                                                                                            strategy),
           signals, 2000, q0)


@pytest.mark.slow
@pytest.mark.parametrize("calibrate", [True, False])
def test_estimator_bit_identical(calibrate, tmp_path):
    from tlac_core.estimation.compiled import CompiledWindEstimator
    from tlac_core.estimation.estimator import WindEstimator

    setup = default_setup()
    tables = setup.estimator_tables(setup.model(), tmp_path)
    config = setup.estimator.replace(calibrate=calibrate)

    def signals(k):
        r = np.random.default_rng(k)
        return {**{f"blade_root_moop_{i}": r.normal(3e7, 5e6, N) for i in (1, 2, 3)},
                "pitch": r.uniform(0, 0.2, N), "rotor_speed": r.uniform(0.6, 1.1, N), "azimuth": r.uniform(0, 60, N),
                "generator_torque": r.uniform(5e4, 1.6e5, N), "hub_wind_speed": r.uniform(8, 16, N)}

    _drive(WindEstimator(tables, config), CompiledWindEstimator(tables, config), signals, 1000)


# one batch mixing parameter sets (a batched sweep): per case its own parameters, thresholds, cut-off
MIXED_SETS = [(TlacParams(t_bs=5.0, t_bl=31.0), THR, 0.1),
              (TlacParams(t_bs=7.0, t_bl=40.0, ub_mode="absolute", statistics="mean", long_buffer=False, p_lim=0.7),
               THR, 0.13),
              (TlacParams(t_bs=6.0, t_bl=30.0, statistics="std", long_pitch_gain=1.7, rate_limit=0.05,
                          long_hysteresis=0.6),
               ThresholdTable(wind_speeds=(10.0, 14.0), mean=(0.025, 0.03), std=(0.008, 0.011),
                              long_mean=(0.015, 0.02), long_std=(0.008, 0.009)), 0.08)]
OF_CASE = [0, 1, 2, 1, 0, 2, 2]  # the set of each of the N cases


def test_supervisor_mixing_sets_is_bit_identical_compiled_and_per_set():
    per = [MIXED_SETS[s] for s in OF_CASE]
    args = ([p for p, _, _ in per], [t for _, t, _ in per], [c for _, _, c in per])
    mixed = _drive(TlacSupervisor(*args), CompiledTlacSupervisor(*args), _estimates, 3000)
    assert mixed["tlac_long_mode"].max() == 1.0 and mixed["tlac_active"].max() == 1.0
    for s, (params, thr, cut) in enumerate(MIXED_SETS):  # each set alone on its cases: the same numbers
        idx = [i for i, k in enumerate(OF_CASE) if k == s]
        alone = _drive(TlacSupervisor(params, thr, cut), CompiledTlacSupervisor(params, thr, cut),
                       lambda k, idx=idx: {n: v[idx] for n, v in _estimates(k).items()}, 3000)
        for name in TlacSupervisor.outputs:
            assert np.array_equal(np.asarray(alone[name], float), np.asarray(mixed[name], float)[idx]), (s, name)
