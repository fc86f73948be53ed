"""Prepare the TLAC supervisor from baseline runs: filter cut-off and thresholds."""

from __future__ import annotations

import dataclasses
import time

from tlac_core.analysis.coherence import CoherenceResult, estimation_coherence
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.thresholds import ThresholdResult, compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError
from tlac_core.simulation.setup import Setup
from tlac_core.simulation.tlac_setup import TlacSetup

__all__ = ["auto_cutoff", "FALLBACK_CUTOFF", "prepare_tlac", "PreparedTlac", "TlacRun", "run_tlac"]

#: Used when the coherence never falls to 0.5 within the resolved band (documented in the README).
FALLBACK_CUTOFF = 0.08


def auto_cutoff(baseline: RunData, coherence: CoherenceResult | None = None) -> float:
    """The frequency where the estimate/actual coherence of the shears falls to 0.5: the mean of
    the delta_v and delta_h crossings (the statistics are built from both), else the fallback.
    ``coherence``: the coherence of ``baseline`` when the caller has it (e.g. stored_coherence)."""
    coh = coherence if coherence is not None else estimation_coherence(baseline)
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
    """Baseline and TLAC runs of one case set with one parameter set, the open-loop replay, and
    what the evaluation needs besides: the threshold set's runs and the actuator ceiling."""

    baseline: RunData | None  #: None when neither the replay nor in-sample thresholds read it
    prepared: PreparedTlac
    tlac: RunData | None
    replay: object  #: tlac_core.analysis.replay.ReplayResult (None when not asked for)
    baseline_summary: object = None  #: RunSummary of the baseline phase
    tlac_summary: object = None  #: RunSummary of the closed-loop phase (None without it)
    threshold_mode: str = "held-out"  #: "held-out" or "in-sample"
    threshold_seeds: tuple[int, ...] = ()
    evaluation_seeds: tuple[int, ...] = ()
    threshold_runs: RunData | None = None  #: baseline runs the thresholds came from
    ceiling: RunData | None = None  #: closed-loop runs of the actuator ceiling
    ceiling_setup: TlacSetup | None = None
    wall_s: dict = dataclasses.field(default_factory=dict)  #: wall time per phase [s] (computing only)


