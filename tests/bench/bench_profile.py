"""Where the time of a closed-loop step goes: one batch of 18 reference cases, baseline and TLAC,
with the Python stages (the first path), the compiled stages, the compiled stages with the
compiled plant step (tlac_core/simulation/compiled_step.py: kernels and the Runge-Kutta update in one call, timed as
one category), and the whole loop compiled (the default path,
tlac_core/simulation/compiled_loop.py: no category inside it) side by side.

Every callable the time loop uses is wrapped with a CPU-time accumulator (``time.thread_time``:
this thread's CPU seconds, so other processes on a shared machine distort it less than wall time;
about 1 us per call, against a step of about a millisecond) and the loop runs 120 s of the 18 first cases of the
reference set (a step costs the same whatever the duration). Categories per step: physics kernels
(derivatives, element positions, channels, pitch servo, limits), wind sampling, each stage,
the recorder (``Recorder.add``; the ``np.stack`` of its inputs is counted in the remainder), and
the rest of ``simulate`` (Runge-Kutta state arithmetic, signal-dict updates, the stack): "Runge-Kutta and
bookkeeping" (which also carries the wrappers' own clock reads, some 10-20 us per step: a sampling
profiler, ``py-spy record`` on the same loop, puts simulate's own lines at about 6 % and the
recorder at 4-5 % of the step, the numba kernels of derivatives and wind sampling at 40 % and
29 %). Boxes come from ``$TLAC_CACHE_DIR`` (built on first use, not timed).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation import engine
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.compiled_step import CompiledPlant
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.setup import default_setup
from tlac_core.simulation.tlac_setup import TlacSetup
from tlac_core.wind.field import WindField

DURATION = 120.0
N_CASES = 18


def _timed(acc: dict, key: str, fn):
    def wrapper(*a, **k):
        t0 = time.thread_time()
        try:
            return fn(*a, **k)
        finally:
            acc[key] = acc.get(key, 0.0) + time.thread_time() - t0
    return wrapper


def _tlac_setup(setup):
    # thresholds of the order the reference set gives (1/s); only the cost of the step matters here
    thr = ThresholdTable(wind_speeds=(8.0, 12.0, 16.0), mean=(0.02,) * 3, std=(0.01,) * 3,
                         long_mean=(0.02,) * 3, long_std=(0.01,) * 3)
    base = {f.name: getattr(setup, f.name) for f in dataclasses.fields(type(setup))}
    return TlacSetup(**base, tlac=TlacParams(), thresholds=thr, cutoff=0.05)


def profile(setup, cases, cache, compiled_step: bool = False, whole_loop: bool = False) -> dict:
    """Seconds per category for one simulate() call on ``cases``; with ``compiled_step`` the
    plant's part of a step is one compiled call, timed as one category; with ``whole_loop`` too,
    the compiled stages and the plant run in one compiled loop."""
    acc: dict[str, float] = {}
    model = setup.model()
    field = WindField.for_cases(cases, setup.box, setup.site, setup.turbine.rotor.hub_height, cache,
                                setup.turbine.rotor_diameter)
    x0, q0 = initial_conditions(model, setup.controller, [c.wind_speed for c in cases], setup.strategy)
    stages = setup.stages(model, cases, cache)
    for name in ("derivatives", "element_positions", "channels", "pitch_acceleration", "enforce_limits"):
        setattr(model, name, _timed(acc, "physics kernels", getattr(model, name)))
    field.sample = _timed(acc, "wind sampling", field.sample)
    original_advance = CompiledPlant.advance
    CompiledPlant.advance = _timed(acc, "compiled plant step (kernels)", original_advance)
    for s in stages:
        s.step = _timed(acc, f"stage {type(s).__name__}", s.step)
    original_add = engine.Recorder.add
    engine.Recorder.add = _timed(acc, "recorder", original_add)
    try:
        t0, w0 = time.thread_time(), time.perf_counter()
        res = engine.simulate(model, field, stages, setup.sim, DURATION, x0, q0, compiled=compiled_step,
                              whole_loop=whole_loop)
        total, wall = time.thread_time() - t0, time.perf_counter() - w0
    finally:
        engine.Recorder.add = original_add
        CompiledPlant.advance = original_advance
    rest = "compiled loop (stages, recorder, plant)" if whole_loop else "Runge-Kutta and bookkeeping"
    acc[rest] = total - sum(acc.values())
    acc["total"] = total
    acc["wall"] = wall
    assert np.all(np.isfinite(res.channels["rotor_speed"]))
    return acc


def main() -> dict:
    setup = default_setup()
    cases = [dataclasses.replace(c, duration=DURATION) for c in reference_set().cases()[:N_CASES]]
    cache = resolve_cache_dir(None)
    n_steps = round(DURATION / setup.sim.dt)
    out = {}
    runs = []
    for name, s0 in (("baseline", setup), ("tlac", _tlac_setup(setup))):
        for path in ("python", "compiled"):
            runs.append((f"{name}, {path} stages", dataclasses.replace(s0, compiled_stages=path == "compiled"), False,
                         False))
        compiled = dataclasses.replace(s0, compiled_stages=True)
        runs.append((f"{name}, compiled stages and step", compiled, True, False))
        runs.append((f"{name}, compiled loop", compiled, True, True))
    for label, s, step, whole in runs:
        profile(s, cases[:1], cache, step, whole)  # warm: numba loads, tables
        acc = profile(s, cases, cache, step, whole)
        print(f"{label}: {N_CASES} cases x {DURATION:g} s, dt {setup.sim.dt:g} s, {n_steps} steps, "
              f"{acc['total']:.2f} CPU-s ({1e3 * acc['total'] / n_steps:.3f} ms per step of the batch; "
              f"{acc['wall']:.2f} s wall)")
        for k, v in sorted(acc.items(), key=lambda kv: -kv[1]):
            if k not in ("total", "wall"):
                print(f"  {k:28s} {1e6 * v / n_steps:8.0f} us/step CPU {100 * v / acc['total']:5.1f} %")
        out[label] = {k: v / n_steps for k, v in acc.items()}
    for name in ("baseline", "tlac"):
        py, co = out[f"{name}, python stages"]["total"], out[f"{name}, compiled stages"]["total"]
        st = out[f"{name}, compiled stages and step"]["total"]
        lo = out[f"{name}, compiled loop"]["total"]
        print(f"{name}: CPU time per step, python stages {1e3 * py:.3f} ms; compiled stages {1e3 * co:.3f} ms "
              f"({py / co:.2f}x); compiled stages and step {1e3 * st:.3f} ms ({py / st:.2f}x the python-stage path); "
              f"compiled loop {1e3 * lo:.3f} ms ({py / lo:.2f}x the python-stage path, {st / lo:.2f}x the step "
              "by step)")
    return out
