"""How well segment statistics separate extreme (ETM) from normal (NTM) turbulence, per wind
speed (the paper's relationship between load and turbulence; DESIGN.md 4.6).

Separability is the ROC AUC of a statistic used as a detector of ETM:
``AUC = P(X_ETM > X_NTM) + 0.5 P(X_ETM = X_NTM)`` = the Mann-Whitney ``U`` of the ETM sample
divided by ``n_ETM n_NTM`` (ties count half). 0.5 means no separation, 1 a threshold that
separates perfectly (ETM above), 0 perfect separation the other way round. NaN where a class
has no segment at that wind speed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import segment_table
from tlac_core.schema import ConfigError

__all__ = ["SeparationResult", "separation", "roc_auc", "SEPARATION_STATISTICS"]

SEPARATION_STATISTICS = ("I_eff", "delta_mean", "delta_std")
_VALUE_COLUMNS = ["statistic", "column", "wind_speed", "model", "value", "case", "segment", "seed",
                  "direction_deg", "label"]


@dataclass(frozen=True, eq=False)
class SeparationResult:
    """``table``: one row per (statistic, wind_speed) with ``column`` (the segment-table column
    used, ``est_...`` for the estimated variant), ``auc`` [-], ``p_value`` (two-sided
    Mann-Whitney), ``n_ntm``, ``n_etm``, ``median_ntm``, ``median_etm`` (unit of the statistic:
    ``I_eff`` [-], shear statistics [1/s]). ``values``: the raw per-segment values in long form
    (statistic, column, wind_speed [m/s], model, value, case, segment, seed, direction_deg,
    label) for scatter plots. ``estimated``: whether the estimated variant was used."""

    table: pd.DataFrame
    values: pd.DataFrame
    estimated: bool

    def auc(self, statistic: str, wind_speed: float) -> float:
        t = self.table
        row = t[(t["statistic"] == statistic) & np.isclose(t["wind_speed"], wind_speed)]
        if row.empty:
            raise ConfigError("wind_speed", wind_speed, "one of " + ", ".join(
                f"{v:g}" for v in sorted(self.table["wind_speed"].unique())))
        return float(row["auc"].iloc[0])


def roc_auc(ntm, etm) -> float:
    """``P(X_ETM > X_NTM)`` with ties counted half; NaN values are dropped; NaN if a class is
    empty."""
    from scipy import stats  # deferred: importing scipy.stats costs the app ~0.8 s of start-up
    x_ntm = np.asarray(ntm, float).ravel()
    x_etm = np.asarray(etm, float).ravel()
    x_ntm, x_etm = x_ntm[~np.isnan(x_ntm)], x_etm[~np.isnan(x_etm)]
    if x_ntm.size == 0 or x_etm.size == 0:
        return float("nan")
    # scipy's statistic is U of the first sample: #(x > y) + 0.5 #(x == y)
    u = stats.mannwhitneyu(x_etm, x_ntm, alternative="two-sided", method="asymptotic").statistic
    return float(u) / (x_ntm.size * x_etm.size)


def _p_value(ntm: np.ndarray, etm: np.ndarray) -> float:
    from scipy import stats  # deferred: importing scipy.stats costs the app ~0.8 s of start-up
    if ntm.size == 0 or etm.size == 0 or np.ptp(np.concatenate([ntm, etm])) == 0:
        return float("nan")
    return float(stats.mannwhitneyu(etm, ntm, alternative="two-sided").pvalue)


def separation(segments: pd.DataFrame | RunData, statistics: Sequence[str] = SEPARATION_STATISTICS,
               estimated: bool = False, segment_length: float = 100.0) -> SeparationResult:
    """ETM vs NTM separability of segment ``statistics`` at each wind speed of the set.

    ``segments`` is a :func:`~tlac_core.analysis.segments.segment_table` (or a RunData, whose
    table is then computed with ``segment_length`` [s]). ``estimated`` uses the estimator's
    variants (``est_I_eff``, ``est_delta_mean``, ``est_delta_std``), i.e. what the controller
    can see; otherwise the actual rotor average."""
    table = segment_table(segments, segment_length) if isinstance(segments, RunData) else segments
    if not isinstance(table, pd.DataFrame) or table.empty:
        raise ConfigError("segments", type(table).__name__, "a non-empty segment table or a RunData")
    statistics = tuple(statistics)
    if not statistics or any(s not in SEPARATION_STATISTICS for s in statistics):
        raise ConfigError("statistics", statistics,
                          "a non-empty subset of " + ", ".join(SEPARATION_STATISTICS))
    for col in ("model", "wind_speed"):
        if col not in table.columns:
            raise ConfigError("segments", f"no column {col}", "a segment table with the case columns")
    models = set(table["model"].unique())
    if not models <= {"NTM", "ETM"}:
        raise ConfigError("segments.model", sorted(models), "'NTM' or 'ETM'")
    speeds = np.round(table["wind_speed"].to_numpy(float), 6)  # group equal speeds despite float noise
    rows, values = [], []
    for stat in statistics:
        col = f"est_{stat}" if estimated else stat
        if col not in table.columns or table[col].isna().all():
            raise ConfigError("statistics", col, "a column of the segment table with values "
                              "(estimated variants need est_u_eff, est_delta_h, est_delta_v)")
        for v in np.unique(speeds):
            at = table[speeds == v]
            x = {mdl: at.loc[at["model"] == mdl, col].to_numpy(float) for mdl in ("NTM", "ETM")}
            x = {mdl: a[~np.isnan(a)] for mdl, a in x.items()}
            med = {mdl: float(np.median(a)) if a.size else float("nan") for mdl, a in x.items()}
            rows.append(dict(statistic=stat, column=col, wind_speed=float(v), auc=roc_auc(x["NTM"], x["ETM"]),
                             p_value=_p_value(x["NTM"], x["ETM"]), n_ntm=x["NTM"].size, n_etm=x["ETM"].size,
                             median_ntm=med["NTM"], median_etm=med["ETM"]))
            long = at.reindex(columns=["model", col, "case", "segment", "seed", "direction_deg", "label"])
            long = long.rename(columns={col: "value"}).assign(statistic=stat, column=col, wind_speed=float(v))
            values.append(long.dropna(subset=["value"]))
    values = pd.concat(values, ignore_index=True)[_VALUE_COLUMNS]
    return SeparationResult(table=pd.DataFrame(rows), values=values, estimated=bool(estimated))
