"""The batched closed-loop time loop: the only place where wind, turbine and controllers meet.

All cases of a set advance together (a leading case axis everywhere). Per step of ``dt``:

1. sample the wind at the blade elements, evaluate the plant at the step start and derive the
   measurements (every load channel);
2. run the stages in order (estimator, supervisor, baseline controller): each reads signals and
   writes its outputs into the shared signal mapping;
3. integrate the plant over the step with Runge-Kutta (``SimulationConfig.integrator``: Heun's
   second order, stages at the start and at the Euler step's end; Kutta's third order, stages
   at the start, the half step and the end; or the classical fourth order, two stages at the
   half step), the pitch demand held (zero-order hold) and the generator torque following its
   demand through the first-order lag, integrated exactly (its time constant is below the
   step). The half-step stages share one wind sample, and the end stage's sample serves the next
   step's start: their blade positions differ by O(dt^2 dOmega/dt), millimetres at the tip,
   while each sample costs a fifth of a step. At the default step the three schemes are about
   equally accurate (tests/bench/bench_convergence.py: the error there is not the
   integration's, it is the stages' sampling at 1/dt and the hold), so the default is Heun's:
   one wind sample and two derivative evaluations a step, against two and three for the third
   order.

Recording: every channel and every stage output is filtered and decimated to ``output_dt``
(tlac_core/simulation/recorder.py). The field's actual rotor average (U_eff, delta_v, delta_h) is
recorded at the output times as well.

With the compiled stages of the setups' compositions, the whole loop runs compiled, in chunks of
steps (tlac_core/simulation/compiled_loop.py); otherwise each step runs from here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from tlac_core.config import SimulationConfig
from tlac_core.control.stage import Signals, Stage
from tlac_core.simulation.recorder import Recorder
from tlac_core.simulation.result import ACTUAL_WIND_CHANNELS, SimulationResult
from tlac_core.turbine.model import TurbineModel
from tlac_core.turbine.sensors import BLADE_CHANNELS, CHANNELS, Channel
from tlac_core.wind.field import WindField
from tlac_core.wind.rotor_average import rotor_average

__all__ = ["simulate", "Progress", "PROGRESS_STEPS"]

#: progress callback: (steps done, steps in all) -> None; raising stops the run
Progress = Callable[[int, int], None]

#: steps between progress reports (and the compiled loop's chunk)
PROGRESS_STEPS = 200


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
    compiled: bool = False,
    whole_loop: bool = True,
    capture: bool = False,
    warm=None,
) -> SimulationResult:
    """Run ``duration`` [s] for all cases of ``field`` from states ``x0`` (n, n_states) and
    generator torque ``torque0`` [N m, low-speed shaft] (n,). ``stages`` run in order each step;
    the last one must write ``pitch_reference`` and ``generator_torque_reference``.

    ``compiled``: the plant's part of each step (Runge-Kutta, wind samples, measurement) as one
    compiled call (:mod:`tlac_core.simulation.compiled_step`), bit-identical to the numpy path (the
    reference, kept for cross-checks and for instrumented profiling). With ``compiled`` and
    ``whole_loop``, stages that :meth:`CompiledLoop.supports` run with the plant in one compiled
    loop (bit-identical to the step-by-step path).

    Warm starts (tlac_core/simulation/warm_start.py), with the compiled loop only: ``capture``
    keeps a baseline batch's checkpoints (in the result's ``checkpoints``); ``warm``, a
    :class:`~tlac_core.simulation.warm_start.WarmStart`, resumes a TLAC batch from them."""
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
    plant = (_CompiledPlant if compiled else _NumpyPlant)(model, field, tau, dt, sim.order)

    pitch_ref = x[:, L.PITCH].copy()
    signals = plant.measure(0.0, x, pitch_ref, torque)
    signals["generator_torque_reference"] = torque.copy()
    for stage in stages:
        stage.reset(signals, dt)
    stage_outputs: dict[str, Channel] = {}
    for stage in stages:
        stage_outputs.update(stage.outputs)
    names = list(CHANNELS) + [f"{b}_{i + 1}" for b in BLADE_CHANNELS for i in range(3)] + ["hub_wind_speed"]
    recorded = names + [k for k in stage_outputs if k not in names]
    rec = Recorder(recorded, n, n_out, sim.decimation)

    whole = compiled and whole_loop and _compiled_loop_supports(stages)
    if (capture or warm is not None) and not whole:
        raise ValueError("warm starts need the compiled loop of the estimator, [supervisor,] baseline controller")
    checkpoints = None
    if whole:
        pitch_ref, torque_ref, signals, checkpoints = _run_compiled_loop(plant, model, stages, signals, rec, x,
                                                                         torque, n_steps, dt, progress, capture, warm)
    else:
        for k in range(n_steps):
            t = k * dt
            if k:
                signals.update(plant.next_signals)
            for stage in stages:
                stage.step(signals)
            pitch_ref = signals["pitch_reference"]
            torque_ref = signals["generator_torque_reference"]
            rec.add(k, np.stack([signals[name] for name in recorded]))
            if not plant.advance(x, torque, pitch_ref, torque_ref, t, (k + 1) * dt, k + 1 < n_steps):
                _diverged(x, L, t + dt)
            if progress is not None and (k % PROGRESS_STEPS == 0 or k == n_steps - 1):
                progress(k + 1, n_steps)

    # the last output sample at t = duration (a fresh wind sample at the final states)
    signals.update(plant.measure(n_steps * dt, x, pitch_ref, torque))
    signals["generator_torque_reference"] = torque_ref
    rec.add(n_steps, np.stack([signals[name] for name in recorded]))
    channels = rec.result()
    if warm is not None:
        warm.splice(channels, sim.decimation)
    times = np.arange(n_out) * sim.output_dt
    actual = rotor_average(field, times, model.el.tip_radius)
    channels["u_eff"] = np.asarray(actual.u_eff, dtype=np.float32)
    channels["delta_v"] = np.asarray(actual.delta_v, dtype=np.float32)
    channels["delta_h"] = np.asarray(actual.delta_h, dtype=np.float32)
    units = {**CHANNELS, **{f"{b}_{i + 1}": c for b, c in BLADE_CHANNELS.items() for i in range(3)},
             **ACTUAL_WIND_CHANNELS, **stage_outputs}
    return SimulationResult(times, channels, {k: units[k] for k in channels}, time.perf_counter() - started,
                            checkpoints, 0 if warm is None else warm.k * n)


def _diverged(x: np.ndarray, L, t: float):
    bad = np.flatnonzero(~np.all(np.isfinite(x[:, : L.INDUCTION]), axis=1))
    raise FloatingPointError(f"simulation diverged at t = {t:.2f} s in case(s) {bad.tolist()}")


def _compiled_loop_supports(stages) -> bool:
    from tlac_core.simulation.compiled_loop import CompiledLoop  # numba compiles on first use

    return CompiledLoop.supports(list(stages))


def _run_compiled_loop(plant, model, stages, signals, rec, x, torque, n_steps, dt, progress, capture, warm):
    """The steps of :func:`simulate` as compiled chunks; progress after the same steps as the step
    loop (the first step, then every PROGRESS_STEPS and the last). Returns the last pitch and
    torque demands, the signals and the captured checkpoints (None without ``capture``)."""
    from tlac_core.simulation import warm_start
    from tlac_core.simulation.compiled_loop import CompiledLoop

    k = 0
    if warm is not None:
        plant.k1 = warm.plant(x, torque)
        k = warm.k
    loop = CompiledLoop(plant.plant, model.channel_names, list(stages), signals, rec, dt, plant.lag_half,
                        plant.lag_end, x, torque)
    if warm is not None:
        warm.loop(loop, stages, rec)
    cap = warm_start.Capture(loop, stages, rec, n_steps) if capture else None
    while k < n_steps:
        stop = min(n_steps, 1 if k == 0 else k + PROGRESS_STEPS - (k - 1) % PROGRESS_STEPS)
        cuts = [] if cap is None else [c for c in cap.steps if k < c < stop]
        for a, b in zip([k, *cuts], [*cuts, stop], strict=True):
            bad = loop.run(x, torque, plant.k1, a, b, n_steps)
            if bad >= 0:
                _diverged(x, model.layout, bad * dt + dt)
            if b in cuts:
                cap.take(b, x, torque, plant.k1)
        k = stop
        if progress is not None:
            progress(k, n_steps)
    signals = loop.signals()
    return (signals["pitch_reference"], signals["generator_torque_reference"], signals,
            None if cap is None else cap.per_case())


class _NumpyPlant:
    """The plant's part of a step driven from numpy (the reference path).

    ``measure`` gives the signals at the step start; ``advance`` integrates over the step (Heun,
    RK3 or RK4 by ``order``, SimulationConfig.order; states updated in place) and keeps the next
    step's measurement in ``next_signals``."""

    def __init__(self, model: TurbineModel, field: WindField, tau: float, dt: float, order: int):
        self.model, self.field, self.tau, self.dt = model, field, tau, dt
        self.order = order
        n = field.n_cases
        self._hub = (np.zeros((n, 1)),) * 3
        self.k1: np.ndarray | None = None
        self.next_signals: Signals = {}

    def _signals(self, t, x, pitch_ref, torque, inflow) -> Signals:
        ev = self.model.derivatives(x, pitch_ref, torque, inflow)
        self.k1 = ev.dx
        signals: Signals = self.model.channels(x, ev, torque, pitch_ref)
        signals["hub_wind_speed"] = self.field.sample(t, *self._hub)[0][:, 0]
        signals["time"] = np.full(x.shape[0], t)
        return signals

    def measure(self, t, x, pitch_ref, torque) -> Signals:
        return self._signals(t, x, pitch_ref, torque, self.field.sample(t, *self.model.element_positions(x)))

    def advance(self, x, torque, pitch_ref, torque_ref, t, t_next, measure_next: bool) -> bool:
        """One Runge-Kutta step from ``t`` [s]; the next measurement at ``t_next`` [s] ((k + 1) dt,
        which may differ from t + dt in the last bit); False when a mechanical state is not finite."""
        model, field, dt, L = self.model, self.field, self.dt, self.model.layout
        # over [t, t + dt]; k1 from the measurement evaluation with the new pitch demand
        k1 = self.k1
        k1[:, L.PITCH_RATE] = model.pitch_acceleration(x, pitch_ref)
        q_half = _torque_lag(torque, torque_ref, self.tau, 0.5 * dt)
        q_end = _torque_lag(torque, torque_ref, self.tau, dt)
        if self.order == 2:  # Heun: the end stage at the Euler step, no half-step stage
            x4 = x + dt * k1
        else:
            x2 = x + 0.5 * dt * k1
            inflow_half = field.sample(t + 0.5 * dt, *model.element_positions(x2))
            k2 = model.derivatives(x2, pitch_ref, q_half, inflow_half).dx
            if self.order == 3:  # Kutta's third order: the end stage at x + dt (2 k2 - k1)
                x4 = x + dt * (2.0 * k2 - k1)
            else:
                k3 = model.derivatives(x + 0.5 * dt * k2, pitch_ref, q_half, inflow_half).dx
                x4 = x + dt * k3
        inflow_end = field.sample(t + dt, *model.element_positions(x4))
        k4 = model.derivatives(x4, pitch_ref, q_end, inflow_end).dx
        if self.order == 2:
            x += (0.5 * dt) * (k1 + k4)
        elif self.order == 3:
            x += (dt / 6.0) * (k1 + 4.0 * k2 + k4)
        else:
            x += (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        model.enforce_limits(x)
        torque[:] = q_end
        if not np.all(np.isfinite(x[:, : L.INDUCTION])):
            return False
        if measure_next:  # the end sample serves the next step's start (see the module doc)
            self.next_signals = self._signals(t_next, x, pitch_ref, torque, inflow_end)
        return True


class _CompiledPlant:
    """The same as :class:`_NumpyPlant`, each step one compiled call."""

    def __init__(self, model: TurbineModel, field: WindField, tau: float, dt: float, order: int):
        from tlac_core.simulation.compiled_step import CompiledPlant  # numba compiles on first use

        self.plant = CompiledPlant(model, field, order)
        self.names = model.channel_names
        self.dt = dt
        self.lag_half = math.exp(-0.5 * dt / tau) if tau > 0 else 0.0
        self.lag_end = math.exp(-dt / tau) if tau > 0 else 0.0
        self.k1: np.ndarray | None = None
        self.next_signals: Signals = {}

    def _signals(self, t, channels, hub) -> Signals:
        signals: Signals = dict(zip(self.names, channels, strict=True))
        signals["hub_wind_speed"] = hub
        signals["time"] = np.full(hub.shape[0], t)
        return signals

    def measure(self, t, x, pitch_ref, torque) -> Signals:
        self.k1, channels, hub = self.plant.measure(t, x, pitch_ref, torque)
        return self._signals(t, channels, hub)

    def advance(self, x, torque, pitch_ref, torque_ref, t, t_next, measure_next: bool) -> bool:
        ok, channels, hub = self.plant.advance(x, torque, pitch_ref, torque_ref, self.k1, t, self.dt, t_next,
                                               self.lag_half, self.lag_end, measure_next)
        if ok and measure_next:
            self.next_signals = self._signals(t_next, channels, hub)
        return ok
