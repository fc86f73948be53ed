"""The figures of the estimation and TLAC reports (the CLI prints them, the dashboard shows them)."""

from __future__ import annotations

import math

import numpy as np

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.analysis.energy import aep_loss, energy_loss
from tlac_core.analysis.estimation_error import estimation_errors
from tlac_core.analysis.exceedance import compare, extremes
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.separation import separation

__all__ = ["estimation_report", "tlac_report", "report_row", "LOAD_NAMES", "derated_fractions"]

#: report name -> extremes channel of tlac_core.analysis.exceedance
LOAD_NAMES = {"tower_fa": "tower_base_fa", "blade_flap": "blade_root_moop", "shaft": "shaft_resultant"}
_STATS = {"i_eff": "I_eff", "delta_mean": "delta_mean", "delta_std": "delta_std"}


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _speed_key(u: float) -> str:
    return f"{u:g}"


def estimation_report(runs: RunData) -> dict:
    """Coherence crossing per channel, estimation error statistics, and the separation AUC per
    statistic and wind speed (of the estimated statistics, as the detector sees them)."""
    coh = estimation_coherence(runs)
    errors = estimation_errors(runs)
    sep = separation(runs, estimated=True)
    table = sep.table
    auc = {}
    for key, stat in _STATS.items():
        rows = table[table["statistic"] == stat]
        auc[key] = {_speed_key(r.wind_speed): _num(r.auc) for r in rows.itertuples()}
    return {
        "coherence_crossing_hz": {k: _num(coh.crossing.get(k)) for k in ("u_eff", "delta_v", "delta_h")},
        "error": {k: {"bias": _num(errors[k].samples.bias), "std": _num(errors[k].samples.std)}
                  for k in ("delta_v", "delta_h", "u_eff")},
        "separation_auc": auc,
    }


def derated_fractions(tlac: RunData) -> dict:
    """Fraction of the post-transient time with a set-point below 1, per DLC."""
    after = tlac.time[None, :] >= tlac.cases["transient"].to_numpy(float)[:, None]
    derated = (np.asarray(tlac["power_setpoint"]) < 1.0 - 1e-9) & after
    out = {}
    for key, model in (("ntm", "NTM"), ("etm", "ETM")):
        sel = (tlac.cases["model"] == model).to_numpy()
        out[key] = _num(derated[sel].sum() / after[sel].sum()) if sel.any() else None
    return out


def tlac_report(baseline: RunData, tlac: RunData, turbine_class: str = "I", replay_s: float | None = None) -> dict:
    """Load change at exceedance probabilities 0.1 and 0.01 (per 100 s segment, fitted Gumbel,
    on the whole NTM + ETM set), energy loss (NTM, ETM, AEP-weighted) and derated time fractions."""
    table = compare(extremes(baseline), extremes(tlac), probabilities=(0.1, 0.01))
    load = {}
    for key, channel in LOAD_NAMES.items():
        rows = table[table["channel"] == channel]
        load[key] = {f"p{r.probability:g}": _num(r.change_percent) for r in rows.itertuples()}
    by_dlc = energy_loss(baseline, tlac).by_dlc.set_index("model")
    aep = aep_loss(baseline, tlac, turbine_class=turbine_class)
    by = {key: _num(by_dlc.loc[model, "loss_percent"]) if model in by_dlc.index else None
          for key, model in (("ntm", "NTM"), ("etm", "ETM"))}
    return {
        "load_change_pct": load,
        "energy_loss_pct": {"ntm": by.get("ntm"), "etm": by.get("etm"), "aep": _num(aep.loss_percent)},
        "derated_fraction": derated_fractions(tlac),
        "replay_s": _num(replay_s),
    }


def report_row(report: dict) -> dict:
    """A :func:`tlac_report` flattened into one trade-off-table row: ``<load>_p<prob>_pct``,
    ``tower_fa_reduction_pct`` (at p = 0.01, positive when TLAC lowers it), ``energy_loss_<dlc>_pct``
    and ``derated_<dlc>``."""
    row = {f"{load}_{p}_pct": v for load, changes in report["load_change_pct"].items() for p, v in changes.items()}
    row["tower_fa_reduction_pct"] = -(report["load_change_pct"]["tower_fa"].get("p0.01") or 0.0)
    row.update({f"energy_loss_{k}_pct": v for k, v in report["energy_loss_pct"].items()})
    row.update({f"derated_{k}": v for k, v in report["derated_fraction"].items()})
    return row
