"""Prepare the TLAC supervisor from baseline runs: filter cut-off and thresholds."""

from __future__ import annotations

import dataclasses

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.thresholds import ThresholdResult, compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.simulation.setup import Setup
from tlac_core.simulation.tlac_setup import TlacSetup

__all__ = ["auto_cutoff", "FALLBACK_CUTOFF", "prepare_tlac", "PreparedTlac"]

#: Used when the coherence never falls to 0.5 within the resolved band (documented in the README).
FALLBACK_CUTOFF = 0.08


def auto_cutoff(baseline: RunData) -> float:
    """The frequency where the estimate/actual coherence of the shears falls to 0.5: the mean of
    the delta_v and delta_h crossings (the statistics are built from both), else the fallback."""
    coh = estimation_coherence(baseline)
    values = [coh.crossing[k] for k in ("delta_v", "delta_h") if coh.crossing.get(k) is not None]
    return float(sum(values) / len(values)) if values else FALLBACK_CUTOFF


@dataclasses.dataclass(frozen=True, eq=False)
class PreparedTlac:
    """A TLAC setup ready to run, with the thresholds' details."""

    setup: TlacSetup
    thresholds: ThresholdResult
    cutoff: float


def prepare_tlac(params: TlacParams, baseline_setup: Setup, baseline: RunData,
                 cutoff: float | None = None) -> PreparedTlac:
    """Cut-off (the params', else ``cutoff``, else from the coherence) and thresholds from the
    baseline runs, and the TLAC setup built on ``baseline_setup``."""
    f_c = params.cutoff or cutoff or auto_cutoff(baseline)
    thr = compute_thresholds(baseline, params, f_c)
    base = {f.name: getattr(baseline_setup, f.name) for f in dataclasses.fields(Setup)}
    base["strategy"] = params.strategy
    setup = TlacSetup(**base, tlac=params, thresholds=thr.table, cutoff=f_c)
    return PreparedTlac(setup, thr, f_c)
