"""The set's cases ranked by where TLAC does something: derated time and the change of each
case's extreme loads (the case picker, and the default case of the case-level views).

One row per case of the evaluated set, in the set's order (``case`` = row of the baseline runs):

- ``derated_replay`` [-]: fraction of the post-transient time the detector's replay derates
  (``ReplayResult.derated_fraction``: open loop, there before any run);
- ``derated_closed`` [-]: the same in the stored closed-loop runs of the set (NaN before a run):
  the summed durations of ``analysis.energy.derating_events`` over the post-transient time
  (both count P_sp < 1 - 1e-9 after the transient, sample and hold);
- ``<load>_change_pct`` [%] for ``tower_fa``, ``blade_flap``, ``shaft``: the change of the
  case's run maximum, 100 (max_TLAC - max_baseline) / max_baseline, on the block maxima per run
  of ``analysis.exceedance.extremes`` paired by ``analysis.load_change.paired_blocks`` (NaN
  before a run). One case's maximum, not a load at an exceedance probability: it says where
  the load moved, the Exceedance view says by how much the design load did;
- ``energy_loss_pct`` [%]: ``analysis.energy.energy_loss`` per case (NaN before a run).

Ranking (:func:`rank_cases`): by derated time, longest first (the closed loop's once the set
has been run, else the replay's prediction); by a load, the largest change in magnitude first
(a reduction or an increase: both are where something happens). Ties keep the set's order.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from app.services.memo import Memo
from app.services.params import params_key
from tlac_core.analysis.energy import derating_events, energy_loss, match_cases
from tlac_core.analysis.exceedance import extremes
from tlac_core.analysis.load_change import paired_blocks
from tlac_core.analysis.segments import post_transient_start
from tlac_core.schema import ConfigError
from tlac_core.workflow.reports import LOAD_NAMES

__all__ = ["RANKINGS", "LOADS", "case_table", "rank_cases", "top_case", "ranking_basis"]

#: report load name -> the extreme channel and how the picker names it
LOADS = {"tower_fa": "tower-bottom fore-aft", "blade_flap": "blade-root flap", "shaft": "shaft resultant"}
#: ranking key -> what the picker calls it
RANKINGS = {"derated": "derated time", **{k: f"{v} change" for k, v in LOADS.items()}}
CASE_COLUMNS = ("case", "label", "model", "wind_speed", "seed", "direction_deg")
_TABLES = Memo(16)


def _closed_columns(baseline, tlac) -> dict[str, np.ndarray]:
    """Per baseline case: closed-loop derated fraction, load changes, energy loss."""
    n = baseline.n_cases
    to_tlac = match_cases(baseline, tlac)
    events = derating_events(tlac, baseline)
    seconds = np.zeros(tlac.n_cases)
    if not events.empty:
        by = events.groupby("case")["duration"].sum()
        seconds[by.index.to_numpy(int)] = by.to_numpy(float)
    post = (tlac.time.size - post_transient_start(tlac)) * tlac.dt  # [s], as derating_events counts
    out = {"derated_closed": (seconds / post)[to_tlac]}
    eb, et = extremes(baseline, per="run"), extremes(tlac, per="run")
    order = eb.table["case"].to_numpy(int)  # paired_blocks returns the baseline's rows in this order
    for key, channel in LOAD_NAMES.items():
        col = np.full(n, np.nan)
        if channel in eb.channels and channel in et.channels:
            b, t, _ = paired_blocks(eb, et, channel)
            col[order] = 100.0 * (t - b) / b
        out[f"{key}_change_pct"] = col
    per_case = energy_loss(baseline, tlac).per_case  # baseline order
    out["energy_loss_pct"] = per_case["loss_percent"].to_numpy(float)
    return out


def case_table(svc, params, mode: str | None = None) -> pd.DataFrame:
    """The per-case table of ``params`` (see the module docstring); raises BaselineMissing before
    the first-use build."""
    mode = mode or "held-out"
    cl = svc.closed_loop(params, mode)
    key = (id(svc), mode, params_key(params), None if cl is None else cl.setup_digest)

    def build() -> pd.DataFrame:
        base = svc.baseline()
        table = base.cases.reset_index(drop=True).copy()
        table.insert(0, "case", np.arange(base.n_cases))
        table = table[[c for c in CASE_COLUMNS if c in table.columns]]
        table["derated_replay"] = np.asarray(svc.preview(params, mode).replay.derated_fraction, float)
        closed = _closed_columns(base, cl.tlac) if cl is not None else {}
        for col in ("derated_closed", *(f"{k}_change_pct" for k in LOADS), "energy_loss_pct"):
            table[col] = closed.get(col, np.full(base.n_cases, np.nan))
        return table
    return _TABLES.get(key, build)


def ranking_basis(table: pd.DataFrame, by: str) -> str:
    """The column :func:`rank_cases` orders ``table`` by for ranking ``by``."""
    if by not in RANKINGS:
        raise ConfigError("rank by", by, "one of " + ", ".join(RANKINGS))
    if by == "derated":
        closed = table["derated_closed"].to_numpy(float)
        return "derated_closed" if closed.size and np.isfinite(closed).all() else "derated_replay"
    return f"{by}_change_pct"


def rank_cases(table: pd.DataFrame, by: str = "derated") -> pd.DataFrame:
    """``table``'s rows ranked ``by`` one of :data:`RANKINGS` (see the module docstring), with a
    ``rank`` column (1 = where most happens; NaN values last, unranked: rank 0)."""
    col = ranking_basis(table, by)
    value = table[col].to_numpy(float)
    score = value if by == "derated" else np.abs(value)
    finite = np.isfinite(score)
    # a stable sort on -score keeps the set's order among ties; NaN go last
    order = np.argsort(np.where(finite, -score, np.inf), kind="stable")
    out = table.iloc[order].reset_index(drop=True)
    out.insert(0, "rank", np.where(finite[order], np.arange(1, len(out) + 1), 0))
    return out


def top_case(svc, params, mode: str | None = None) -> int:
    """The case with the longest derated time of ``params`` (the default case of the views)."""
    return int(rank_cases(case_table(svc, params, mode), "derated")["case"].iloc[0])

