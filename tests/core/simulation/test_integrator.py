"""The plant's Runge-Kutta schemes (``SimulationConfig.integrator``) converge at their order.

Independent expectation: on a smooth problem the error of a scheme of order p falls by 2^p when
the step is halved (4 for Heun's trapezoidal rule, 8 for Kutta's third order, 16 for the
classical fourth). The problem: two
steady sheared cases (below and above rated, one yawed) from their operating point, with the
pitch demand stepped by 1 deg and the torque demand by 5 % and both held, so the servo, the
rotor, the tower, the flaps and the induction all move; the reference is the classical RK4 at
a step 32 times finer. The shared wind samples of the half-step stages (engine.py) keep the
observed ratios below the ideal (10.5 for RK4, 11.4 for the third order), so the test asks for a
ratio above 2^2.5 between dt 0.05 and 0.025 s for those two, above 2^1.5 for Heun's (no half
step): a slip of an order (wrong weights, a stage at the wrong state) gives 4 or 2 at most.
"""

import math

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case, SimulationConfig
from tlac_core.simulation.compiled_step import CompiledPlant
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.setup import default_setup
from tlac_core.wind.field import WindField

DURATION = 2.0  # s


@pytest.fixture(scope="module")
def problem(tmp_path_factory):
    setup = default_setup(box=BoxConfig(nx=1024))
    cases = [Case(model="steady", wind_speed=9.0, vertical_shear=0.03, duration=10.0, transient=0.0),
             Case(model="steady", wind_speed=15.0, horizontal_shear=-0.02, direction=math.radians(6.0),
                  duration=10.0, transient=0.0)]
    model = setup.model()
    field = WindField.for_cases(cases, setup.box, setup.site, setup.turbine.rotor.hub_height,
                                tmp_path_factory.mktemp("cache"), setup.turbine.rotor_diameter)
    x0, q0 = initial_conditions(model, setup.controller, [c.wind_speed for c in cases], setup.strategy)
    return model, field, x0, q0


def _mechanical_states(problem, integrator: str, dt: float) -> np.ndarray:
    model, field, x0, q0 = problem
    tau = model.turbine.generator.time_constant
    pitch_ref, torque_ref = x0[:, model.layout.PITCH] + math.radians(1.0), 1.05 * q0
    plant = CompiledPlant(model, field, SimulationConfig(integrator=integrator).order)
    x, torque = x0.copy(), q0.copy()
    k1, _, _ = plant.measure(0.0, x, pitch_ref, torque)
    for k in range(round(DURATION / dt)):
        ok, _, _ = plant.advance(x, torque, pitch_ref, torque_ref, k1, k * dt, dt, (k + 1) * dt,
                                 math.exp(-0.5 * dt / tau), math.exp(-dt / tau), True)
        assert ok
    return x[:, : model.layout.INDUCTION]


@pytest.mark.parametrize("integrator", ["heun", "rk3", "rk4"])
def test_each_scheme_converges_at_its_order(problem, integrator):
    order = SimulationConfig(integrator=integrator).order
    reference = _mechanical_states(problem, "rk4", 0.05 / 32)
    scale = np.maximum(np.abs(reference).max(axis=0), 1e-3)  # per state; pitch rate and velocities near 0
    err = {dt: float(np.max(np.abs(_mechanical_states(problem, integrator, dt) - reference) / scale))
           for dt in (0.05, 0.025)}
    assert err[0.05] < (2e-3 if order > 2 else 1e-2), err  # accurate on their own at 0.05 s (heun: 3.5e-3)
    assert err[0.05] / err[0.025] > 2 ** (min(order, 3) - 0.5), err
