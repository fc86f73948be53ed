"""Parameter sweeps: a grid of TLAC parameter sets through the runner, as a trade-off table."""

from __future__ import annotations

import itertools
import tomllib
from pathlib import Path

import pandas as pd

from tlac_core.analysis.sweep import tradeoff_table
from tlac_core.control.tlac import TlacParams
from tlac_core.schema import ConfigError, field_specs, from_dict, to_dict
from tlac_core.simulation.setup import Setup
from tlac_core.workflow.reports import report_row, tlac_report
from tlac_core.workflow.tlac import run_tlac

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
          cache_dir=None, thresholds: str = "held-out", ceiling: bool = True, n_boot: int = 200) -> pd.DataFrame:
    """Run every parameter set of ``grid`` closed loop on ``cases``; one row per set with its
    varied parameters, the load changes with their intervals and as a fraction of the ceiling,
    DEL changes, energy losses and derated fractions, and ``pareto`` (AEP-weighted loss vs
    tower-bottom reduction at probability 0.01). Thresholds and ceiling as in
    :func:`~tlac_core.workflow.tlac.run_tlac` (the ceiling runs once per p_lim, band and strategy)."""
    rows = []
    for i, params in enumerate(grid):
        def step(done, total, i=i):
            if progress is not None:
                progress(i + done / max(total, 1), len(grid))
        run = run_tlac(store, params, cases, baseline_setup, executor=executor, progress=step, cache_dir=cache_dir,
                       thresholds=thresholds, ceiling=ceiling)
        rep = tlac_report(run.baseline, run.tlac, replay_s=run.replay.elapsed_s, ceiling=run.ceiling,
                          threshold_mode=run.threshold_mode, threshold_seeds=run.threshold_seeds,
                          evaluation_seeds=run.evaluation_seeds, n_boot=n_boot)
        rows.append({**to_dict(params), "setup": run.prepared.setup.digest, "cutoff_hz": run.prepared.cutoff,
                     **report_row(rep)})
    return tradeoff_table(rows)
