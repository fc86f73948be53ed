"""Initial conditions: every case starts at the steady operating point of its mean wind speed."""

from __future__ import annotations

import numpy as np

from tlac_core.control.baseline import BaselineParams, schedule_for
from tlac_core.turbine.model import StateLayout, TurbineModel
from tlac_core.turbine.steady import converged_state, operating_points

__all__ = ["initial_conditions"]


def initial_conditions(
    model: TurbineModel,
    controller: BaselineParams,
    wind_speeds,
    strategy: str = "torque",
    power_setpoint: float = 1.0,
    cache_dir=None,
) -> tuple[np.ndarray, np.ndarray]:
    """States (n, n_states) and generator torque [N m, low-speed shaft] (n,) at the steady
    operating point of each mean wind speed [m/s]: rotor speed, pitch and induction in
    equilibrium, the tower and blades at their static deflection. ``cache_dir``: where the
    operating curve is cached (see :func:`~tlac_core.turbine.steady.operating_points`)."""
    u = np.asarray(wind_speeds, float)
    speeds, inverse = np.unique(u, return_inverse=True)
    schedule = schedule_for(controller, model.turbine.generator.efficiency, power_setpoint, strategy)
    op = operating_points(model, schedule, speeds, cache_dir)
    omega, pitch, torque = op.rotor_speed[inverse], op.pitch[inverse], op.aero_torque[inverse]
    x = converged_state(model, u, omega, pitch)
    L, sc = StateLayout, model.sc
    shape = (u.size, 3, model.n_elements)
    inflow = (np.broadcast_to(u[:, None, None], shape).copy(), np.zeros(shape), np.zeros(shape))
    ev = model.derivatives(x, pitch, torque, inflow)
    # static deflection: stiffness x deflection = generalised force = mass matrix x acceleration
    nx = model.flap_downwind(ev.azimuth)
    r_f = sc.flap_mass * ev.acc_flap + sc.flap_coupling * nx * ev.acc_tower[:, None]
    r_t = sc.tower_mass * ev.acc_tower + sc.flap_coupling * np.sum(nx * ev.acc_flap, axis=1)
    x[:, L.FLAP_Q] = r_f / (sc.flap_stiffness + sc.flap_centrifugal * omega[:, None] ** 2)
    x[:, L.TOWER_Q] = r_t / sc.tower_stiffness
    return x, torque
