"""The batched closed-loop time loop: the only place where wind, turbine and controllers meet.

All cases of a set advance together (a leading case axis everywhere). Per step of ``dt``:

1. sample the wind at the blade elements, evaluate the plant at the step start and derive the
   measurements (every load channel);
2. run the stages in order (estimator, supervisor, baseline controller): each reads signals and
   writes its outputs into the shared signal mapping;
3. integrate the plant over the step with classical RK4, the pitch demand held (zero-order hold)
   and the generator torque following its demand through the first-order lag, integrated
   exactly (its time constant is below the step). Stages 2 and 3 share one wind sample, and the
   sample of stage 4 serves the next step's start: their blade positions differ by
   O(dt^2 dOmega/dt), millimetres at the tip, while each sample costs a fifth of a step.

Recording: every channel and every stage output is filtered and decimated to ``output_dt`` with a
triangular (linear-interpolation) kernel of half-width ``output_dt`` centred on each output time:
zero phase, a null at the output rate, -0.3 dB at 1 Hz for 10 Hz output. The field's actual rotor
average (U_eff, delta_v, delta_h) is recorded at the output times as well.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from tlac_core.config import SimulationConfig
from tlac_core.control.stage import Signals, Stage
from tlac_core.simulation.result import ACTUAL_WIND_CHANNELS, SimulationResult
from tlac_core.turbine.model import TurbineModel
from tlac_core.turbine.sensors import BLADE_CHANNELS, CHANNELS, WRAPPED_CHANNELS, Channel
from tlac_core.wind.field import WindField
from tlac_core.wind.rotor_average import rotor_average

__all__ = ["simulate", "Recorder", "Progress"]

#: progress callback: (steps done, steps in all) -> None; raising stops the run
Progress = Callable[[int, int], None]


class Recorder:
    """Triangular-kernel decimation of per-step samples onto an output grid (see module doc).

    The first and last output times have only half a kernel; there the sample taken exactly at
    the output time is stored instead of a one-sided (shifted) average.
    """

    def __init__(self, names: Sequence[str], n_cases: int, n_out: int, decimation: int):
        self.names = list(names)
        self.d = int(decimation)
        self.acc = np.zeros((n_out, len(self.names), n_cases))
        self.weight = np.zeros(n_out)
        self.edges: dict[int, np.ndarray] = {}

    def add(self, step: int, values: np.ndarray) -> None:
        """Add the samples ``values`` (n_names, n_cases) taken at integration step ``step``."""
        k, j = divmod(step, self.d)
        n_out = self.acc.shape[0]
        if j == 0 and k in (0, n_out - 1):
            self.edges[k] = np.array(values, dtype=float)
        w_next = j / self.d
        if k < n_out:
            self.acc[k] += (1.0 - w_next) * values
            self.weight[k] += 1.0 - w_next
        if w_next > 0 and k + 1 < n_out:
            self.acc[k + 1] += w_next * values
            self.weight[k + 1] += w_next

    def result(self) -> dict[str, np.ndarray]:
        """Decimated channels (n_cases, n_out) as float32; angles wrapped to [0, 2 pi) after the
        averaging (averaging wrapped angles across the wrap would be wrong)."""
        out = self.acc / np.maximum(self.weight, 1e-12)[:, None, None]
        if self.d > 1:
            for k, values in self.edges.items():
                out[k] = values
        res = {name: np.ascontiguousarray(out[:, i, :].T) for i, name in enumerate(self.names)}
        for name in WRAPPED_CHANNELS:
            if name in res:
                res[name] = np.mod(res[name], 2.0 * np.pi)
        return {name: v.astype(np.float32) for name, v in res.items()}


def _torque_lag(q0: np.ndarray, q_ref: np.ndarray, tau: float, dt: float) -> np.ndarray:
    """Exact first-order lag response after ``dt`` [s] to a constant demand."""
    if tau <= 0:
        return q_ref
    return q_ref + (q0 - q_ref) * math.exp(-dt / tau)


def simulate(
    model: TurbineModel,
    field: WindField,
    stages: Sequence[Stage],
    sim: SimulationConfig,
    duration: float,
    x0: np.ndarray,
    torque0: np.ndarray,
    progress: Progress | None = None,
) -> SimulationResult:
    """Run ``duration`` [s] for all cases of ``field`` from states ``x0`` (n, n_states) and
    generator torque ``torque0`` [N m, low-speed shaft] (n,). ``stages`` run in order each step;
    the last one must write ``pitch_reference`` and ``generator_torque_reference``."""
    started = time.perf_counter()
    L, dt = model.layout, sim.dt
    n = x0.shape[0]
    if field.n_cases != n:
        raise ValueError(f"field has {field.n_cases} cases, initial state {n}")
    n_steps = int(round(duration / dt))
    n_out = int(round(duration / sim.output_dt)) + 1
    tau = model.turbine.generator.time_constant
    x = np.array(x0, dtype=float)
    torque = np.array(torque0, dtype=float)
    hub = (np.zeros((n, 1)),) * 3

    def hub_wind(t: float) -> np.ndarray:
        return field.sample(t, *hub)[0][:, 0]

    def measure(t: float, x: np.ndarray, pitch_ref: np.ndarray, inflow=None):
        if inflow is None:
            inflow = field.sample(t, *model.element_positions(x))
        ev = model.derivatives(x, pitch_ref, torque, inflow)
        signals: Signals = model.channels(x, ev, torque, pitch_ref)
        signals["hub_wind_speed"] = hub_wind(t)
        signals["time"] = np.full(n, t)
        return ev, signals

    pitch_ref = x[:, L.PITCH].copy()
    ev, signals = measure(0.0, x, pitch_ref)
    signals["generator_torque_reference"] = torque.copy()
    for stage in stages:
        stage.reset(signals, dt)
    stage_outputs: dict[str, Channel] = {}
    for stage in stages:
        stage_outputs.update(stage.outputs)
    plant = list(CHANNELS) + [f"{b}_{i + 1}" for b in BLADE_CHANNELS for i in range(3)] + ["hub_wind_speed"]
    recorded = plant + [k for k in stage_outputs if k not in plant]
    rec = Recorder(recorded, n, n_out, sim.decimation)

    inflow_end = None  # the stage-4 sample of the previous step
    for k in range(n_steps):
        t = k * dt
        if k:
            ev, signals_t = measure(t, x, pitch_ref, inflow_end)
            signals.update(signals_t)
        for stage in stages:
            stage.step(signals)
        pitch_ref = signals["pitch_reference"]
        torque_ref = signals["generator_torque_reference"]
        rec.add(k, np.stack([signals[name] for name in recorded]))

        # RK4 over [t, t + dt]; k1 from the measurement evaluation with the new pitch demand
        k1 = ev.dx
        k1[:, L.PITCH_RATE] = model.pitch_acceleration(x, pitch_ref)
        q_half = _torque_lag(torque, torque_ref, tau, 0.5 * dt)
        q_end = _torque_lag(torque, torque_ref, tau, dt)
        x2 = x + 0.5 * dt * k1
        inflow_half = field.sample(t + 0.5 * dt, *model.element_positions(x2))
        k2 = model.derivatives(x2, pitch_ref, q_half, inflow_half).dx
        k3 = model.derivatives(x + 0.5 * dt * k2, pitch_ref, q_half, inflow_half).dx
        x4 = x + dt * k3
        inflow_end = field.sample(t + dt, *model.element_positions(x4))
        k4 = model.derivatives(x4, pitch_ref, q_end, inflow_end).dx
        x += (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        model.enforce_limits(x)
        torque = q_end
        if not np.all(np.isfinite(x[:, : L.INDUCTION])):
            bad = np.flatnonzero(~np.all(np.isfinite(x), axis=1))
            raise FloatingPointError(f"simulation diverged at t = {t + dt:.2f} s in case(s) {bad.tolist()}")
        if progress is not None and (k % 200 == 0 or k == n_steps - 1):
            progress(k + 1, n_steps)

    # the last output sample at t = duration
    ev, signals_t = measure(n_steps * dt, x, pitch_ref)
    signals.update(signals_t)
    signals["generator_torque_reference"] = torque_ref
    rec.add(n_steps, np.stack([signals[name] for name in recorded]))
    channels = rec.result()
    times = np.arange(n_out) * sim.output_dt
    actual = rotor_average(field, times, model.el.tip_radius)
    channels["u_eff"] = np.asarray(actual.u_eff, dtype=np.float32)
    channels["delta_v"] = np.asarray(actual.delta_v, dtype=np.float32)
    channels["delta_h"] = np.asarray(actual.delta_h, dtype=np.float32)
    units = {**CHANNELS, **{f"{b}_{i + 1}": c for b, c in BLADE_CHANNELS.items() for i in range(3)},
             **ACTUAL_WIND_CHANNELS, **stage_outputs}
    return SimulationResult(times, channels, {k: units[k] for k in channels}, time.perf_counter() - started)
