"""The default integration and controller step meets the convergence criterion of the study in
tests/bench/bench_convergence.py on a short turbulent case: every set-average figure (mean, std,
max of the load channels after the transient) within 1 % of the run at dt = 0.025 s with the
classical RK4 (the default is Heun's second order at 0.05 s).

Independent expectation: a converged discretisation changes by less than its tolerance when the
step is refined (here 2 to 4 times); nothing is compared with our own recorded output.
"""

import numpy as np
import pytest

from tlac_core.analysis.convergence import relative_errors, statistics
from tlac_core.config import BoxConfig, Case, SimulationConfig
from tlac_core.simulation.runner import run_batch
from tlac_core.simulation.setup import default_setup

pytestmark = pytest.mark.slow

FINE_DT = 0.025
TOLERANCE = 0.01


def _run(sim: SimulationConfig, cases, cache):
    raw = default_setup().estimator.replace(calibrate=False)  # the calibration is fitted for one step only
    setup = default_setup(sim=sim, estimator=raw, box=BoxConfig(nx=2048))
    res = run_batch(setup, cases, cache)
    return statistics(res.time, res.channels, cases[0].transient)


def test_default_step_within_one_percent_of_the_finest(tmp_path):
    default = SimulationConfig()
    dt = default.dt
    assert dt > FINE_DT  # otherwise there is nothing to check
    cases = [Case(model="NTM", wind_speed=12.0, seed=1, duration=160.0, transient=40.0),
             Case(model="ETM", wind_speed=14.0, seed=2, duration=160.0, transient=40.0)]
    fine = _run(SimulationConfig(dt=FINE_DT, integrator="rk4"), cases, tmp_path)  # the study's reference
    coarse = _run(default, cases, tmp_path)
    err = relative_errors(coarse, fine).set
    worst = max(err, key=err.get)
    assert err[worst] <= TOLERANCE, (f"{worst}: {100 * err[worst]:.3f} % at dt {dt:g} s, {default.integrator} "
                                     "(allowed 1 %)")
    assert all(np.isfinite(v) for v in err.values())
