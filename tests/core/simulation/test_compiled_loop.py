"""The compiled time loop (tlac_core/simulation/compiled_loop.py) against the step-by-step loop of
the engine with the same compiled stages and plant step: every recorded channel bit-identical,
the progress reported after the same steps, a diverging state reported at the same time; and
only the compositions it implements run in it."""

import dataclasses
import math

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case, SimulationConfig
from tlac_core.control.compiled import CompiledBaselineController
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation.compiled_loop import CompiledLoop
from tlac_core.simulation.engine import simulate
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.setup import default_setup
from tlac_core.simulation.tlac_setup import TlacSetup
from tlac_core.wind.field import WindField

CASES = [Case(model="NTM", wind_speed=10.0, seed=1, duration=40.0, transient=5.0),
         Case(model="ETM", wind_speed=14.0, seed=2, duration=40.0, transient=5.0, direction=math.radians(-6.0)),
         Case(model="EOG", wind_speed=12.0, duration=40.0, transient=5.0, event_start=5.0)]
# low thresholds and short buffers: the supervisor derates and enters its long mode within 40 s
THRESHOLDS = ThresholdTable(wind_speeds=(8.0, 16.0), mean=(0.004, 0.004), std=(0.002, 0.002),
                            long_mean=(0.004, 0.004), long_std=(0.002, 0.002))


def _setup(kind, integrator="rk3"):
    base = default_setup(box=BoxConfig(nx=1024), sim=SimulationConfig(integrator=integrator))
    if integrator != SimulationConfig().integrator:  # the packaged calibration is the default's
        base = dataclasses.replace(base, estimator=base.estimator.replace(calibrate=False))
    if kind == "baseline":
        return base
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    fields["strategy"] = kind
    return TlacSetup(**fields, tlac=TlacParams(t_bs=10.0, t_bl=30.0, strategy=kind, rate_limit=0.05),
                     thresholds=THRESHOLDS, cutoff=0.1)


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    setup = default_setup(box=BoxConfig(nx=1024))
    cache = resolve_cache_dir(tmp_path_factory.mktemp("cache"))
    model = setup.model()
    field = WindField.for_cases(CASES, setup.box, setup.site, setup.turbine.rotor.hub_height, cache,
                                setup.turbine.rotor_diameter)
    x0, q0 = initial_conditions(model, setup.controller, [c.wind_speed for c in CASES], setup.strategy)
    return model, field, x0, q0, cache


def _run(setup, plant, whole_loop, duration=40.0, x0=None):
    model, field, x_init, q0, cache = plant
    calls = []
    res = simulate(model, field, setup.stages(model, CASES, cache), setup.sim, duration,
                   x_init if x0 is None else x0, q0, lambda k, n: calls.append((k, n)), compiled=True,
                   whole_loop=whole_loop)
    return res, calls


@pytest.mark.slow
@pytest.mark.parametrize("kind, integrator", [("baseline", "rk3"), ("torque", "rk3"), ("speed", "rk3"),
                                              ("speed", "rk4"), ("speed", "heun")])
def test_the_compiled_loop_records_what_the_step_loop_records(plant, kind, integrator):
    setup = _setup(kind, integrator)
    assert CompiledLoop.supports(setup.stages(plant[0], CASES, plant[4]))
    steps, step_calls = _run(setup, plant, whole_loop=False)
    whole, whole_calls = _run(setup, plant, whole_loop=True)
    assert whole.channels.keys() == steps.channels.keys()
    for name, v in steps.channels.items():
        assert np.array_equal(whole.channels[name], v), name
    assert whole_calls == step_calls and step_calls[-1] == (800, 800)
    if kind != "baseline":  # the supervisor's paths ran: derating, the long mode and its gain factor
        assert whole.channels["power_setpoint"].min() < 0.95
        assert whole.channels["tlac_long_mode"].max() == 1.0


@pytest.mark.parametrize("whole_loop", [False, True])
def test_a_diverging_state_stops_both_loops_at_the_same_step(plant, whole_loop):
    model, _, x0, _, _ = plant
    x_bad = x0.copy()
    x_bad[2, model.layout.TOWER_V] = np.inf
    with pytest.raises(FloatingPointError, match=r"diverged at t = 0\.05 s in case\(s\) \[2\]"):
        _run(_setup("torque"), plant, whole_loop, duration=1.0, x0=x_bad)


