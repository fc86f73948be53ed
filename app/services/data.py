"""The data side of the services: one :class:`Services` per app process over one store and case set.

Results are tlac_core's own result objects (RunData, ReplayResult, ...), handed to
the figure builders as they are. What is expensive is memoised in this process (bounded LRU,
one computation per key even under concurrent requests):

- the baseline runs of the case set (RunData), the estimation and separation results;
- the auto cut-off (coherence of the baseline);
- the detector statistics per (cut-off, T_BS, T_BL), the thresholds per (cut-off, T_BS, T_BL,
  q, population), the replay per parameter set: the preview of a slider move reuses them;
- the prepared TLAC setup per parameter set and its closed-loop runs per setup digest;
- exceedance curves (fit and seed bootstrap) and reports per setup digest.

Closed-loop results live only in the tlac_core store (keyed by case and setup, which holds the
parameters and thresholds), never in the Dash job cache: returning to a parameter set that was
run is a store lookup.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from app.services.errors import BaselineMissing
from app.services.history import HistoryMixin
from app.services.imported import ImportedMixin
from app.services.memo import Memo
from app.services.params import params_key
from tlac_core.analysis.detector import detector_statistics, filtered_estimates
from tlac_core.analysis.energy import aep_loss, derating_events, energy_loss
from tlac_core.analysis.estimation_error import estimation_errors
from tlac_core.analysis.exceedance import compare, exceedance, extremes
from tlac_core.analysis.replay import replay
from tlac_core.analysis.separation import separation
from tlac_core.analysis.thresholds import compute_thresholds
from tlac_core.control.tlac import TlacParams
from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError
from tlac_core.simulation.cases import CaseSet, resolve_case_set
from tlac_core.simulation.runner import DEFAULT_BATCH, process_pool
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.evaluation import THRESHOLD_MODES, check_disjoint, held_out_cases, seeds_of, setup_covering
from tlac_core.workflow.reports import tlac_report
from tlac_core.workflow.runs import ensure_runs, load_runs, run_keys
from tlac_core.workflow.set_coherence import stored_coherence
from tlac_core.workflow.tlac import auto_cutoff, prepare_tlac, run_tlac

__all__ = ["Services", "Preview", "ClosedLoop", "ExceedanceView", "EnergyView", "BaselineMissing",
           "EXCEEDANCE_PROBABILITIES", "THRESHOLD_MODES", "DEFAULT_THRESHOLD_MODE"]

#: Thresholds are fitted on the held-out threshold set unless the panel asks for in-sample.
DEFAULT_THRESHOLD_MODE = "held-out"

#: Exceedance probabilities (per 100 s segment) offered for the load-change table.
EXCEEDANCE_PROBABILITIES = (0.1, 0.05, 0.01, 0.001)


@dataclasses.dataclass(frozen=True, eq=False)
class Preview:
    """The open-loop replay of a parameter set on the baseline runs."""

    params: TlacParams
    cutoff: float  #: [Hz] the filter cut-off used
    cutoff_auto: bool  #: True when it came from the coherence
    thresholds: Any  #: tlac_core.analysis.thresholds.ThresholdResult
    replay: Any  #: tlac_core.analysis.replay.ReplayResult
    threshold_mode: str = DEFAULT_THRESHOLD_MODE  #: "held-out" or "in-sample"

    @property
    def summary(self) -> dict[str, float | None]:
        """Predicted derated time fractions and energy cost [%] per DLC."""
        by = self.replay.by_dlc
        return {"derated_ntm": by["ntm"]["derated_fraction"], "derated_etm": by["etm"]["derated_fraction"],
                "energy_ntm_pct": by["ntm"]["energy_cost_pct"], "energy_etm_pct": by["etm"]["energy_cost_pct"],
                "cutoff_hz": self.cutoff, "replay_s": self.replay.elapsed_s}


@dataclasses.dataclass(frozen=True, eq=False)
class ClosedLoop:
    """Baseline and closed-loop TLAC runs of the case set for one parameter set."""

    params: TlacParams
    setup_digest: str
    cutoff: float
    baseline: Any  #: RunData
    tlac: Any  #: RunData
    threshold_mode: str = DEFAULT_THRESHOLD_MODE


@dataclasses.dataclass(frozen=True, eq=False)
class ExceedanceView:
    """Exceedance curves per load channel (baseline, TLAC or None) and the load change table."""

    baseline: Mapping[str, Any]
    tlac: Mapping[str, Any] | None
    compare: pd.DataFrame | None


@dataclasses.dataclass(frozen=True, eq=False)
class EnergyView:
    loss: Any  #: EnergyLoss
    aep: Any  #: AEPLoss
    events: pd.DataFrame


def _mode(mode: str | None) -> str:
    """A threshold mode, checked (None: the default)."""
    if mode is None:
        return DEFAULT_THRESHOLD_MODE
    if mode not in THRESHOLD_MODES:
        raise ConfigError("thresholds", mode, "one of " + ", ".join(THRESHOLD_MODES))
    return mode


@contextlib.contextmanager
def _executor(workers: int):
    """None (run in this process) for one worker, else a pool of ``workers`` spawned processes."""
    if workers <= 1:
        yield None
        return
    ex = process_pool(workers)
    try:
        yield ex
    except BaseException:  # a cancel or a timeout: stop now, not after the batches under way
        for proc in list((getattr(ex, "_processes", None) or {}).values()):
            with contextlib.suppress(Exception):
                proc.terminate()
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    ex.shutdown(wait=True)


class Services(HistoryMixin, ImportedMixin):
    """The data of one case set in one store, for one app process.

    ``cache_dir`` None is tlac_core's default store (``$TLAC_CACHE_DIR`` or ``cached_runs/``);
    ``case_set`` is ``reference`` or a case-matrix TOML path; ``threshold_set`` the held-out set
    the thresholds are fitted on (a CaseSet, a TOML path, or None for tlac_core's threshold set of
    ``case_set``, as ``tlac report tlac`` uses; its seeds must be disjoint from ``case_set``'s).
    Every method that depends on thresholds takes ``mode``: "held-out" (default) or "in-sample"
    (the evaluated set's own baseline runs; optimistic, labelled as such). Raises ConfigError for
    a bad case set and StoreError for a store that cannot be opened.
    """

    def __init__(self, cache_dir: str | os.PathLike | None = None, case_set: str = "reference", *,
                 threshold_set: CaseSet | str | None = None, n_boot: int = 200):
        self.cache_dir = resolve_cache_dir(cache_dir)
        #: what builds the same services in another process (the result report's)
        self.init_args = (str(self.cache_dir), case_set, threshold_set, int(n_boot))
        self.store = Store(self.cache_dir)
        self.case_set = resolve_case_set(case_set)
        self.case_set_name = case_set
        self.cases = self.case_set.cases()
        if threshold_set is None:
            self.threshold_cases = held_out_cases(self.cases)
        else:
            ts = resolve_case_set(threshold_set) if isinstance(threshold_set, str) else threshold_set
            self.threshold_cases = ts.cases()
        check_disjoint(self.threshold_cases, self.cases)
        self.setup = default_setup()
        self.threshold_setup = setup_covering(self.setup, self.threshold_cases)
        self.rated_power = float(self.setup.turbine.generator.rated_power)
        self.n_boot = int(n_boot)
        self._one = Memo(16)  # singletons: baseline, estimation, separation, cutoff, curves
        self._stats = Memo(8)  # detector statistics: (n_cases, n_t) arrays, a few MB each
        self._filtered = Memo(4)  # low-passed estimates: (3, n_cases, n_t), 6-10 MB each
        self._thresholds = Memo(32)
        self._preview = Memo(64)
        self._prepared = Memo(64)
        self._closed = Memo(4)  # closed-loop RunData, tens of MB for the reference set
        self._curves = Memo(8)
        self._reports = Memo(256)
        self._energy = Memo(8)
        self._setup_keys = Memo(128)
        self._digests = Memo(256)

    # ------------------------------------------------------------------ the case set
    @property
    def store_root(self) -> Path:
        return self.store.root

    @property
    def writable(self) -> bool:
        return self.store.writable

    def case_labels(self) -> list[str]:
        """Labels of the cases, in the set's order (the case pickers' options)."""
        return [c.label for c in self.cases]

    def case_set_description(self) -> str:
        cs = self.case_set
        return (f"{cs.name}: {len(self.cases)} cases ({'/'.join(cs.models)}, "
                f"{', '.join(f'{u:g}' for u in cs.wind_speeds)} m/s, {len(cs.seeds)} seeds, "
                f"{cs.duration:g} s with {cs.transient:g} s transient)")

    def seeds(self) -> list[int]:
        """The evaluated set's seeds."""
        return seeds_of(self.cases)

    def threshold_seeds(self, mode: str = DEFAULT_THRESHOLD_MODE) -> list[int]:
        """The seeds of the baseline runs the thresholds of ``mode`` are fitted on."""
        return seeds_of(self.threshold_cases) if _mode(mode) == "held-out" else self.seeds()

    def threshold_note(self, mode: str = DEFAULT_THRESHOLD_MODE) -> str:
        """Where the thresholds come from, with both seed lists, as the views label them."""
        ev = ", ".join(map(str, self.seeds()))
        if _mode(mode) == "in-sample":
            return (f"Thresholds in-sample: fitted on the evaluated set's own baseline runs (seeds {ev}), so the "
                    "load reductions are optimistic.")
        thr = self.threshold_cases
        speeds = ", ".join(f"{u:g}" for u in sorted({c.wind_speed for c in thr}))
        return (f"Thresholds held out: fitted on the threshold set's {len(thr)} baseline runs (seeds "
                f"{', '.join(map(str, self.threshold_seeds()))}; {speeds} m/s); evaluated on seeds {ev}.")

    def _keys(self, setup) -> list[str]:
        """Store keys of the set's cases run with ``setup`` (computed once per setup)."""
        return self._setup_keys.get(setup.digest, lambda: run_keys(self.store, setup, self.cases))

    def _missing(self, setup) -> int:
        """How many of the set's cases run with ``setup`` the store lacks (cheap after the first
        call: the same test as workflow.runs.missing_cases on memoised keys)."""
        return sum(not self.store.contains(k) for k in self._keys(setup))

    def threshold_missing(self) -> int:
        """How many baseline runs of the held-out threshold set the store lacks."""
        return self._missing_threshold()

    def baseline_inputs(self) -> tuple[list[str], list[str]]:
        """The store keys of the evaluated baseline runs and of the threshold set's, in case order:
        what every baseline-only result derives from (an entry's content is fixed by its key)."""
        return self._keys(self.setup), self._threshold_keys()

    def _threshold_keys(self) -> list[str]:
        return self._setup_keys.get(("thr", self.threshold_setup.digest),
                                    lambda: run_keys(self.store, self.threshold_setup, self.threshold_cases))

    def _missing_threshold(self) -> int:
        return sum(not self.store.contains(k) for k in self._threshold_keys())

    def baseline_status(self) -> tuple[int, int]:
        """(missing, total) baseline runs of the first-use build: the case set's and the held-out
        threshold set's."""
        return (self._missing(self.setup) + self._missing_threshold(),
                len(self.cases) + len(self.threshold_cases))

    def baseline_ready(self) -> bool:
        if self._one.peek("baseline") is not None and self._one.peek("threshold-baseline") is not None:
            return True
        return self.baseline_status()[0] == 0

    def _batch_size(self, workers: int) -> int:
        """Cases per task of a job: the runner's default, as ``tlac simulate`` (the tasks report
        their time steps, so the bar moves within a batch), or fewer so that a small set still
        keeps every worker busy (batching does not change the numbers)."""
        return max(1, min(DEFAULT_BATCH, -(-len(self.cases) // max(workers, 1))))

    def build_baseline(self, progress: Callable[[float, int], None] | None = None, workers: int = 1) -> dict:
        """Run the missing baseline cases of the threshold set, then of the case set (first use);
        ``progress(done, total)`` over both; ``workers`` as in :meth:`run_closed_loop`."""
        n_thr = self._missing_threshold()
        total = n_thr + self._missing(self.setup)
        out: dict = {}
        with _executor(workers) as ex:
            for setup, cases, before, size in ((self.threshold_setup, self.threshold_cases, 0, n_thr),
                                               (self.setup, self.cases, n_thr, total - n_thr)):
                n_cases = len(cases)

                def step(done, _n, before=before, size=size, n_cases=n_cases):
                    if progress is not None:  # run_cases counts stored cases as done: skip them
                        progress(max(0.0, before + done - (n_cases - size)), total)
                _, summary = ensure_runs(self.store, setup, cases, progress=step, executor=ex,
                                         cache_dir=self.cache_dir, batch_size=self._batch_size(workers))
                for k in ("cases", "computed", "from_store", "wall_s"):
                    out[k] = out.get(k, 0) + summary.as_dict()[k]
        self._one.clear()
        return out

    def threshold_baseline(self):
        """The held-out threshold set's baseline runs (RunData); BaselineMissing before the build."""
        def load():
            missing = self._missing_threshold()
            if missing:
                raise BaselineMissing(missing, len(self.threshold_cases))
            return load_runs(self.store, self.threshold_setup, self.threshold_cases)
        return self._one.get("threshold-baseline", load)

    def _source(self, mode: str):
        """The baseline runs the thresholds (and the automatic cut-off) of ``mode`` come from."""
        return self.threshold_baseline() if _mode(mode) == "held-out" else self.baseline()

    def baseline(self):
        """The baseline runs (RunData); raises BaselineMissing before the first-use build."""
        def load():
            missing = self._missing(self.setup)
            if missing:
                raise BaselineMissing(missing, len(self.cases))
            return load_runs(self.store, self.setup, self.cases)
        return self._one.get("baseline", load)

    # ------------------------------------------------------------------ estimation, separation
    def coherence(self):
        """Estimate/actual coherence of the baseline runs (CoherenceResult)."""
        return self._one.get("coherence", lambda: self._stored_coherence(self._keys(self.setup), self.baseline()))

    def _stored_coherence(self, keys: list[str], runs):
        return stored_coherence(self.store.root, keys, runs, write=self.store.writable)

    def estimation_errors(self):
        """Estimation error statistics per channel (dict of EstimationError)."""
        return self._one.get("errors", lambda: estimation_errors(self.baseline()))

    def separation(self):
        """ETM/NTM separation of the estimated segment statistics (SeparationResult)."""
        return self._one.get("separation", lambda: separation(self.baseline(), estimated=True))

    def auto_cutoff(self, mode: str = DEFAULT_THRESHOLD_MODE) -> float:
        """Cut-off where the coherence of the shears falls to 0.5 [Hz], on the runs the
        thresholds of ``mode`` come from (as run_tlac resolves it)."""
        m = _mode(mode)

        def compute() -> float:
            if m == "held-out":
                return auto_cutoff(self._source(m), self._stored_coherence(self._threshold_keys(),
                                                                           self.threshold_baseline()))
            return auto_cutoff(self._source(m), self.coherence())
        return self._one.get(("cutoff", m), compute)

    # ------------------------------------------------------------------ the replay preview
    def cutoff_of(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE) -> float:
        return float(params.cutoff) if params.cutoff else self.auto_cutoff(mode)

    def detector_statistics(self, cutoff: float, t_bs: float, t_bl: float, runs: str = "baseline"):
        """Detector statistics of the evaluated baseline (``runs`` "baseline") or of the threshold
        set (``"threshold"``), memoised per cut-off and buffer lengths."""
        data = self.threshold_baseline if runs == "threshold" else self.baseline
        # the low-passed estimates depend on the cut-off alone: a buffer-length move reuses them
        filtered = self._filtered.get((runs, round(cutoff, 12)), lambda: filtered_estimates(data(), cutoff))
        return self._stats.get((runs, round(cutoff, 12), t_bs, t_bl),
                               lambda: detector_statistics(data(), cutoff, t_bs, t_bl, filtered=filtered))

    def _source_statistics(self, params: TlacParams, mode: str):
        f_c = self.cutoff_of(params, mode)
        return self.detector_statistics(f_c, params.t_bs, params.t_bl,
                                        "threshold" if _mode(mode) == "held-out" else "baseline")

    def thresholds(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE):
        """The threshold table of ``params`` (ThresholdResult) fitted as ``mode`` says."""
        m = _mode(mode)
        f_c = self.cutoff_of(params, m)
        key = (m, round(f_c, 12), params.t_bs, params.t_bl, params.quantile, params.population)
        return self._thresholds.get(key, lambda: compute_thresholds(
            self._source(m), params, f_c, statistics=self._source_statistics(params, m)))

    def preview(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE) -> Preview:
        """The detector replayed open loop on the evaluated baseline: derated fractions, energy
        cost, thresholds (no closed-loop run)."""
        m = _mode(mode)

        def compute():
            f_c = self.cutoff_of(params, m)
            thr = self.thresholds(params, m)
            rep = replay(self.baseline(), params, thr.table, f_c, self.rated_power,
                         statistics=self.detector_statistics(f_c, params.t_bs, params.t_bl))
            return Preview(params, f_c, not params.cutoff, thr, rep, m)
        return self._preview.get((m, params_key(params)), compute)

    # ------------------------------------------------------------------ closed loop
    def prepared(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE):
        """The TLAC setup of ``params`` with thresholds of ``mode`` (PreparedTlac; the same setup
        as run_tlac builds, so it names the stored runs)."""
        m = _mode(mode)

        def compute():
            f_c = self.cutoff_of(params, m)
            return prepare_tlac(params, self.setup, self._source(m), cutoff=f_c,
                                statistics=self._source_statistics(params, m))

        return self._prepared.get((m, params_key(params)), compute)

    def setup_digest(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE) -> str:
        m = _mode(mode)
        return self._digests.get((m, params_key(params)), lambda: self.prepared(params, m).setup.digest)

    def closed_loop_status(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE) -> tuple[int, int]:
        """(missing, total) closed-loop runs of ``params`` in the store."""
        return self._missing(self.prepared(params, mode).setup), len(self.cases)

    def closed_loop(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE) -> ClosedLoop | None:
        """The stored closed-loop runs of ``params``, or None when they are not (all) there."""
        m = _mode(mode)
        prep = self.prepared(params, m)
        digest = self.setup_digest(params, m)
        hit = self._closed.peek(digest)
        if hit is None and self._missing(prep.setup):
            return None
        tlac = self._closed.get(digest, lambda: load_runs(self.store, prep.setup, self.cases))
        return ClosedLoop(params, digest, prep.cutoff, self.baseline(), tlac, m)

    def run_closed_loop(self, params: TlacParams, progress: Callable[[float, int], None] | None = None,
                        workers: int = 1, mode: str = DEFAULT_THRESHOLD_MODE) -> dict:
        """Run the case set closed loop with ``params`` (missing cases only; results go to the
        store). ``progress(done, total)`` counts cases; raising from it stops the run. With
        ``workers`` > 1 the batches run on a pool of that many processes (progress then moves
        per finished batch of cases)."""
        m = _mode(mode)
        thr_cases = self.threshold_cases if m == "held-out" else None
        # the server has the baseline and its replay; the job reads the new runs back once, which
        # leaves their snapshot for the server's first read of them
        with _executor(workers) as ex:
            run = run_tlac(self.store, params, self.cases, self.setup, progress=progress, executor=ex,
                           cache_dir=self.cache_dir, batch_size=self._batch_size(workers),
                           thresholds=m, threshold_cases=thr_cases, replay=False)
        s = run.tlac_summary
        return {"setup": run.prepared.setup.digest, "cases": s.cases, "computed": s.computed,
                "from_store": s.from_store, "wall_s": s.wall_s, "thresholds": m}

    # ------------------------------------------------------------------ exceedance, energy
    def _curves_of(self, key: str, runs):
        return self._curves.get(key, lambda: exceedance(extremes(runs), n_boot=self.n_boot, seed=0))

    def exceedance(self, params: TlacParams | None, probabilities: tuple[float, ...] = (0.1, 0.01),
                   mode: str = DEFAULT_THRESHOLD_MODE) -> ExceedanceView:
        """Exceedance curves of the baseline and (when run) of TLAC with ``params``, and the fitted
        load change at ``probabilities`` (per 100 s segment)."""
        base = self._curves_of("baseline", self.baseline())
        cl = self.closed_loop(params, mode) if params is not None else None
        if cl is None:
            return ExceedanceView(base, None, None)
        tl = self._curves_of(cl.setup_digest, cl.tlac)
        return ExceedanceView(base, tl, compare(base, tl, probabilities=tuple(probabilities)))

    def energy(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE) -> EnergyView | None:
        """Energy loss per DLC and wind speed, AEP-weighted, and per derating event (None before
        a closed-loop run of ``params``)."""
        cl = self.closed_loop(params, mode)
        if cl is None:
            return None

        def compute():
            return EnergyView(energy_loss(cl.baseline, cl.tlac),
                              aep_loss(cl.baseline, cl.tlac, turbine_class=self.case_set.turbine_class),
                              derating_events(cl.tlac, cl.baseline))
        return self._energy.get(cl.setup_digest, compute)

    # ------------------------------------------------------------------ reports, history
    def report(self, params: TlacParams, mode: str = DEFAULT_THRESHOLD_MODE, *,
               intervals: bool = False) -> dict | None:
        """tlac_report of the stored closed-loop runs of ``params`` (None when not run): point
        estimates only (History builds many), or with ``intervals`` the evaluated report with its
        90 % paired-seed bootstrap intervals (``n_boot`` resamples; the result strip)."""
        m = _mode(mode)
        cl = self.closed_loop(params, m)
        if cl is None:
            return None
        n_boot = self.n_boot if intervals else 0
        return self._reports.get((cl.setup_digest, n_boot), lambda: tlac_report(
            cl.baseline, cl.tlac, turbine_class=self.case_set.turbine_class, threshold_mode=m,
            threshold_seeds=self.threshold_seeds(m), evaluation_seeds=self.seeds(), n_boot=n_boot))

    # ------------------------------------------------------------------ start-up
    def warm_up(self, stage: str = "all") -> None:
        """Compute ahead what the views need: ``preview`` the baseline runs and the default
        preview, ``estimation`` the first tab's results, ``rest`` the other tabs' baseline
        results (``separation`` and ``exceedance``, the slowest, on their own), or ``all``."""
        try:
            self.baseline()
            self.threshold_baseline()
        except BaselineMissing:
            return
        params = TlacParams()
        if stage in ("preview", "all"):
            self.preview(params)
        if stage in ("estimation", "all"):
            self.coherence()
            self.estimation_errors()
        if stage in ("separation", "rest", "all"):
            self.closed_loop_status(params)
            self.separation()
        if stage in ("exceedance", "rest", "all"):
            self._curves_of("baseline", self.baseline())
