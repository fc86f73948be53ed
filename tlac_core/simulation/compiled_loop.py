"""The whole time loop compiled, steps run in chunks: stages, recorder and plant in one call.

:func:`tlac_core.simulation.engine.simulate` runs each step from Python: the stages behind the
:class:`~tlac_core.control.stage.Stage` protocol, the recorder, then the compiled plant step
(:mod:`tlac_core.simulation.compiled_step`). With the compiled stages, the Python around those
calls (a dictionary of signals, three stage calls, the recorder's stack, the argument checks of
each call) cost about a quarter of a step. For the stage compositions the setups build, the
estimator and the baseline controller, optionally with the TLAC supervisor between them, this
module runs many steps in one call: the same kernels, called with the same inputs in the same
order, so the channels are bit-identical to the step-by-step path
(tests/core/simulation/test_compiled_loop.py). Any other composition (the Python stages, the
DTUWEC, a new stage) runs step by step, as before.

The signals live in one matrix, a row per name (the plant's measurement channels first, in
:attr:`TurbineModel.channel_names` order, then the hub wind, the time and the stage outputs); each
stage reads its input rows and its outputs are copied into their rows, as the engine's dictionary
does.
"""

from __future__ import annotations

import numba
import numpy as np

from tlac_core.control.compiled import CompiledBaselineController, _baseline_kernel
from tlac_core.control.compiled_tlac import CompiledTlacSupervisor, _supervisor_kernel
from tlac_core.control.stage import Signals, Stage
from tlac_core.estimation.compiled import CompiledWindEstimator, _estimator_kernel
from tlac_core.simulation.compiled_step import CompiledPlant, _advance
from tlac_core.simulation.recorder import Recorder, record

__all__ = ["CompiledLoop"]

_jit = numba.njit(cache=True, nogil=True)


@_jit
def _scatter(out, rows, sig):
    for i in range(rows.size):
        for c in range(out.shape[1]):
            sig[rows[i], c] = out[i, c]


@_jit
def _steps(k_start, k_stop, n_steps, dt, sig, x, torque, k1, plant, est, sup, base, rec, chan, hub):
    """Steps ``k_start`` to ``k_stop`` - 1 of ``n_steps`` (see the module doc and the engine's
    loop: the same calls in the same order); returns the first step whose states are not finite,
    or -1. ``chan`` and ``hub`` are the measurement's rows of ``sig``."""
    lag_half, lag_end, limits, fa, buf, time_row = plant
    e_in, e_rows, e_args, e_out = est
    b_in, b_rows, b_args, b_out, ones = base
    r_rows, acc, weight, edges, has_edge, d = rec
    for k in range(k_start, k_stop):
        _estimator_kernel(sig[e_in[0]], sig[e_in[1]], sig[e_in[2]], sig[e_in[3]], sig[e_in[4]], sig[e_in[5]],
                          sig[e_in[6]], *e_args, e_out)
        _scatter(e_out, e_rows, sig)
        if sup is not None:
            s_in, s_rows, s_args, s_out = sup
            _supervisor_kernel(sig[s_in[0]], sig[s_in[1]], sig[s_in[2]], *s_args, s_out)
            _scatter(s_out, s_rows, sig)
        p_sp = sig[b_in[3]] if b_in[3] >= 0 else ones
        gain = sig[b_in[4]] if b_in[4] >= 0 else ones
        _baseline_kernel(sig[b_in[0]], sig[b_in[1]], sig[b_in[2]], p_sp, gain, *b_args, b_out)
        _scatter(b_out, b_rows, sig)
        record(k, sig, r_rows, acc, weight, edges, has_edge, d)
        t_next = (k + 1) * dt
        measure_next = k + 1 < n_steps
        # the next step's measurement straight into its rows (``chan``, ``hub``: views of ``sig``)
        if not _advance(x, torque, b_out[0], b_out[1], k1, k * dt, dt, t_next, lag_half, lag_end, limits, fa, buf,
                        measure_next, chan, hub):
            return k
        if measure_next:
            for c in range(x.shape[0]):
                sig[time_row, c] = t_next
    return -1


class CompiledLoop:
    """The compiled time loop of one batch, set up from the engine's state after the stages'
    reset; :meth:`run` advances the states in place, :meth:`signals` gives the signal mapping."""

    @staticmethod
    def supports(stages: list[Stage]) -> bool:
        """True for the compositions run here: estimator, [TLAC supervisor,] baseline controller,
        all compiled (exact types: a subclass may change a step)."""
        kinds = [type(s) for s in stages]
        return kinds in ([CompiledWindEstimator, CompiledBaselineController],
                         [CompiledWindEstimator, CompiledTlacSupervisor, CompiledBaselineController])

    def __init__(self, plant: CompiledPlant, channel_names: list[str], stages: list[Stage], signals: Signals,
                 recorder: Recorder, dt: float, lag_half: float, lag_end: float):
        n = next(iter(signals.values())).shape[0]
        head = list(channel_names) + ["hub_wind_speed", "time"]
        self.names = head + [k for k in signals if k not in head]
        self.rows = {name: i for i, name in enumerate(self.names)}
        self.sig = np.empty((len(self.names), n))
        for name, i in self.rows.items():
            self.sig[i] = signals[name]
        rows = self._rows
        est, *middle, base = stages
        self.est = (rows(est.kernel_inputs), rows(est.kernel_outputs), est.kernel_args, est.kernel_out)
        self.sup = None
        if middle:
            (sup,) = middle
            self.sup = (rows(sup.kernel_inputs), rows(sup.kernel_outputs), sup.kernel_args, sup.kernel_out)
        optional = [self.rows.get(k, -1) for k in base.optional_inputs]
        self.base = (np.concatenate([rows(base.kernel_inputs), np.array(optional, np.int64)]),
                     rows(base.kernel_outputs), base.kernel_args, base.kernel_out, np.ones(n))
        self.rec = (rows(recorder.names), recorder.acc, recorder.weight, recorder.edges, recorder.has_edge,
                    recorder.d)
        self.plant = (float(lag_half), float(lag_end), plant.limits, plant.fixed, plant.buf, self.rows["time"])
        self.dt = float(dt)
        # the plant step writes the next measurement into these views (the matrix's first rows)
        self.chan, self.hub = self.sig[: len(channel_names)], self.sig[self.rows["hub_wind_speed"]]

    def _rows(self, names) -> np.ndarray:
        return np.array([self.rows[k] for k in names], np.int64)

    def run(self, x: np.ndarray, torque: np.ndarray, k1: np.ndarray, k_start: int, k_stop: int,
            n_steps: int) -> int:
        """Steps ``k_start`` .. ``k_stop`` - 1 of ``n_steps``; ``x``, ``torque`` and the step-start
        rate ``k1`` are updated in place. Returns the first step with non-finite states, or -1."""
        return _steps(k_start, k_stop, n_steps, self.dt, self.sig, x, torque, k1, self.plant, self.est, self.sup,
                      self.base, self.rec, self.chan, self.hub)

    def signals(self) -> Signals:
        """The signal mapping now (copies)."""
        return {name: self.sig[i].copy() for name, i in self.rows.items()}
