"""A batched sweep (issue 13): parameter sets run as one run over (set x case), batches mixing the
sets, store exactly what separate runs of each set store (same keys, bit-identical channels), on a
small mixed set (NTM, ETM, EOG) with sets that differ in every per-case supervisor parameter: buffer
lengths, cut-off, thresholds, law, statistics, rate limit, the long mode on and off and its pitch
gain factor on the baseline controller's pitch PI gains, and a second derating strategy (its own
batches)."""

import dataclasses

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.simulation import runner
from tlac_core.simulation.runner import run_case_sets, run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.simulation.tlac_setup import TlacSetup
from tlac_core.store import Store

pytestmark = pytest.mark.slow

CASES = [Case(model="NTM", wind_speed=10.0, seed=1, duration=40.0, transient=10.0),
         Case(model="ETM", wind_speed=14.0, seed=2, duration=40.0, transient=10.0),
         Case(model="EOG", wind_speed=12.0, duration=40.0, transient=10.0)]
# low thresholds and short buffers: the supervisor derates within 40 s
LOW = ThresholdTable(wind_speeds=(8.0, 16.0), mean=(0.004, 0.004), std=(0.002, 0.002),
                     long_mean=(0.004, 0.004), long_std=(0.002, 0.002))
LOWER = ThresholdTable(wind_speeds=(8.0, 12.0, 16.0), mean=(0.003, 0.004, 0.005), std=(0.0015, 0.002, 0.0025),
                       long_mean=(0.003, 0.003, 0.003), long_std=(0.0015, 0.0015, 0.0015))
# (supervisor parameters, thresholds, cut-off [Hz])
SETS = [(TlacParams(t_bs=10.0, t_bl=30.0, rate_limit=0.05), LOW, 0.1),
        (TlacParams(t_bs=7.0, t_bl=35.0, rate_limit=0.08, p_lim=0.7, long_pitch_gain=1.8, ub_mode="absolute",
                    ub_mean=0.006, ub_std=0.003, statistics="mean", long_hysteresis=0.7), LOWER, 0.13),
        (TlacParams(t_bs=12.0, t_bl=40.0, long_buffer=False, statistics="std", ub_factor=2.0), LOW, 0.1),
        (TlacParams(t_bs=10.0, t_bl=30.0, rate_limit=0.05, strategy="speed"), LOW, 0.1)]


def _setups():
    base = default_setup(box=BoxConfig(nx=2048))
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    return [TlacSetup(**{**fields, "strategy": p.strategy}, tlac=p, thresholds=thr, cutoff=cut) for p, thr, cut in SETS]


def test_batched_sets_store_what_separate_runs_store(tmp_path, monkeypatch):
    setups = _setups()
    cache = tmp_path / "cache"
    batches = []
    real = runner.run_batch

    def spy(setup, cases, cache_dir=None, progress=None, setups=None, **warm):
        batches.append(len({s.digest for s in setups}) if setups is not None else 1)
        return real(setup, cases, cache_dir, progress, setups=setups, **warm)

    monkeypatch.setattr(runner, "run_batch", spy)
    batched = Store(tmp_path / "batched")
    summary = run_case_sets([(s, CASES) for s in setups], batched, cache_dir=cache)
    assert sorted(batches) == [1, 3]  # the torque sets share one batch, the speed set has its own
    assert summary.computed == len(SETS) * len(CASES)

    separate = Store(tmp_path / "separate")
    keys = []
    for s in setups:
        keys += run_cases(CASES, s, separate, cache_dir=cache).keys
    assert summary.keys == keys  # each (set, case) under the key of a separate run of its set
    outputs = {}
    for i, key in enumerate(keys):
        a, b = batched.get(key), separate.get(key)
        assert a.arrays.keys() == b.arrays.keys()
        for name, v in b.arrays.items():
            assert np.array_equal(a.arrays[name], v), (i, name)
        outputs[i] = b.arrays
    # the sets really differ, and each ran with its own parameters (not set 0's)
    for j, (params, _, _) in enumerate(SETS):
        psp = np.concatenate([outputs[j * len(CASES) + c]["power_setpoint"] for c in range(len(CASES))])
        gain = np.concatenate([outputs[j * len(CASES) + c]["pitch_gain_factor"] for c in range(len(CASES))])
        assert psp.min() == pytest.approx(params.p_lim, abs=1e-6)  # derated down to its own p_lim
        assert gain.max() == pytest.approx(params.long_pitch_gain if params.long_buffer else 1.0, rel=1e-6)
    first = outputs[0]["tlac_delta_mean"]
    assert not any(np.array_equal(first, outputs[j * len(CASES)]["tlac_delta_mean"]) for j in (1, 2))
