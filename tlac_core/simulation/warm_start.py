"""Warm starts: a TLAC run resumed from its baseline run's state, up to where the two part.

Until a case's supervisor first demands a power set-point or a pitch gain other than 1, the
baseline controller receives what it receives without the supervisor, bit for bit, so the plant,
the estimator and the controller follow the baseline run exactly. A baseline run therefore keeps,
per case, the loop's whole state every :data:`WARM_EVERY` steps (plant states and rate, the signal
matrix, the stages' states, the recorder's open output sample) and the supervisor's inputs (the
estimates) of every step. A TLAC run of the same case and setup then

1. runs its supervisor alone over those inputs and finds each case's first departure
   (:func:`resume_steps`);
2. resumes each case from the last checkpoint at or before it (:class:`WarmStart`), the
   supervisor's state and recorded outputs being what that scan gave up to there;
3. takes the recorded channels before the checkpoint from the stored baseline run.

The result is the full TLAC run's, bit for bit (tests/core/simulation/test_warm_start.py). The
checkpoints are a cache (``<cache>/warm/<baseline key>.npz``): without them, or when they were
written by other kernels (:func:`tlac_core._numba_cache.sources_digest`), the run starts at 0.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np

from tlac_core._jit import njit
from tlac_core._numba_cache import sources_digest
from tlac_core.control.compiled_tlac import _OUT as SUPERVISOR_OUT
from tlac_core.control.compiled_tlac import _supervisor_kernel
from tlac_core.paths import write_atomically
from tlac_core.simulation.recorder import Recorder, record
from tlac_core.simulation.result import SimulationResult

__all__ = ["WARM_EVERY", "Capture", "WarmStart", "resume_steps", "grouped_starts", "run_groups", "compatible",
           "path_of", "save", "load"]

#: steps between checkpoints (20 s at the default step: a resumed case re-runs 10 s on average
#: before its departure; a checkpoint is about 4 kB a case, the estimates 48 kB a case per 100 s)
WARM_EVERY = 400
#: bump when what a checkpoint holds, or how it is restored, changes
WARM_FORMAT = 1
SUPERVISOR_INPUTS = ("est_u_eff", "est_delta_v", "est_delta_h")
#: the supervisor's outputs the baseline controller reads: the run departs when one is not 1
_DEPART = np.array([SUPERVISOR_OUT.index("power_setpoint"), SUPERVISOR_OUT.index("pitch_gain_factor")], np.int64)


@njit(cache=True, nogil=True)
def _supervise(inputs, k_stop, args, out, depart, first, rec):
    """The supervisor kernel alone over steps 0 .. ``k_stop`` - 1 of ``inputs`` (K, 3, n):
    ``first[c]`` becomes the first step whose ``depart`` outputs are not 1 (left as it is when none
    is); with ``rec`` (rows, acc, weight, edges, has_edge, d) each step's outputs are recorded."""
    n = out.shape[1]
    for k in range(k_stop):
        _supervisor_kernel(inputs[k, 0], inputs[k, 1], inputs[k, 2], *args, out)
        for c in range(n):
            if first[c] < 0 and (out[depart[0], c] != 1.0 or out[depart[1], c] != 1.0):
                first[c] = k
        if rec is not None:
            record(k, out, rec[0], rec[1], rec[2], rec[3], rec[4], rec[5])


def _stage_states(stages) -> list[np.ndarray]:
    return [a for s in stages for a in getattr(s, "kernel_state", ())]


