"""Baseline vs TLAC change of the extreme load at an exceedance probability, with a paired-seed
bootstrap interval, per DLC and pooled.

Blocks (100 s segments by default) of the two runs are paired on (model, wind_speed, seed,
direction_deg, segment): TLAC ran the same turbulence as the baseline. A bootstrap resample
draws as many seeds as there are, with replacement, and takes *all* paired blocks of every
drawn seed in both runs (blocks of one seed share the seed's turbulence, so they are not
independent); the change is re-estimated on the resample, the interval is the
(1 -/+ confidence)/2 percentile of the resampled changes. Pairing is what makes the interval
narrow: both loads of a resample rest on the same turbulence.

Change [%] = 100 (L_tlac(p) - L_baseline(p)) / L_baseline(p), the load L(p) [N m] exceeded with
probability p per block read either off a fitted distribution (Gumbel or GEV, refitted on every
resample) or off the sample (the empirical quantile of :mod:`tlac_core.analysis.tail`).
An interval "excludes zero" when both ends have the same sign: the change is then significant
at the two-sided (1 - confidence) level.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from tlac_core.analysis.exceedance import DISTRIBUTIONS, Extremes, cluster_bootstrap, fit_extremes
from tlac_core.analysis.tail import (
    TailFit,
    better_fit,
    empirical_load_at,
    fit_tails,
    isf,
    refit,
    resolution_warning,
)
from tlac_core.schema import ConfigError

__all__ = ["ESTIMATORS", "SUBSETS", "LoadChange", "LoadEvaluation", "paired_blocks", "paired_change",
           "evaluate_loads", "evaluation_table"]

ESTIMATORS = (*DISTRIBUTIONS, "empirical")
#: subset name -> turbulence model of its blocks (None: all)
SUBSETS = {"pooled": None, "ntm": "NTM", "etm": "ETM"}
PAIR_KEYS = ("model", "wind_speed", "seed", "direction_deg", "segment")


@dataclass(frozen=True, eq=False)
class LoadChange:
    """Change of one channel's block-maximum load at ``probabilities`` (t,), per block.

    ``baseline``, ``tlac`` (t,) [N m]: L(p) of the full samples; ``change_pct`` (t,) [%];
    ``ci_low``, ``ci_high`` (t,) [%]: the paired-seed bootstrap interval (NaN with n_boot = 0);
    ``excludes_zero`` (t,) bool; ``warnings``: one text per probability below 2/n."""

    channel: str
    estimator: str
    probabilities: np.ndarray
    baseline: np.ndarray
    tlac: np.ndarray
    change_pct: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    confidence: float
    n_blocks: int
    n_seeds: int
    n_boot: int
    n_failed: int
    warnings: tuple[str, ...] = ()

    @property
    def excludes_zero(self) -> np.ndarray:
        return (self.ci_low > 0) | (self.ci_high < 0)


@dataclass(frozen=True, eq=False)
class LoadEvaluation:
    """One channel on one subset: the baseline's Gumbel/GEV fits (goodness of fit), the TLAC
    fits, the distribution used (``chosen``), its change and the empirical change."""

    channel: str
    subset: str
    fits_baseline: dict[str, TailFit]
    fits_tlac: dict[str, TailFit]
    chosen: str
    fitted: LoadChange
    empirical: LoadChange
    better_here: str = field(default="")  #: the better fit of this subset's baseline on its own


def paired_blocks(baseline: Extremes, tlac: Extremes, channel: str, model: str | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(baseline values, TLAC values, seed) of the paired blocks of ``channel`` [N m], optionally
    of one turbulence ``model`` only."""
    if baseline.per != tlac.per:
        raise ConfigError("tlac", tlac.per, f"extremes per {baseline.per}, as the baseline's")
    keys = [k for k in PAIR_KEYS if k in baseline.table.columns]
    b, t = baseline.table, tlac.table
    if model is not None:
        b, t = b[b["model"] == model], t[t["model"] == model]
    if b.empty:
        raise ConfigError("model", model, "a turbulence model with blocks in the runs")
    rb = b[keys].round(6).apply(tuple, axis=1)
    rt = t[keys].round(6).apply(tuple, axis=1)
    where = {k: i for i, k in enumerate(rt)}
    if len(where) != len(rt) or set(rb) != set(where):
        raise ConfigError("tlac", f"{len(rt)} blocks", f"the baseline's {len(rb)} blocks, paired on " + ", ".join(keys))
    idx = np.array([where[k] for k in rb])
    return (b[channel].to_numpy(float), t[channel].to_numpy(float)[idx], b["seed"].to_numpy())


def _loads(estimator: str, x: np.ndarray, p: np.ndarray, start=None) -> np.ndarray:
    if estimator == "empirical":
        return np.atleast_1d(empirical_load_at(x, p))
    return np.atleast_1d(isf(estimator, p, refit(x, estimator, start)))


