"""The figures of the estimation and TLAC reports (the CLI prints them, the dashboard shows them)."""

from __future__ import annotations

import math

import numpy as np

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.analysis.energy import aep_loss, energy_loss
from tlac_core.analysis.estimation_error import estimation_errors
from tlac_core.analysis.exceedance import extremes
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.separation import separation

__all__ = ["estimation_report", "tlac_report", "report_row", "LOAD_NAMES", "derated_fractions"]

#: report name -> extremes channel of tlac_core.analysis.exceedance
LOAD_NAMES = {"tower_fa": "tower_base_fa", "blade_flap": "blade_root_moop", "shaft": "shaft_resultant"}
DEL_NAMES = ("tower_fa", "blade_flap", "shaft")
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


def _nested(by_load: dict, value) -> dict:
    """{load: {"p<prob>": value(change, k)}} over the report loads present."""
    out = {}
    for key, channel in LOAD_NAMES.items():
        ch = by_load.get(channel)
        if ch is not None:
            out[key] = {f"p{pk:g}": value(ch, k) for k, pk in enumerate(ch.probabilities)}
    return out


def _pct(ch, k):
    return _num(ch.change_pct[k])


def _ci(ch, k):
    return [_num(ch.ci_low[k]), _num(ch.ci_high[k])]


def _energy(baseline: RunData, runs: RunData, turbine_class: str) -> dict:
    by_dlc = energy_loss(baseline, runs).by_dlc.set_index("model")
    aep = aep_loss(baseline, runs, turbine_class=turbine_class)
    by = {key: _num(by_dlc.loc[model, "loss_percent"]) if model in by_dlc.index else None
          for key, model in (("ntm", "NTM"), ("etm", "ETM"))}
    return {"ntm": by["ntm"], "etm": by["etm"], "aep": _num(aep.loss_percent)}, aep


def _fraction(change, ceiling, lowers: bool = True):
    """TLAC's change as a fraction of the ceiling's (None unless the ceiling lowers the load:
    ``lowers``, its interval below 0; a ceiling change indistinguishable from 0 would make any
    fraction meaningless)."""
    if change is None or ceiling is None or ceiling >= 0 or not lowers:
        return None
    return change / ceiling


