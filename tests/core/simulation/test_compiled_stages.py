"""The compiled estimator and baseline stages against the Python stages (the reference path): on a
small mixed set (NTM, ETM, EOG) the closed loop stores bit-identical channels, baseline and TLAC
(derating active, long mode engaged, both strategies)."""

import dataclasses

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.simulation.runner import run_batch
from tlac_core.simulation.setup import default_setup
from tlac_core.simulation.tlac_setup import TlacSetup

pytestmark = pytest.mark.slow

CASES = [Case(model="NTM", wind_speed=10.0, seed=1, duration=40.0, transient=10.0),
         Case(model="ETM", wind_speed=14.0, seed=2, duration=40.0, transient=10.0),
         Case(model="EOG", wind_speed=12.0, duration=40.0, transient=10.0)]
# low thresholds and short buffers: the supervisor derates within 40 s
THRESHOLDS = ThresholdTable(wind_speeds=(8.0, 16.0), mean=(0.004, 0.004), std=(0.002, 0.002),
                            long_mean=(0.004, 0.004), long_std=(0.002, 0.002))


def _setups(strategy="torque"):
    base = default_setup(box=BoxConfig(nx=2048))
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    fields["strategy"] = strategy
    tlac = TlacSetup(**fields, tlac=TlacParams(t_bs=10.0, t_bl=30.0, strategy=strategy, rate_limit=0.05),
                     thresholds=THRESHOLDS, cutoff=0.1)
    return base, tlac


def _assert_same(setup, cache):
    compiled = run_batch(dataclasses.replace(setup, compiled_stages=True), CASES, cache)
    python = run_batch(dataclasses.replace(setup, compiled_stages=False), CASES, cache)
    assert compiled.channels.keys() == python.channels.keys()
    for name, v in python.channels.items():
        assert np.array_equal(compiled.channels[name], v), name
    return compiled


def test_baseline_compiled_and_python_stages_store_the_same_channels(tmp_path):
    res = _assert_same(_setups()[0], tmp_path)
    assert np.all(np.isfinite(res.channels["est_delta_v"]))


@pytest.mark.parametrize("strategy", ["torque", "speed"])
def test_tlac_compiled_and_python_stages_store_the_same_channels(tmp_path, strategy):
    res = _assert_same(_setups(strategy)[1], tmp_path)
    assert res.channels["power_setpoint"].min() < 0.95  # the derated path ran
    assert res.channels["tlac_long_mode"].max() == 1.0
