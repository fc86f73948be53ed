"""Cost of one derivative evaluation of the turbine model and of the steady tables.

Figures: microseconds per derivative evaluation for 36 cases x 3 blades x 18 elements and per
case-step; the coefficient tables (pitch x tip-speed ratio) and the operating curve 4-25 m/s.
Target: a 36-case evaluation well under 1 ms.
"""

from __future__ import annotations

import time

import numpy as np

from tlac_core.control.baseline import load_controller, schedule_for
from tlac_core.turbine.definition import load_turbine
from tlac_core.turbine.model import StateLayout, TurbineModel
from tlac_core.turbine.steady import coefficient_tables, solve_operating_points


def main() -> dict:
    turbine = load_turbine()
    model = TurbineModel(turbine)
    n = 36
    x = np.zeros((n, model.layout.size))
    x[:, StateLayout.OMEGA] = 0.95
    x[:, StateLayout.AZIMUTH] = np.linspace(0.0, 6.0, n)
    x[:, StateLayout.INDUCTION:] = 1.0
    rng = np.random.default_rng(0)
    shape = (n, 3, model.n_elements)
    inflow = (rng.normal(11.0, 1.5, shape), rng.normal(0.0, 1.0, shape), rng.normal(0.0, 0.7, shape))
    pitch, torque = np.zeros(n), np.full(n, 1.0e7)
    for _ in range(50):
        model.derivatives(x, pitch, torque, inflow)
    best = np.inf
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(500):
            model.derivatives(x, pitch, torque, inflow)
        best = min(best, (time.perf_counter() - t0) / 500)
    elements = n * 3 * model.n_elements
    print(f"derivative, {n} cases x 3 blades x {model.n_elements} elements: {best * 1e6:.0f} us "
          f"({best * 1e6 / n:.1f} us per case-step, {best * 1e9 / elements:.0f} ns per element; target well "
          f"under 1000 us)")
    t0 = time.perf_counter()
    coefficient_tables(model)  # no cache: computed
    t_tab = time.perf_counter() - t0
    t0 = time.perf_counter()
    solve_operating_points(model, schedule_for(load_controller(), turbine.generator.efficiency),
                           np.arange(4.0, 25.01, 1.0))
    t_op = time.perf_counter() - t0
    print(f"coefficient tables (69 pitch x 61 tip-speed ratios): {t_tab:.2f} s; operating curve 4-25 m/s: "
          f"{t_op:.2f} s")
    return {"derivative_us": best * 1e6, "us_per_case_step": best * 1e6 / n, "ns_per_element": best * 1e9 / elements,
            "coefficient_tables_s": t_tab, "operating_curve_s": t_op}
