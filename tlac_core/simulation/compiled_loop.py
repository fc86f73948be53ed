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

Twins. A sweep's batch holds one case under several parameter sets. Until their stages demand a
different pitch or torque, the plant's inputs are the same bit for bit, and so is its trajectory.
The loop therefore integrates each group of twins once. Twins are cases with the same wind,
initial states and torque; each group has a leader, the group's first case. Every case takes its
leader's states and measurement, and its stages run on them as on its own. A twin whose demand
differs from its leader's at a step leads itself from that step on: its states are the leader's
up to there, which is what it would have computed. Nothing else changes, so the channels stay
bit-identical to the step-by-step path, which integrates every case. In the 16-set sweep of the
reference set, an NTM case's sets share 15/16 of the plant's work, and an ETM case's about 11 %:
they part when they first derate.
"""

from __future__ import annotations

import numpy as np

from tlac_core._jit import njit
from tlac_core.control.compiled import CompiledBaselineController, _baseline_kernel
from tlac_core.control.compiled_tlac import CompiledTlacSupervisor, _supervisor_kernel
from tlac_core.control.stage import Signals, Stage
from tlac_core.estimation.compiled import CompiledWindEstimator, _estimator_kernel
from tlac_core.simulation.compiled_step import CompiledPlant, _advance
from tlac_core.simulation.recorder import Recorder, record

__all__ = ["CompiledLoop"]

_jit = njit(cache=True, nogil=True)


@_jit
def _scatter(out, rows, sig):
    for i in range(rows.size):
        for c in range(out.shape[1]):
            sig[rows[i], c] = out[i, c]


@_jit
def _control(k, sig, est, sup, base, rec):
    """The stages and the recorder of step ``k`` (the engine's order)."""
    e_in, e_rows, e_args, e_out = est
    b_in, b_rows, b_args, b_out, ones = base
    r_rows, acc, weight, edges, has_edge, d = rec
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


@_jit
def _detach(demand, lead):
    """Twins whose plant demands (pitch, torque: rows of ``demand``) differ from their leader's
    at this step lead themselves from now on; True when one did."""
    changed = False
    for c in range(lead.size):
        j = lead[c]
        if j != c and (demand[0, c] != demand[0, j] or demand[1, c] != demand[1, j]):
            lead[c] = c
            changed = True
    return changed


@_jit
def _plant(k, n_steps, dt, sig, x, torque, k1, plant, demand, chan, hub, twin):
    """The plant's part of step ``k``: the Runge-Kutta step and the next measurement into ``chan`` and
    ``hub`` (views of ``sig``). With ``twin``, only the leaders are integrated, in compact arrays,
    and every case takes its leader's states and measurement. False when a state is not finite."""
    lag_half, lag_end, limits, fa, buf, time_row, order = plant
    t_next = (k + 1) * dt
    measure_next = k + 1 < n_steps
    if twin is None:
        ok = _advance(x, torque, demand[0], demand[1], k1, order, k * dt, dt, t_next, lag_half, lag_end, limits, fa,
                      buf, measure_next, chan, hub)
    else:
        leaders, slot, lead, x_c, q_c, k1_c, d_c, chan_c, hub_c, fa_c, buf_c = twin
        for i in range(leaders.size):
            c = leaders[i]
            x_c[i] = x[c]
            k1_c[i] = k1[c]
            q_c[i] = torque[c]
            d_c[0, i] = demand[0, c]
            d_c[1, i] = demand[1, c]
        ok = _advance(x_c, q_c, d_c[0], d_c[1], k1_c, order, k * dt, dt, t_next, lag_half, lag_end, limits, fa_c,
                      buf_c, measure_next, chan_c, hub_c)
        for c in range(lead.size):
            i = slot[lead[c]]
            x[c] = x_c[i]
            k1[c] = k1_c[i]
            torque[c] = q_c[i]
            if measure_next:
                chan[:, c] = chan_c[:, i]
                hub[c] = hub_c[i]
    if ok and measure_next:
        for c in range(x.shape[0]):
            sig[time_row, c] = t_next
    return ok


@_jit
def _steps(k_start, k_stop, n_steps, dt, sig, x, torque, k1, plant, est, sup, base, rec, chan, hub, twin, tap):
    """Steps ``k_start`` to ``k_stop`` - 1 of ``n_steps`` (see the module doc and the engine's
    loop: the same calls in the same order). Returns -1 when done, the step whose states are not
    finite, or -(k + 2) when twins parted at step ``k``: its stages have run, its plant part is
    left to the caller (with the new leaders). With ``tap`` (rows, out), the rows' values after
    each step's stages go to ``out[k]`` (while k < len(out))."""
    demand = base[3]
    for k in range(k_start, k_stop):
        _control(k, sig, est, sup, base, rec)
        if tap is not None and k < tap[1].shape[0]:
            t_rows, t_out = tap
            for i in range(t_rows.size):
                for c in range(sig.shape[1]):
                    t_out[k, i, c] = sig[t_rows[i], c]
        if twin is not None and _detach(demand, twin[2]):
            return -(k + 2)
        if not _plant(k, n_steps, dt, sig, x, torque, k1, plant, demand, chan, hub, twin):
            return k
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
                 recorder: Recorder, dt: float, lag_half: float, lag_end: float, x: np.ndarray,
                 torque: np.ndarray):
        n = next(iter(signals.values())).shape[0]
        self.compiled_plant = plant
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
        self.plant = (float(lag_half), float(lag_end), plant.limits, plant.fixed, plant.buf, self.rows["time"],
                      plant.order)
        self.dt = float(dt)
        # the plant step writes the next measurement into these views (the matrix's first rows)
        self.chan, self.hub = self.sig[: len(channel_names)], self.sig[self.rows["hub_wind_speed"]]
        #: each case's leader: the first case of the batch with the same wind, states and torque
        self.lead = _twins(plant.fixed, x, torque)
        self.twin = self._twin()
        self.plant_case_steps = 0  #: case-steps the plant integrated (fewer than cases x steps with twins)
        self.tap = None  #: (rows, out): signals kept per step (tlac_core/simulation/warm_start.py)

    def _rows(self, names) -> np.ndarray:
        return np.array([self.rows[k] for k in names], np.int64)

    def run(self, x: np.ndarray, torque: np.ndarray, k1: np.ndarray, k_start: int, k_stop: int,
            n_steps: int) -> int:
        """Steps ``k_start`` .. ``k_stop`` - 1 of ``n_steps``; ``x``, ``torque`` and the step-start
        rate ``k1`` are updated in place. Returns the first step with non-finite states, or -1.
        When twins part at a step, the compiled steps stop before its plant part, which runs here
        with the new leaders."""
        k = k_start
        while k < k_stop:
            leaders = self._leaders()
            code = _steps(k, k_stop, n_steps, self.dt, self.sig, x, torque, k1, self.plant, self.est, self.sup,
                          self.base, self.rec, self.chan, self.hub, self.twin, self.tap)
            if code > -2:  # done, or diverged at step ``code``
                self.plant_case_steps += ((k_stop if code == -1 else code + 1) - k) * leaders
                return code
            parted = -code - 2
            self.plant_case_steps += (parted - k) * leaders
            self.twin = self._twin()
            self.plant_case_steps += self._leaders()
            if not _plant(parted, n_steps, self.dt, self.sig, x, torque, k1, self.plant, self.base[3], self.chan,
                          self.hub, self.twin):
                return parted
            k = parted + 1
        return -1

    def _leaders(self) -> int:
        return self.lead.size if self.twin is None else self.twin[0].size

    def _twin(self):
        """The compact plant arrays of the leaders (None when every case leads itself)."""
        leaders = np.flatnonzero(self.lead == np.arange(self.lead.size))
        if leaders.size == self.lead.size:
            return None
        slot = np.full(self.lead.size, -1, np.int64)
        slot[leaders] = np.arange(leaders.size)
        n_l, (n_ch, _), m = leaders.size, self.chan.shape, self.compiled_plant.buf.x2.shape[1]
        fixed, buf = self.compiled_plant.compact(leaders)
        return (leaders.astype(np.int64), slot, self.lead, np.empty((n_l, m)), np.empty(n_l), np.empty((n_l, m)),
                np.empty((2, n_l)), np.empty((n_ch, n_l)), np.empty(n_l), fixed, buf)

    def signals(self) -> Signals:
        """The signal mapping now (copies)."""
        return {name: self.sig[i].copy() for name, i in self.rows.items()}


def _twins(fixed, x: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Each case's leader: the first case with the same wind (every per-case field of the
    plant's arguments), states and generator torque, bit for bit. Twins stay twins while their
    stages demand the same pitch and torque: the same inputs, the same trajectory."""
    from tlac_core.simulation.compiled_step import _PER_CASE

    first: dict[bytes, int] = {}
    lead = np.empty(x.shape[0], np.int64)
    for c in range(x.shape[0]):
        parts = [np.ascontiguousarray(getattr(fixed, name)[c]).tobytes() for name in _PER_CASE]
        key = b"|".join([*parts, x[c].tobytes(), np.float64(torque[c]).tobytes()])
        lead[c] = first.setdefault(key, c)
    return lead