def test_only_the_compositions_it_implements_run_in_the_compiled_loop(plant):
    model, _, _, _, cache = plant
    tlac = _setup("torque")
    est, sup, base = tlac.stages(model, CASES, cache)
    python = dataclasses.replace(tlac, compiled_stages=False).stages(model, CASES, cache)

    class Changed(CompiledBaselineController):  # a subclass may step differently
        pass

    assert CompiledLoop.supports([est, sup, base]) and CompiledLoop.supports([est, base])
    assert not CompiledLoop.supports(python)
    assert not CompiledLoop.supports([est, sup])
    assert not CompiledLoop.supports([sup, est, base])
    assert not CompiledLoop.supports([est, sup, Changed(base.p, base.efficiency, base.strategy)])


@pytest.mark.slow
def test_twins_share_the_plant_while_their_demands_agree_and_part_when_they_differ(tmp_path_factory, monkeypatch):
    """One case under several TLAC sets in one batch (a sweep's batch): the loop integrates it once
    while the sets demand the same pitch and torque, and a set that derates differently leads
    itself from that step on; every channel stays bit-identical to the step-by-step loop, which
    integrates every case."""
    etm, ntm = CASES[1], CASES[0]
    cases = [etm, etm, etm, ntm, etm]
    base = default_setup(box=BoxConfig(nx=1024))
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    params = [TlacParams(t_bs=10.0, t_bl=30.0, rate_limit=0.05, p_lim=p) for p in (0.8, 0.9, 0.8, 0.8, 0.8)]
    params[4] = dataclasses.replace(params[4], long_buffer=False)
    setups = [TlacSetup(**fields, tlac=p, thresholds=THRESHOLDS, cutoff=0.1) for p in params]
    cache = resolve_cache_dir(tmp_path_factory.mktemp("twin-cache"))
    model = base.model()
    field = WindField.for_cases(cases, base.box, base.site, base.turbine.rotor.hub_height, cache,
                                base.turbine.rotor_diameter)
    assert field.box_index.tolist() == [0, 0, 0, 1, 0]  # one box per distinct case
    x0, q0 = initial_conditions(model, base.controller, [c.wind_speed for c in cases], base.strategy)
    loops = []
    original = CompiledLoop.run
    monkeypatch.setattr(CompiledLoop, "run", lambda self, *a: loops.append(self) or original(self, *a))

    def run(whole_loop):
        stages = setups[0].batch_stages(model, cases, setups, cache)
        return simulate(model, field, stages, base.sim, 40.0, x0, q0, compiled=True, whole_loop=whole_loop)

    steps, whole = run(False), run(True)
    for name, v in steps.channels.items():
        assert np.array_equal(whole.channels[name], v, equal_nan=True), name
    loop = loops[-1]
    # 0 and 2 are the same set: twins to the end; 1 (p_lim 0.9) and 4 (no long buffer) part from 0
    assert loop.lead.tolist() == [0, 1, 0, 3, 4]
    p_sp = whole.channels["power_setpoint"]
    assert p_sp[1].min() > p_sp[0].min() + 0.05  # 1 parted: it derates to its own p_lim
    # the work saved, from the step-by-step run: a twin leads itself from the first step where its
    # demands differ from its leader's, seen in the recorded demands (an output sample covers the
    # steps around it) to within an output interval either side
    per_sample = round(base.sim.output_dt / base.sim.dt)
    demand = np.stack([steps.channels["pitch_reference"], steps.channels["generator_torque_reference"]])
    low = high = 800 * 2  # the ETM group's leader and the NTM case, every step
    for twin in (1, 4):
        first = int(np.flatnonzero(np.any(demand[:, twin] != demand[:, 0], axis=0))[0])
        low += 800 - (first + 1) * per_sample
        high += 800 - (first - 1) * per_sample
    assert low <= loop.plant_case_steps <= high < 800 * 4
