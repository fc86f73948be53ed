"""Trade-off of extreme-load reduction against energy loss over parameter sets, and its Pareto front."""

from __future__ import annotations

import numpy as np
import pandas as pd

from tlac_core.schema import ConfigError

__all__ = ["pareto_front", "tradeoff_table"]


def pareto_front(cost: np.ndarray, benefit: np.ndarray) -> np.ndarray:
    """Boolean mask of the points not dominated by another: no other point has lower or equal
    ``cost`` with higher or equal ``benefit`` and is strictly better in one of them."""
    c, b = np.asarray(cost, float), np.asarray(benefit, float)
    if c.shape != b.shape or c.ndim != 1:
        raise ConfigError("cost", c.shape, "1-d arrays of equal length for cost and benefit")
    ok = np.isfinite(c) & np.isfinite(b)
    front = np.zeros(c.size, bool)
    for i in np.flatnonzero(ok):
        dominated = ok & (c <= c[i]) & (b >= b[i]) & ((c < c[i]) | (b > b[i]))
        front[i] = not dominated.any()
    return front


def tradeoff_table(rows: list[dict], cost: str = "energy_loss_aep_pct",
                   benefit: str = "tower_fa_reduction_pct") -> pd.DataFrame:
    """Rows of figures per parameter set as a table with a ``pareto`` column on (cost, benefit)."""
    table = pd.DataFrame(rows)
    if table.empty:
        raise ConfigError("rows", 0, "at least one parameter set")
    for col in (cost, benefit):
        if col not in table:
            raise ConfigError("column", col, "one of " + ", ".join(table.columns))
    table["pareto"] = pareto_front(table[cost].to_numpy(float), table[benefit].to_numpy(float))
    return table
