"""The compiled plant step (tlac_core/simulation/compiled_step.py) against the numpy path of the
engine: with the same (Python) stages every recorded channel is bit-identical, on a mixed batch
(NTM, ETM, a deterministic EOG) long enough for the controller to pitch; a diverging state is
reported by both at the same time. And the numba cache key covers every compiled module."""

import dataclasses
import math

import numpy as np
import pytest

from tlac_core import _numba_cache
from tlac_core.config import BoxConfig, Case, SimulationConfig
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation.engine import simulate
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.setup import default_setup
from tlac_core.wind.field import WindField

CASES = [Case(model="NTM", wind_speed=9.0, seed=3, duration=20.0, transient=5.0),
         Case(model="ETM", wind_speed=15.0, seed=4, duration=20.0, transient=5.0, direction=math.radians(8.0)),
         Case(model="EOG", wind_speed=13.0, duration=20.0, transient=5.0, event_start=4.0)]


def _run(setup, model, field, x0, q0, cache, compiled, duration=20.0):
    stages = setup.stages(model, CASES, cache)
    return simulate(model, field, stages, setup.sim, duration, x0, q0, compiled=compiled)


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    setup = default_setup(box=BoxConfig(nx=1024))
    setup = dataclasses.replace(setup, compiled_stages=False)  # the Python stages on both paths
    cache = resolve_cache_dir(tmp_path_factory.mktemp("cache"))
    model = setup.model()
    field = WindField.for_cases(CASES, setup.box, setup.site, setup.turbine.rotor.hub_height, cache,
                                setup.turbine.rotor_diameter)
    x0, q0 = initial_conditions(model, setup.controller, [c.wind_speed for c in CASES], setup.strategy)
    return setup, model, field, x0, q0, cache


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["heun", "rk3", "rk4"])
def test_compiled_and_numpy_plant_steps_record_the_same_channels(batch, integrator):
    setup, *rest = batch
    raw = setup.estimator.replace(calibrate=False)  # the packaged calibration is the default integrator's
    setup = dataclasses.replace(setup, sim=SimulationConfig(integrator=integrator), estimator=raw)
    numpy_path = _run(setup, *rest, compiled=False)
    compiled = _run(setup, *rest, compiled=True)
    assert compiled.channels.keys() == numpy_path.channels.keys()
    for name, v in numpy_path.channels.items():
        assert np.array_equal(compiled.channels[name], v), name
    pitch = compiled.channels["pitch"]
    assert np.ptp(pitch[1]) > 0.01 and np.ptp(pitch[2]) > 0.01  # the pitch loop was active above rated


@pytest.mark.parametrize("compiled", [False, True])
def test_a_diverging_state_stops_both_paths_at_the_same_step(batch, compiled):
    setup, model, field, x0, q0, cache = batch
    x_bad = x0.copy()
    x_bad[1, model.layout.TOWER_V] = np.inf  # case 1's tower-top velocity
    with pytest.raises(FloatingPointError, match=r"diverged at t = 0\.05 s in case\(s\) \[1\]"):
        _run(setup, model, field, x_bad, q0, cache, compiled=compiled, duration=1.0)


def _package(root, files):
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_the_numba_cache_key_follows_every_compiled_module_and_nothing_else(tmp_path):
    files = {"turbine/model.py": "import numba\n@numba.njit(cache=True)\ndef k(x): return x\n",
             "turbine/aero.py": "jit = numba.njit\n@jit\ndef e(x): return 2 * x\n",
             "schema.py": "def param(): pass\n"}
    base = _numba_cache.sources_digest(_package(tmp_path / "a", files))
    callee_changed = _numba_cache.sources_digest(_package(tmp_path / "b", {**files, "turbine/aero.py":
                                                                          files["turbine/aero.py"].replace("2", "3")}))
    other_changed = _numba_cache.sources_digest(_package(tmp_path / "c", {**files, "schema.py": "def param(): 1\n"}))
    assert callee_changed != base  # a callee in another file changes the key
    assert other_changed == base  # a module without kernels does not


def test_the_cache_directory_is_named_by_the_digest_and_replaces_older_ones(tmp_path, monkeypatch):
    import numba

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    (tmp_path / "numba-0000000000000000").mkdir()
    before = numba.config.CACHE_DIR
    try:
        target = _numba_cache.configure()
        assert target == tmp_path / f"numba-{_numba_cache.sources_digest()}"
        assert numba.config.CACHE_DIR == str(target)
        assert [p.name for p in tmp_path.glob("numba-*")] == [target.name]
    finally:
        numba.config.CACHE_DIR = before
