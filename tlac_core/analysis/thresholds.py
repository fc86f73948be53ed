"""Wind-speed-dependent thresholds of the TLAC statistics, as the supervisor computes them.

On the stored estimator signals of baseline runs: the detector statistics of
:mod:`tlac_core.analysis.detector` (supervisor filters, running buffers of T_BS and T_BL), every
sample after the case's transient with a full buffer, binned by the filtered estimated wind
speed (bins centred on the set's mean wind speeds, edges half-way between them, the outer bins
as wide as their neighbour spacing, as for the energy tallies), then the q-quantile per bin
(numpy's linear quantile) over the chosen population (all cases, or NTM only). Between bin
centres the supervisor interpolates linearly; beyond them it holds the end values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tlac_core.analysis.detector import DetectorStatistics, detector_statistics
from tlac_core.analysis.energy import wind_speed_bins
from tlac_core.analysis.runs import RunData
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.schema import ConfigError

__all__ = ["ThresholdResult", "compute_thresholds"]


@dataclass(frozen=True, eq=False)
class ThresholdResult:
    """The threshold table and how many samples each bin held (short and long buffer)."""

    table: ThresholdTable
    counts: np.ndarray  #: (n_bins,) short-buffer samples per bin
    long_counts: np.ndarray  #: (n_bins,) long-buffer samples per bin
    statistics: DetectorStatistics  #: the detector signals of the runs (for plots and the replay)


def compute_thresholds(runs: RunData, params: TlacParams, cutoff: float,
                       statistics: DetectorStatistics | None = None) -> ThresholdResult:
    """The q-quantile thresholds of ``params`` on baseline ``runs`` with the filter ``cutoff`` [Hz]."""
    st = statistics or detector_statistics(runs, cutoff, params.t_bs, params.t_bl)
    pop = np.ones(runs.n_cases, bool) if params.population == "all" else (runs.cases["model"] == "NTM").to_numpy()
    if not pop.any():
        raise ConfigError("population", params.population, "a population with at least one case in the runs")
    centres = np.unique(runs.cases["wind_speed"].to_numpy(float))
    edges = wind_speed_bins(centres)
    after = runs.time[None, :] >= runs.cases["transient"].to_numpy(float)[:, None]
    out, counts = {}, {}
    for name, x, ready in (("mean", st.mean, st.short_ready), ("std", st.std, st.short_ready),
                           ("long_mean", st.long_mean, st.long_ready), ("long_std", st.long_std, st.long_ready)):
        use = after & ready[None, :] & pop[:, None]
        idx = np.digitize(st.u_f, edges) - 1
        values, n = [], []
        for b in range(centres.size):
            sel = use & (idx == b)
            n.append(int(sel.sum()))
            values.append(float(np.quantile(x[sel], params.quantile)) if sel.any() else np.nan)
        out[name], counts[name] = np.array(values), np.array(n)
    for name in ("mean", "std"):
        if np.isnan(out[name]).all():
            raise ConfigError("runs", "no samples", "baseline runs long enough to fill the short buffer "
                              f"(T_BS = {params.t_bs:g} s) after the transient")
        out[name] = _fill(out[name])
    for name, short in (("long_mean", "mean"), ("long_std", "std")):
        # without a full long buffer in a bin (T_BL longer than the runs) the long mode cannot
        # start there anyway; the short threshold stands in
        out[name] = np.where(np.isnan(out[name]), out[short], out[name])
    table = ThresholdTable(wind_speeds=tuple(centres), **{k: tuple(float(v) for v in out[k]) for k in out})
    return ThresholdResult(table, counts["mean"], counts["long_mean"], st)


def _fill(v: np.ndarray) -> np.ndarray:
    """Empty bins take the nearest bin's value."""
    ok = np.flatnonzero(~np.isnan(v))
    return v[ok[np.abs(np.arange(v.size)[:, None] - ok[None, :]).argmin(axis=1)]]