class Capture:
    """The checkpoints of a baseline batch, taken as its compiled loop runs (see the module doc)."""

    def __init__(self, loop, stages, rec: Recorder, n_steps: int):
        self.steps = [k for k in range(WARM_EVERY, n_steps, WARM_EVERY) if k % rec.d == 0]
        n = loop.sig.shape[1]
        self.loop, self.rec = loop, rec
        self.reset = np.stack([loop.sig[loop.rows[k]] for k in SUPERVISOR_INPUTS])  # the stages' reset
        loop.tap = (loop._rows(SUPERVISOR_INPUTS), np.zeros((self.steps[-1] if self.steps else 0, 3, n)))
        self.states = _stage_states(stages)
        self.taken: list[dict] = []

    def take(self, k: int, x: np.ndarray, torque: np.ndarray, k1: np.ndarray) -> None:
        """At the start of step ``k``, the next of :attr:`steps`."""
        if k != self.steps[len(self.taken)]:
            raise ValueError(f"checkpoint at step {k}, expected {self.steps[len(self.taken)]}")
        self.taken.append({"sig": self.loop.sig.copy(), "x": x.copy(), "torque": torque.copy(), "k1": k1.copy(),
                           "acc": self.rec.acc[k // self.rec.d].copy(), "states": [a.copy() for a in self.states]})

    def per_case(self) -> list[dict[str, np.ndarray] | None]:
        """Each case's checkpoints as arrays (what :func:`save` writes); None for a run too short
        for one."""
        t, m = self.taken, len(self.taken)
        if m == 0:
            return [None] * self.reset.shape[1]
        steps = np.array(self.steps[:m], np.int64)
        inputs = self.loop.tap[1][: steps[-1]]
        out = []
        for c in range(self.reset.shape[1]):
            d = {"format": np.int64(WARM_FORMAT), "digest": np.str_(sources_digest()), "steps": steps,
                 "names": np.array(self.loop.names), "rec_names": np.array(self.rec.names),
                 "sig": np.array([s["sig"][:, c] for s in t]).reshape(m, -1),
                 "x": np.array([s["x"][c] for s in t]).reshape(m, -1),
                 "k1": np.array([s["k1"][c] for s in t]).reshape(m, -1),
                 "torque": np.array([s["torque"][c] for s in t]), "acc": np.array([s["acc"][:, c] for s in t]),
                 "inputs": np.ascontiguousarray(inputs[:, :, c]), "reset": self.reset[:, c].copy()}
            for i in range(len(self.states)):
                d[f"state{i}"] = np.array([s["states"][i][..., c] for s in t])
            out.append(d)
        return out


def resume_steps(supervisor, checkpoints: list[dict], dt: float) -> np.ndarray:
    """The step each case of a batch resumes at: the last checkpoint at or before its supervisor's
    first departure (0: from the start). ``supervisor``: the batch's compiled supervisor stage (its
    state is reset here, and again by the run)."""
    n = len(checkpoints)
    k_max = min(len(c["inputs"]) for c in checkpoints)
    if k_max == 0:
        return np.zeros(n, np.int64)
    inputs = np.ascontiguousarray(np.stack([c["inputs"][:k_max] for c in checkpoints], axis=2))
    reset = np.stack([c["reset"] for c in checkpoints], axis=1)
    supervisor.reset({k: reset[i].copy() for i, k in enumerate(SUPERVISOR_INPUTS)}, dt)
    first = np.full(n, -1, np.int64)
    _supervise(inputs, k_max, supervisor.kernel_args, supervisor.kernel_out, _DEPART, first, None)
    first[first < 0] = k_max
    out = np.zeros(n, np.int64)
    for c, ck in enumerate(checkpoints):
        ok = ck["steps"][ck["steps"] <= first[c]]
        out[c] = ok[-1] if ok.size else 0
    return out


class WarmStart:
    """A group of a TLAC batch that resumes at step ``k``: its cases' checkpoints there and their
    stored baseline channels (dicts of arrays), in batch order."""

    def __init__(self, k: int, checkpoints: list[dict], baseline: list[dict]):
        self.k = int(k)
        self.at = [int(np.flatnonzero(c["steps"] == self.k)[0]) for c in checkpoints]
        self.checkpoints, self.baseline = checkpoints, baseline

    def _stack(self, name: str, axis: int = 0) -> np.ndarray:
        return np.stack([c[name][j] for c, j in zip(self.checkpoints, self.at, strict=True)], axis=axis)

    def plant(self, x: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """Restore the plant's states and torque in place; returns the step-start rate."""
        x[:] = self._stack("x")
        torque[:] = self._stack("torque")
        return np.ascontiguousarray(self._stack("k1"))

    def loop(self, loop, stages, rec: Recorder) -> None:
        """Restore the signal matrix, the estimator's and the controller's states and the recorder,
        and run the supervisor (``stages[1]``) over the steps before ``k``."""
        names = [str(s) for s in self.checkpoints[0]["names"]]
        rec_names = [str(s) for s in self.checkpoints[0]["rec_names"]]
        own = set(SUPERVISOR_OUT)
        if set(loop.names) - own != set(names) or set(rec.names) - own != set(rec_names):
            raise ValueError("the checkpoints' signals are not this composition's without its supervisor")
        sig = self._stack("sig", axis=1)
        for i, name in enumerate(names):
            if name in loop.rows:
                loop.sig[loop.rows[name]] = sig[i]
        states = _stage_states([stages[0], stages[-1]])
        for i, a in enumerate(states):
            a[...] = self._stack(f"state{i}", axis=a.ndim - 1)
        sup = stages[1]
        inputs = np.ascontiguousarray(np.stack([c["inputs"][: self.k] for c in self.checkpoints], axis=2))
        scan = Recorder(SUPERVISOR_OUT, inputs.shape[2], rec.acc.shape[0], rec.d)
        first = np.zeros(inputs.shape[2], np.int64)  # departures are known: not looked for again
        _supervise(inputs, self.k, sup.kernel_args, sup.kernel_out, _DEPART, first,
                   (np.arange(len(SUPERVISOR_OUT), dtype=np.int64), scan.acc, scan.weight, scan.edges,
                    scan.has_edge, scan.d))
        for i, name in enumerate(SUPERVISOR_OUT):
            loop.sig[loop.rows[name]] = sup.kernel_out[i]
            j = rec.names.index(name)
            rec.acc[:, j] = scan.acc[:, i]
            rec.edges[:, j] = scan.edges[:, i]
        rec.weight[:] = scan.weight
        rec.has_edge[:] = scan.has_edge
        open_row = self._stack("acc", axis=1)  # (n_rec of the baseline, n)
        for i, name in enumerate(rec_names):
            rec.acc[self.k // rec.d, rec.names.index(name)] = open_row[i]

    def splice(self, channels: dict[str, np.ndarray], decimation: int) -> None:
        """The recorded samples before step ``k`` from the baseline runs: every channel they
        recorded (the supervisor's were recorded by the scan)."""
        kk = self.k // decimation
        for name in (str(s) for s in self.checkpoints[0]["rec_names"]):
            for c, run in enumerate(self.baseline):
                channels[name][c, :kk] = run[name][:kk]


def compatible(checkpoints: list[dict]) -> bool:
    """True when every checkpoint was written by these kernels, in this format."""
    digest = sources_digest()
    return all(int(c.get("format", -1)) == WARM_FORMAT and str(c.get("digest", "")) == digest for c in checkpoints)


def path_of(cache: str | os.PathLike, key: str) -> Path:
    """Where the checkpoints of the stored run ``key`` (a store key: hex) live."""
    if not key.isalnum():
        raise ValueError(f"not a store key: {key!r}")
    return Path(cache) / "warm" / f"{key}.npz"


def save(cache: str | os.PathLike, key: str, arrays: dict[str, np.ndarray]) -> None:
    """Write the checkpoints of run ``key`` (as every cache file: a reader sees the whole file or
    none); a failure to write only costs a later TLAC run its warm start."""
    with contextlib.suppress(OSError):
        write_atomically(path_of(cache, key), lambda fh: np.savez(fh, **arrays))


def load(cache: str | os.PathLike, key: str) -> dict[str, np.ndarray] | None:
    """The checkpoints of run ``key``, or None (missing or unreadable: the zip's checksums fail)."""
    try:
        with np.load(path_of(cache, key), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception:  # noqa: BLE001 - missing, or damaged (OSError, zipfile's errors, a bad header): a miss
        return None


#: a loop step's cost that does not grow with its cases, in cases' worth (measured: a step of one
#: case costs about two cases' share of a step of 18)
STEP_COST_CASES = 1.0


def grouped_starts(starts: np.ndarray, n_steps: int, step_cost: float = STEP_COST_CASES) -> np.ndarray:
    """Each case's resume step once the cases are grouped at least cost: a group runs from its
    earliest member's step, and a loop over ``n`` cases costs (n + ``step_cost``) per step, so
    cases resuming a little apart run in one loop (least cost over contiguous partitions of the
    sorted steps; a dynamic programme over them)."""
    ks, counts = np.unique(starts, return_counts=True)
    m = ks.size
    best = np.full(m + 1, np.inf)
    best[0], cut = 0.0, np.zeros(m + 1, np.int64)
    for j in range(1, m + 1):  # the best grouping of the first j steps; the last group is ks[i:j]
        for i in range(j):
            c = best[i] + (n_steps - ks[i]) * (counts[i:j].sum() + step_cost)
            if c < best[j]:
                best[j], cut[j] = c, i
    out = np.empty_like(starts)
    j = m
    while j > 0:
        i = cut[j]
        out[(starts >= ks[i]) & (starts <= ks[j - 1])] = ks[i]
        j = i
    return out


def run_groups(run, starts: np.ndarray, checkpoints: list[dict], baseline: list[dict], n_steps: int,
               progress=None):
    """A TLAC batch run as groups of the cases that resume at the same step: ``run(indices, warm,
    progress)`` runs the cases ``indices`` (a :class:`WarmStart`, or None from step 0) and gives
    their :class:`SimulationResult`. The groups' results are merged in batch order; progress is
    the batch's case-steps done, as steps of ``n_steps``."""
    groups = [np.flatnonzero(starts == k) for k in np.unique(starts)]
    total = sum(len(g) * (n_steps - starts[g[0]]) for g in groups)
    done, results = 0, []
    for g in groups:
        k = int(starts[g[0]])
        warm = None if k == 0 else WarmStart(k, [checkpoints[i] for i in g], [baseline[i] for i in g])
        step_progress = None
        if progress is not None:
            def step_progress(j, n, before=done, size=len(g), k=k):  # noqa: B008 - bound per group
                progress(round(n_steps * (before + size * max(j - k, 0)) / total), n_steps)
        results.append(run(g, warm, step_progress))
        done += len(g) * (n_steps - k)
    first = results[0]
    n = len(starts)
    channels = {name: np.empty((n, *a.shape[1:]), a.dtype) for name, a in first.channels.items()}
    for g, res in zip(groups, results, strict=True):
        for name, a in res.channels.items():
            channels[name][g] = a
    return SimulationResult(first.time, channels, first.units, sum(r.wall_time for r in results), None,
                            sum(r.resumed_steps for r in results))
