"""The engine's recorder: per-step samples filtered and decimated onto the output grid.

Every channel and every stage output is filtered and decimated to ``output_dt`` with a
triangular (linear-interpolation) kernel of half-width ``output_dt`` centred on each output time:
zero phase, a null at the output rate, -0.3 dB at 1 Hz for 10 Hz output. The first and last
output times have only half a kernel; there the sample taken exactly at the output time is stored
instead of a one-sided (shifted) average.

One compiled kernel, :func:`record`, adds a step's samples; the numpy-driven time loop calls it
through :meth:`Recorder.add`, the compiled loop (tlac_core/simulation/compiled_loop.py) directly.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tlac_core._jit import njit
from tlac_core.turbine.sensors import WRAPPED_CHANNELS

__all__ = ["Recorder", "record"]


@njit(cache=True, nogil=True)
def record(step, values, rows, acc, weight, edges, has_edge, d):
    """Add rows ``rows`` of ``values`` (n_rows, n_cases), the samples of integration step
    ``step``, to the accumulators ``acc`` (n_out, len(rows), n_cases) and ``weight`` (n_out);
    with decimation ``d``. The samples at the first and last output times also go to
    ``edges[0]`` and ``edges[1]`` (flagged in ``has_edge``)."""
    k, j = step // d, step % d
    n_out, n_rec, n = acc.shape
    if j == 0 and (k == 0 or k == n_out - 1):
        e = 0 if k == 0 else 1
        for i in range(n_rec):
            for c in range(n):
                edges[e, i, c] = values[rows[i], c]
        has_edge[e] = True
    w_next = j / d
    if k < n_out:
        w = 1.0 - w_next
        for i in range(n_rec):
            for c in range(n):
                acc[k, i, c] += w * values[rows[i], c]
        weight[k] += w
    if w_next > 0 and k + 1 < n_out:
        for i in range(n_rec):
            for c in range(n):
                acc[k + 1, i, c] += w_next * values[rows[i], c]
        weight[k + 1] += w_next


class Recorder:
    """Triangular-kernel decimation of per-step samples onto an output grid (see module doc)."""

    def __init__(self, names: Sequence[str], n_cases: int, n_out: int, decimation: int):
        self.names = list(names)
        self.d = int(decimation)
        self.acc = np.zeros((n_out, len(self.names), n_cases))
        self.weight = np.zeros(n_out)
        self.edges = np.zeros((2, len(self.names), n_cases))
        self.has_edge = np.zeros(2, np.bool_)
        self._rows = np.arange(len(self.names), dtype=np.int64)

    def add(self, step: int, values: np.ndarray) -> None:
        """Add the samples ``values`` (n_names, n_cases) taken at integration step ``step``."""
        record(step, np.ascontiguousarray(values, dtype=np.float64), self._rows, self.acc, self.weight, self.edges,
               self.has_edge, self.d)

    def result(self) -> dict[str, np.ndarray]:
        """Decimated channels (n_cases, n_out) as float32; angles wrapped to [0, 2 pi) after the
        averaging (averaging wrapped angles across the wrap would be wrong). Call once: the
        accumulators are divided in place."""
        # in place and one float32 copy per channel: a 90 MB temporary cost 0.5 s of page faults
        out = self.acc
        out /= np.maximum(self.weight, 1e-12)[:, None, None]
        if self.d > 1:
            for e, k in ((0, 0), (1, out.shape[0] - 1)):
                if self.has_edge[e]:
                    out[k] = self.edges[e]
        for name in WRAPPED_CHANNELS:
            if name in self.names:
                i = self.names.index(name)
                out[:, i, :] = np.mod(out[:, i, :], 2.0 * np.pi)
        return {name: np.ascontiguousarray(out[:, i, :].T, dtype=np.float32) for i, name in enumerate(self.names)}
