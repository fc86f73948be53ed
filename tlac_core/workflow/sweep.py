"""Parameter sweeps: a grid of TLAC parameter sets through the runner, as a trade-off table.

The closed-loop runs of all sets (and their actuator ceilings) are one batched run over
(parameter set x case) (:func:`~tlac_core.simulation.runner.run_case_sets`): batches mix sets,
the supervisor taking each case's parameters, and every run is stored under the key a separate
run of its set gives, so history and dashboard see the same entries.
"""

from __future__ import annotations

import functools
import itertools
import tomllib
from pathlib import Path

import pandas as pd

from tlac_core.analysis.detector import detector_statistics, filtered_estimates
from tlac_core.analysis.sweep import tradeoff_table
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError, field_specs, from_dict, to_dict
from tlac_core.simulation.setup import Setup
from tlac_core.workflow.reports import report_row, tlac_report
from tlac_core.workflow.tlac import prepare_tlac, run_tlac

__all__ = ["load_grid", "sweep", "MAX_GRID"]

#: Largest number of parameter sets in one sweep (each is a closed-loop run of the case set).
MAX_GRID = 64


def load_grid(path: str | Path, base: TlacParams | None = None) -> list[TlacParams]:
    """Parameter sets from a TOML file: ``[grid]`` lists values per parameter (full factorial);
    an optional ``[base]`` table fixes the others, on top of ``base`` (e.g. a preset; default the
    defaults). Keys as in a TLAC parameter file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("grid", str(path), "an existing TOML file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("grid", str(path), f"valid TOML ({err})") from None
    unknown = set(data) - {"grid", "base"}
    if unknown or "grid" not in data:
        raise ConfigError("grid", sorted(unknown) or "missing", "a [grid] table and an optional [base] table")
    base = from_dict(TlacParams, {**to_dict(base or TlacParams()), **data.get("base", {})}, path="base")
    grid = data["grid"]
    keys = {s.key for s in field_specs(TlacParams).values()}
    for k, v in grid.items():
        if k not in keys:
            raise ConfigError(f"grid.{k}", v, "known keys are " + ", ".join(sorted(keys)))
        if not isinstance(v, list) or not v:
            raise ConfigError(f"grid.{k}", v, "a non-empty list of values")
    size = 1
    for v in grid.values():
        size *= len(v)
    if size > MAX_GRID:
        raise ConfigError("grid", size, f"at most {MAX_GRID} parameter sets")
    names = list(grid)
    base_dict = to_dict(base)
    return [from_dict(TlacParams, {**base_dict, **dict(zip(names, combo, strict=True))}, path="grid")
            for combo in itertools.product(*(grid[k] for k in names))]


def sweep(store, grid: list[TlacParams], cases, baseline_setup: Setup, *, executor=None, progress=None,
          cache_dir=None, thresholds: str = "held-out", ceiling: bool = True, n_boot: int = 200,
          batched: bool = True) -> pd.DataFrame:
    """Run every parameter set of ``grid`` closed loop on ``cases``; one row per set with its
    varied parameters, the load changes with their intervals and as a fraction of the ceiling,
    DEL changes, energy losses and derated fractions, and ``pareto`` (AEP-weighted loss vs
    tower-bottom reduction at probability 0.01). Thresholds and ceiling as in
    :func:`~tlac_core.workflow.tlac.run_tlac` (the ceiling runs once per p_lim, band and strategy).

    ``progress(done, total)`` counts runs (cases) over the baseline and the closed-loop phases.
    ``batched`` False runs each set's closed loop on its own (the previous path, same numbers)."""
    from tlac_core.analysis.replay import replay
    from tlac_core.simulation.runner import run_case_sets, run_cases
    from tlac_core.workflow.evaluation import ceiling_setup
    from tlac_core.workflow.runs import load_runs

    cases = list(cases)
    if not grid:
        raise ConfigError("grid", 0, "at least one parameter set")
    # phase 1: baseline runs (the first set computes them), cut-offs, thresholds and replays per set
    closed = len(grid) * len(cases) * (2 if ceiling else 1)  # estimate until the ceilings are known
    phase1 = [0.0]

    def report_baseline(done, total):
        phase1[0] = total
        if progress is not None:
            progress(done, total + closed)

    first = run_tlac(store, grid[0], cases, baseline_setup, executor=executor, progress=report_baseline,
                     cache_dir=cache_dir, thresholds=thresholds, closed_loop=False, ceiling=False)
    rated = baseline_setup.turbine.generator.rated_power
    prepared, replay_s = [first.prepared], [first.replay.elapsed_s]
    # the automatic cut-off depends on the threshold runs alone: resolved once for every set
    auto = None if grid[0].cutoff else first.prepared.cutoff
    # the low-passed estimates of the two run sets at the last cut-off: sets that share it share them
    low_passed = functools.lru_cache(maxsize=2)(filtered_estimates)

    def statistics(runs, f_c, params):
        return detector_statistics(runs, f_c, params.t_bs, params.t_bl, filtered=low_passed(runs, f_c))

    for params in grid[1:]:  # the same baseline and threshold runs: loaded once, not per set
        f_c = params.cutoff or auto
        prep = prepare_tlac(params, baseline_setup, first.threshold_runs, cutoff=auto,
                            statistics=None if f_c is None else statistics(first.threshold_runs, f_c, params))
        if auto is None and not params.cutoff:
            auto = prep.cutoff
        stats = (prep.thresholds.statistics if first.threshold_mode == "in-sample"
                 else statistics(first.baseline, prep.cutoff, params))
        prepared.append(prep)
        replay_s.append(replay(first.baseline, params, prep.setup.thresholds, prep.cutoff, rated,
                               statistics=stats).elapsed_s)
    ceilings = [ceiling_setup(p, baseline_setup, pr.cutoff) if ceiling else None
                for p, pr in zip(grid, prepared, strict=True)]
    # phase 2: every set's closed loop and the distinct ceilings, one run over (set x case)
    jobs = [(pr.setup, cases) for pr in prepared]
    jobs += list({c.digest: (c, cases) for c in ceilings if c is not None}.values())

    def step(done, total):
        if progress is not None:
            progress(phase1[0] + done, phase1[0] + total)

    if batched:
        run_case_sets(jobs, store, executor=executor, cache_dir=cache_dir, progress=step)
    else:
        for k, (setup, job_cases) in enumerate(jobs):
            run_cases(job_cases, setup, store, executor=executor, cache_dir=cache_dir,
                      progress=lambda d, _t, k=k: step(k * len(cases) + d, len(jobs) * len(cases)))
    rows = []
    for params, prep, ceil, rep_s in zip(grid, prepared, ceilings, replay_s, strict=True):
        rep = tlac_report(first.baseline, load_runs(store, prep.setup, cases), replay_s=rep_s,
                          ceiling=None if ceil is None else load_runs(store, ceil, cases),
                          threshold_mode=first.threshold_mode, threshold_seeds=first.threshold_seeds,
                          evaluation_seeds=first.evaluation_seeds, n_boot=n_boot)
        rows.append({**to_dict(params), "setup": prep.setup.digest, "cutoff_hz": prep.cutoff, **report_row(rep)})
    return tradeoff_table(rows)