def tlac_report(baseline: RunData, tlac: RunData, turbine_class: str = "I", replay_s: float | None = None, *,
                ceiling: RunData | None = None, threshold_mode: str | None = None, threshold_seeds=None,
                evaluation_seeds=None, probabilities=(0.1, 0.01), n_boot: int = 200, seed: int = 0,
                confidence: float = 0.9, distribution: str = "auto") -> dict:
    """The TLAC evaluation (keys in the README's report section).

    Loads: block maxima per 100 s segment, paired baseline/TLAC blocks, the load at exceedance
    probabilities ``probabilities`` read off the better fit of the pooled baseline (``fit``:
    Gumbel or GEV by AIC) and off the sample (``empirical``); changes pooled (NTM + ETM) and
    ``per_dlc``, each with its paired-seed bootstrap interval (``confidence``, ``n_boot``
    resamples). ``ceiling``: closed-loop runs of the actuator ceiling, its changes and TLAC's as
    a fraction of them. Fatigue: lifetime-weighted 1 Hz DELs of the NTM cases. Energy: NTM,
    ETM and the AEP-weighted loss over the set's NTM bins (``aep_coverage``)."""
    from tlac_core.analysis.fatigue import del_change
    from tlac_core.analysis.load_change import evaluate_loads

    eb, et = extremes(baseline), extremes(tlac)
    ev = evaluate_loads(eb, et, probabilities, distribution=distribution, n_boot=n_boot, seed=seed,
                        confidence=confidence)
    fitted = {s: {c: e.fitted for c, e in by.items()} for s, by in ev.items()}
    empirical = {s: {c: e.empirical for c, e in by.items()} for s, by in ev.items()}
    dlcs = [s for s in ("ntm", "etm") if s in ev]
    # the 2/n warning depends only on the subset's number of blocks: once per subset
    warnings = [f"{s}: {w}" for s, by in fitted.items() for w in next(iter(by.values())).warnings]
    energy, aep = _energy(baseline, tlac, turbine_class)
    fat = del_change(baseline, tlac, turbine_class, n_boot=n_boot, seed=seed, confidence=confidence)
    load = _nested(fitted["pooled"], _pct)
    out = {
        "load_change_pct": load,
        "energy_loss_pct": energy,
        "derated_fraction": derated_fractions(tlac),
        "replay_s": _num(replay_s),
        "threshold_mode": threshold_mode,
        "threshold_seeds": None if threshold_seeds is None else [int(s) for s in threshold_seeds],
        "evaluation_seeds": None if evaluation_seeds is None else [int(s) for s in evaluation_seeds],
        "ci90_pct": _nested(fitted["pooled"], _ci),
        "significant": _nested(fitted["pooled"], lambda ch, k: bool(ch.excludes_zero[k])),
        "per_dlc": {s: _nested(fitted[s], _pct) for s in dlcs},
        "per_dlc_ci90_pct": {s: _nested(fitted[s], _ci) for s in dlcs},
        "empirical": {"change_pct": _nested(empirical["pooled"], _pct),
                      "ci90_pct": _nested(empirical["pooled"], _ci),
                      "per_dlc": {s: _nested(empirical[s], _pct) for s in dlcs},
                      "per_dlc_ci90_pct": {s: _nested(empirical[s], _ci) for s in dlcs}},
        "fit": {k: ev["pooled"][c].chosen for k, c in LOAD_NAMES.items() if c in ev["pooled"]},
        "fit_quality": {k: {d: {"aic": _num(f.aic), "anderson_darling": _num(f.anderson_darling)}
                            for d, f in ev["pooled"][c].fits_baseline.items()}
                        | {"better_per_dlc": {s: ev[s][c].better_here for s in dlcs}}
                        for k, c in LOAD_NAMES.items() if c in ev["pooled"]},
        "blocks": {s: next(iter(by.values())).n_blocks for s, by in fitted.items()},
        "warnings": warnings,
        "confidence": confidence,
        "del_change_pct": {k: _num(fat.change_pct.get(k)) for k in DEL_NAMES},
        "del_ci90_pct": {k: [_num(v) for v in fat.ci.get(k, (None, None))] for k in DEL_NAMES},
        "del_lifetime_nm": {"baseline": {k: _num(v) for k, v in fat.baseline.items()},
                            "tlac": {k: _num(v) for k, v in fat.tlac.items()}},
        "aep_coverage": {"bins_m_s": [[_num(r.bin_lo), _num(r.bin_hi)] for r in aep.table.itertuples()],
                         "distribution": f"Rayleigh, V_ave = {aep.v_ave:g} m/s (turbine class {turbine_class})",
                         "cases": "NTM (DLC 1.2) only; the ETM loss is reported apart, unweighted"},
        "ceiling_pct": None, "ceiling_ci90_pct": None, "ceiling_per_dlc": None, "ceiling_fraction": None,
        "ceiling_energy_loss_pct": None, "ceiling_del_change_pct": None,
    }
    if ceiling is not None:
        ec = extremes(ceiling)
        cv = evaluate_loads(eb, ec, probabilities, distribution=distribution, n_boot=n_boot, seed=seed,
                            confidence=confidence)
        cfit = {s: {c: e.fitted for c, e in by.items()} for s, by in cv.items()}
        out["ceiling_pct"] = _nested(cfit["pooled"], _pct)
        out["ceiling_ci90_pct"] = _nested(cfit["pooled"], _ci)
        out["ceiling_per_dlc"] = {s: _nested(cfit[s], _pct) for s in dlcs if s in cfit}
        lowers = _nested(cfit["pooled"], lambda ch, k: bool(ch.excludes_zero[k] and ch.change_pct[k] < 0))
        out["ceiling_fraction"] = {k: {p: _fraction(v, out["ceiling_pct"].get(k, {}).get(p),
                                                    lowers.get(k, {}).get(p, False)) for p, v in by.items()}
                                   for k, by in load.items()}
        out["ceiling_energy_loss_pct"] = _energy(baseline, ceiling, turbine_class)[0]
        cfat = del_change(baseline, ceiling, turbine_class, n_boot=0)
        out["ceiling_del_change_pct"] = {k: _num(cfat.change_pct.get(k)) for k in DEL_NAMES}
    return out


def report_row(report: dict) -> dict:
    """A :func:`tlac_report` flattened into one trade-off-table row: ``<load>_p<prob>_pct``,
    ``tower_fa_reduction_pct`` (at p = 0.01, positive when TLAC lowers it), ``energy_loss_<dlc>_pct``,
    ``derated_<dlc>``, and when the report has them ``<load>_p<prob>_ci_low/_ci_high`` [%],
    ``<load>_p<prob>_of_ceiling`` [-], ``del_<load>_pct`` and ``thresholds`` (the mode)."""
    row = {f"{load}_{p}_pct": v for load, changes in report["load_change_pct"].items() for p, v in changes.items()}
    row["tower_fa_reduction_pct"] = -(report["load_change_pct"]["tower_fa"].get("p0.01") or 0.0)
    row.update({f"energy_loss_{k}_pct": v for k, v in report["energy_loss_pct"].items()})
    row.update({f"derated_{k}": v for k, v in report["derated_fraction"].items()})
    for load, by in (report.get("ci90_pct") or {}).items():
        for p, (lo, hi) in by.items():
            row[f"{load}_{p}_ci_low"], row[f"{load}_{p}_ci_high"] = lo, hi
    for load, by in (report.get("ceiling_fraction") or {}).items():
        for p, v in by.items():
            row[f"{load}_{p}_of_ceiling"] = v
    row.update({f"del_{k}_pct": v for k, v in (report.get("del_change_pct") or {}).items()})
    if report.get("threshold_mode"):
        row["thresholds"] = report["threshold_mode"]
    return row
