"""Cost of the real DTUWEC stage (extra ``dtuwec``) against the baseline stage.

Figures: per case-step cost of ``step`` alone for 36 cases (DTUWEC: one ctypes call per case; the
baseline: numpy over the batch), the per-case ``reset`` (private copy, load, init, 60 s warm-up),
and the closed loop of 36 cases x 100 s in uniform wind with either stage.
"""

from __future__ import annotations

import time

import numpy as np
from _util import peak_rss_mb

from tests.support import uniform_field
from tlac_core.control.baseline import BaselineController
from tlac_core.control.dtuwec import DtuwecController
from tlac_core.simulation.engine import simulate
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.setup import default_setup

N_CASES, N_STEPS = 36, 2000


def _signals(rng: np.random.Generator) -> dict:
    n = N_CASES
    return {"rotor_speed": rng.uniform(0.7, 1.0, n), "pitch": rng.uniform(0.0, 0.3, n),
            "hub_wind_speed": rng.uniform(8.0, 20.0, n), "power_electrical": rng.uniform(3e6, 10e6, n),
            "tower_top_velocity": np.zeros(n), "generator_torque_reference": np.full(n, 8e6)}


def _per_case_step(stage, signals, dt=0.05) -> float:
    stage.reset(signals, dt)
    stage.step(signals)  # outside the timing: a first call loads compiled code (numba, once per process)
    t0 = time.perf_counter()
    for _ in range(N_STEPS):
        stage.step(signals)
    return (time.perf_counter() - t0) / (N_STEPS * N_CASES)


def main() -> dict:
    setup = default_setup()
    eta = setup.turbine.generator.efficiency
    out = {}
    rng = np.random.default_rng(1)
    base_sig = _signals(rng)
    dtu_sig = {k: v.copy() for k, v in base_sig.items()}
    out["baseline_step_us_per_case_step"] = 1e6 * _per_case_step(BaselineController(setup.controller, eta), base_sig)
    stage = DtuwecController()
    t0 = time.perf_counter()
    stage.reset(dtu_sig, 0.05)
    out["dtuwec_reset_ms_per_case"] = 1e3 * (time.perf_counter() - t0) / N_CASES
    out["dtuwec_step_us_per_case_step"] = 1e6 * _per_case_step(stage, dtu_sig)
    print(f"step per case-step: baseline {out['baseline_step_us_per_case_step']:.2f} us, "
          f"DTUWEC {out['dtuwec_step_us_per_case_step']:.2f} us; DTUWEC reset "
          f"{out['dtuwec_reset_ms_per_case']:.1f} ms per case (copy, load, init, 60 s warm-up)", flush=True)

    model = setup.model()
    speeds = np.linspace(5.0, 24.0, N_CASES)
    x0, q0 = initial_conditions(model, setup.controller, speeds)
    field = uniform_field(speeds)
    simulate(model, field, [BaselineController(setup.controller, eta)], setup.sim, 5.0, x0, q0)  # warm numba
    for name, make in (("baseline", lambda: BaselineController(setup.controller, eta)),
                       ("dtuwec", DtuwecController)):
        t0 = time.perf_counter()
        simulate(model, field, [make()], setup.sim, 100.0, x0, q0)
        wall = time.perf_counter() - t0
        out[f"{name}_loop_36x100s_wall_s"] = wall
        steps = N_CASES * 100.0 / setup.sim.dt
        print(f"closed loop 36 x 100 s with the {name:8s}: {wall:5.1f} s wall ({1e6 * wall / steps:.1f} us per "
              f"case-step, plant included)", flush=True)
    out["peak_rss_mb"] = peak_rss_mb()
    return out