def run_tlac(store, params: TlacParams, cases, baseline_setup: Setup, *, executor=None, progress=None,
             closed_loop: bool = True, cache_dir=None, time_limit: float | None = None,
             batch_size: int | None = None, thresholds: str = "held-out", threshold_cases=None,
             ceiling: bool = False, load_closed_loop: bool = True, replay: bool = True) -> TlacRun:
    """Make sure the baseline runs exist, prepare the supervisor, replay it, and (with
    ``closed_loop``) run the cases with TLAC in the loop. ``progress(done, total)`` counts cases
    over all phases; ``batch_size`` cases per task (smaller: finer progress on a pool).

    ``thresholds`` "held-out" (default) fits cut-off and thresholds on the baseline runs of
    ``threshold_cases`` (default :func:`~tlac_core.workflow.evaluation.held_out_cases`; seeds
    must be disjoint from ``cases``'); "in-sample" on the evaluated cases themselves. With
    ``ceiling`` the actuator ceiling runs too (closed loop, cached like any run). Without
    ``load_closed_loop`` the closed-loop runs are stored but not read back (``tlac`` is None):
    for a caller that only needs them stored. Without ``replay`` the open-loop replay is left out
    (``replay`` None), and with held-out thresholds the evaluated set's baseline runs are not read
    (``baseline`` None)."""
    from tlac_core.analysis.replay import replay as replay_of
    from tlac_core.simulation.runner import DEFAULT_BATCH
    from tlac_core.workflow.evaluation import (
        THRESHOLD_MODES,
        ceiling_setup,
        check_disjoint,
        held_out_cases,
        seeds_of,
        setup_covering,
    )
    from tlac_core.workflow.runs import ensure_runs, load_runs, missing_cases, run_keys
    from tlac_core.workflow.set_coherence import stored_coherence

    if thresholds not in THRESHOLD_MODES:
        raise ConfigError("thresholds", thresholds, "one of " + ", ".join(THRESHOLD_MODES))
    if thresholds == "in-sample":
        if threshold_cases is not None:
            raise ConfigError("threshold_cases", len(threshold_cases), "None with thresholds='in-sample'")
        thr_cases = list(cases)
    else:
        thr_cases = list(threshold_cases) if threshold_cases is not None else held_out_cases(cases)
        check_disjoint(thr_cases, cases)
    n = len(cases)
    batch = batch_size or DEFAULT_BATCH
    thr_setup = setup_covering(baseline_setup, thr_cases) if thresholds == "held-out" else baseline_setup
    todo = {"threshold": len(missing_cases(store, thr_setup, thr_cases)) if thresholds == "held-out" else 0,
            "baseline": len(missing_cases(store, baseline_setup, cases))}
    # the closed-loop phases are counted as n until their setups are known
    total = [todo["threshold"] + todo["baseline"] + (n if closed_loop else 0) + (n if ceiling else 0)]
    done_before = [0]

    def phase(size: int, todo_here: int):
        """Map run_cases' (done incl. stored, size) onto one bar over all phases."""
        if progress is None:
            return None
        already = done_before[0]
        done_before[0] += todo_here
        return lambda done, _n: progress(already + done - (size - todo_here), total[0])

    started = time.perf_counter()
    wall: dict[str, float] = {}

    def left():
        return None if time_limit is None else max(time_limit - (time.perf_counter() - started), 1e-3)

    def run(setup, which, todo_here, case_list, load=True):
        t0 = time.perf_counter()
        runs, summary = ensure_runs(store, setup, case_list, executor=executor, cache_dir=cache_dir,
                                    progress=phase(len(case_list), todo_here), time_limit=left(), batch_size=batch,
                                    load=load)
        if todo_here:
            wall[which] = time.perf_counter() - t0
        return runs, summary

    thr_runs = None
    if thresholds == "held-out":
        thr_runs, _ = run(thr_setup, "threshold_baseline", todo["threshold"], thr_cases)
    # the evaluated set's runs are read for the replay, and for in-sample thresholds
    baseline, base_summary = run(baseline_setup, "baseline", todo["baseline"], cases,
                                 load=replay or thr_runs is None)
    source = thr_runs if thr_runs is not None else baseline
    cutoff = None
    if not params.cutoff:  # the coherence of the source set is kept in the store beside its snapshot
        src_setup, src_cases = (thr_setup, thr_cases) if thr_runs is not None else (baseline_setup, cases)
        coh = stored_coherence(getattr(store, "root", None), run_keys(store, src_setup, src_cases), source,
                               write=getattr(store, "writable", True))
        cutoff = auto_cutoff(source, coh)
    prepared = prepare_tlac(params, baseline_setup, source, cutoff=cutoff)
    # the replay is on the evaluated baseline: its own detector statistics (not the threshold set's)
    stats = prepared.thresholds.statistics if thr_runs is None else None
    rep = replay_of(baseline, params, prepared.setup.thresholds, prepared.cutoff,
                    baseline_setup.turbine.generator.rated_power, statistics=stats) if replay else None
    tlac = tlac_summary = None
    if closed_loop:
        todo_tlac = len(missing_cases(store, prepared.setup, cases))
        total[0] -= n - todo_tlac
        tlac, tlac_summary = run(prepared.setup, "tlac", todo_tlac, cases, load_closed_loop)
    elif not missing_cases(store, prepared.setup, cases):
        tlac = load_runs(store, prepared.setup, cases)
    ceil_runs = ceil_setup = None
    if ceiling:
        ceil_setup = ceiling_setup(params, baseline_setup, prepared.cutoff)
        todo_ceil = len(missing_cases(store, ceil_setup, cases))
        total[0] -= n - todo_ceil
        ceil_runs, _ = run(ceil_setup, "ceiling", todo_ceil, cases)
    return TlacRun(baseline, prepared, tlac, rep, base_summary, tlac_summary, thresholds,
                   tuple(seeds_of(thr_cases)), tuple(seeds_of(cases)), source, ceil_runs, ceil_setup, wall)
