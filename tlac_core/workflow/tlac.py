"""Prepare the TLAC supervisor from baseline runs: filter cut-off and thresholds."""

from __future__ import annotations

import dataclasses
import time

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.thresholds import ThresholdResult, compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.simulation.setup import Setup
from tlac_core.simulation.tlac_setup import TlacSetup

__all__ = ["auto_cutoff", "FALLBACK_CUTOFF", "prepare_tlac", "PreparedTlac", "TlacRun", "run_tlac"]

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
                 cutoff: float | None = None, statistics=None) -> PreparedTlac:
    """Cut-off (the params', else ``cutoff``, else from the coherence) and thresholds from the
    baseline runs, and the TLAC setup built on ``baseline_setup``. ``statistics`` (the detector
    statistics of these runs for the resolved cut-off and buffers) saves recomputing them."""
    f_c = params.cutoff or cutoff or auto_cutoff(baseline)
    thr = compute_thresholds(baseline, params, f_c, statistics=statistics)
    base = {f.name: getattr(baseline_setup, f.name) for f in dataclasses.fields(Setup)}
    base["strategy"] = params.strategy
    setup = TlacSetup(**base, tlac=params, thresholds=thr.table, cutoff=f_c)
    return PreparedTlac(setup, thr, f_c)


@dataclasses.dataclass(frozen=True, eq=False)
class TlacRun:
    """Baseline and TLAC runs of one case set with one parameter set, and the open-loop replay."""

    baseline: RunData
    prepared: PreparedTlac
    tlac: RunData | None
    replay: object  #: tlac_core.analysis.replay.ReplayResult
    baseline_summary: object = None  #: RunSummary of the baseline phase
    tlac_summary: object = None  #: RunSummary of the closed-loop phase (None without it)


def run_tlac(store, params: TlacParams, cases, baseline_setup: Setup, *, executor=None, progress=None,
             closed_loop: bool = True, cache_dir=None, time_limit: float | None = None,
             batch_size: int | None = None) -> TlacRun:
    """Make sure the baseline runs exist, prepare the supervisor from them, replay it, and (with
    ``closed_loop``) run the cases with TLAC in the loop. ``progress(done, total)`` counts cases
    over both phases; ``batch_size`` cases per task (smaller: finer progress on a pool)."""
    from tlac_core.analysis.replay import replay
    from tlac_core.simulation.runner import DEFAULT_BATCH
    from tlac_core.workflow.runs import ensure_runs, load_runs, missing_cases

    n = len(cases)
    todo_base = len(missing_cases(store, baseline_setup, cases))

    def phase(already: int, todo: int, total: int):
        """Map run_cases' (done incl. stored, n) onto one bar over both phases."""
        if progress is None:
            return None
        return lambda done, _n: progress(already + done - (n - todo), total)

    started = time.perf_counter()

    def left():
        return None if time_limit is None else max(time_limit - (time.perf_counter() - started), 1e-3)

    baseline, base_summary = ensure_runs(store, baseline_setup, cases, executor=executor, cache_dir=cache_dir,
                                         progress=phase(0, todo_base, todo_base + (n if closed_loop else 0)),
                                         time_limit=left(), batch_size=batch_size or DEFAULT_BATCH)
    prepared = prepare_tlac(params, baseline_setup, baseline)
    rep = replay(baseline, params, prepared.setup.thresholds, prepared.cutoff,
                 baseline_setup.turbine.generator.rated_power, statistics=prepared.thresholds.statistics)
    tlac = tlac_summary = None
    if closed_loop:
        todo_tlac = len(missing_cases(store, prepared.setup, cases))
        tlac, tlac_summary = ensure_runs(store, prepared.setup, cases, executor=executor, cache_dir=cache_dir,
                                         progress=phase(todo_base, todo_tlac, todo_base + todo_tlac),
                                         time_limit=left(), batch_size=batch_size or DEFAULT_BATCH)
    elif not missing_cases(store, prepared.setup, cases):
        tlac = load_runs(store, prepared.setup, cases)
    return TlacRun(baseline, prepared, tlac, rep, base_summary, tlac_summary)