def paired_change(base, tlac, groups, probabilities: Sequence[float] = (0.1, 0.01), estimator: str = "gumbel",
                  *, n_boot: int = 200, seed: int | np.random.Generator = 0, confidence: float = 0.9,
                  channel: str = "", fits: tuple | None = None) -> LoadChange:
    """Change of L(p) from ``base`` to ``tlac`` (paired block maxima [N m], same order) with the
    paired bootstrap over ``groups`` (the seed of each block). ``fits``: the full samples'
    (baseline, TLAC) parameters of ``estimator`` when already fitted."""
    if estimator not in ESTIMATORS:
        raise ConfigError("estimator", estimator, "one of " + ", ".join(ESTIMATORS))
    xb, xt, g = np.asarray(base, float).ravel(), np.asarray(tlac, float).ravel(), np.asarray(groups).ravel()
    if xb.shape != xt.shape or xb.shape != g.shape:
        raise ConfigError("tlac", xt.shape, f"one paired value and group per baseline block ({xb.size})")
    p = np.asarray(probabilities, float).ravel()
    if p.size == 0 or not np.all((p > 0) & (p < 1)):
        raise ConfigError("probabilities", probabilities, "probabilities in (0, 1)")
    if not (isinstance(confidence, (int, float)) and 0 < confidence < 1):
        raise ConfigError("confidence", confidence, "a number in (0, 1)")
    if not isinstance(n_boot, (int, np.integer)) or n_boot < 0:
        raise ConfigError("n_boot", n_boot, "an integer >= 0")
    labels, inverse = np.unique(g, return_inverse=True)
    if n_boot and labels.size < 2:
        raise ConfigError("groups", labels.tolist(), "at least 2 distinct seeds for the bootstrap (or n_boot=0)")
    start_b = start_t = None
    if estimator != "empirical":
        start_b, start_t = fits if fits is not None else (fit_extremes(xb, estimator), fit_extremes(xt, estimator))
        lb, lt = np.atleast_1d(isf(estimator, p, start_b)), np.atleast_1d(isf(estimator, p, start_t))
    else:
        lb, lt = _loads(estimator, xb, p), _loads(estimator, xt, p)
    change = 100.0 * (lt - lb) / lb

    def resampled(sel):
        rb, rt = _loads(estimator, xb[sel], p, start_b), _loads(estimator, xt[sel], p, start_t)
        return 100.0 * (rt - rb) / rb

    lo, hi, failed = cluster_bootstrap(resampled, inverse, labels.size, n_boot, p.size, seed, confidence)
    notes = tuple(w for w in (resolution_warning(float(pk), int(xb.size)) for pk in p) if w)
    return LoadChange(channel, estimator, p, lb, lt, change, lo, hi, float(confidence), int(xb.size),
                      int(labels.size), int(n_boot), failed, notes)


def evaluate_loads(baseline: Extremes, tlac: Extremes, probabilities: Sequence[float] = (0.1, 0.01), *,
                   distribution: str = "auto", subsets: Sequence[str] = tuple(SUBSETS), n_boot: int = 200,
                   seed: int = 0, confidence: float = 0.9) -> dict[str, dict[str, LoadEvaluation]]:
    """``{subset: {channel: LoadEvaluation}}`` for the channels shared by both extremes.

    ``distribution`` "auto" uses per channel the better fit (lower AIC) of the *pooled* baseline
    blocks, on every subset, so that a load is read off one model throughout; "gumbel" or "gev"
    force one. Each subset's own better fit is kept in ``better_here``. Every subset and channel
    draws the same resamples of seeds (``seed`` is an int)."""
    if distribution not in ("auto", *DISTRIBUTIONS):
        raise ConfigError("distribution", distribution, "'auto' or one of " + ", ".join(DISTRIBUTIONS))
    bad = [s for s in subsets if s not in SUBSETS]
    if bad or not subsets:
        raise ConfigError("subsets", list(subsets), "a non-empty subset of " + ", ".join(SUBSETS))
    channels = [c for c in baseline.channels if c in tlac.channels]
    if not channels:
        raise ConfigError("tlac", tlac.channels, "extremes sharing a channel with the baseline")
    chosen, pooled_fits = {}, {}
    for c in channels:
        xb, _, _ = paired_blocks(baseline, tlac, c)
        pooled_fits[c] = fit_tails(xb)
        chosen[c] = better_fit(pooled_fits[c]) if distribution == "auto" else distribution
    models = set(baseline.table["model"])
    out: dict[str, dict[str, LoadEvaluation]] = {}
    for subset in subsets:
        model = SUBSETS[subset]
        if model is not None and model not in models:
            continue
        out[subset] = {}
        for c in channels:
            xb, xt, g = paired_blocks(baseline, tlac, c, model)
            kw = dict(n_boot=n_boot, seed=seed, confidence=confidence, channel=c)
            fb = pooled_fits[c] if model is None else fit_tails(xb)
            ft = fit_tails(xt)
            d = chosen[c]
            out[subset][c] = LoadEvaluation(
                channel=c, subset=subset, fits_baseline=fb, fits_tlac=ft, chosen=d,
                fitted=paired_change(xb, xt, g, probabilities, d, fits=(fb[d].params, ft[d].params), **kw),
                empirical=paired_change(xb, xt, g, probabilities, "empirical", **kw),
                better_here=better_fit(fb))
    return out


def evaluation_table(evaluation: dict[str, dict[str, LoadEvaluation]]) -> pd.DataFrame:
    """One row per (subset, channel, estimator, probability): loads [N m], change and interval [%]."""
    rows = []
    for subset, by in evaluation.items():
        for c, ev in by.items():
            for ch in (ev.fitted, ev.empirical):
                for k, pk in enumerate(ch.probabilities):
                    rows.append(dict(subset=subset, channel=c, estimator=ch.estimator, probability=float(pk),
                                     baseline=ch.baseline[k], tlac=ch.tlac[k], change_percent=ch.change_pct[k],
                                     ci_low=ch.ci_low[k], ci_high=ch.ci_high[k],
                                     excludes_zero=bool(ch.excludes_zero[k]), n_blocks=ch.n_blocks))
    return pd.DataFrame(rows)
