"""Exceedance probability of extreme loads, baseline vs TLAC (the paper's performance
evaluation; DESIGN.md 4.6).

Extremes are block maxima: per 100 s segment (default) or per run (the maximum over the run's
segments). The three channels of the paper: ``tower_base_fa`` (max of the tower-bottom fore-aft
moment M_x,t), ``blade_root_moop`` (max over all blades of the blade-root out-of-plane moment;
positive downwind in our convention, so the extreme is the maximum) and ``shaft_resultant``
(max of the stationary shaft resultant moment). All loads in N m. Probabilities are *per block*
(per segment or per run, as chosen).

Empirical curve: the extremes sorted from largest to smallest, the i-th largest (i = 1..n)
plotted at exceedance probability ``i / (n + 1)`` (Weibull, default; unbiased for the
exceedance probability of any distribution) or ``(i - 0.44) / (n + 0.12)`` (Gringorten,
nearly unbiased for Gumbel quantiles).

Fit: maximum likelihood (``scipy.stats.gumbel_r.fit`` / ``genextreme.fit``) on the standardised
sample, mapped back (exact for location-scale families, and keeps the optimiser away from
1e8-sized numbers). Note scipy's GEV shape ``c`` is minus the usual xi (c > 0: bounded tail).

Bands: percentile bootstrap over seeds. Segments of one seed share the turbulence box (over
directions, wind speeds and NTM/ETM), so they are not independent; each resample draws as many
seeds as there are, with replacement, takes *all* blocks of every drawn seed, refits and
evaluates the load on the probability grid; the band is the (1 -/+ confidence)/2 quantiles over
resamples. The generator comes from ``seed`` (an int or a numpy Generator) only, so a given seed
gives the same band on every machine; with an int seed every channel uses the same resamples.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import segment_table
from tlac_core.schema import ConfigError

__all__ = ["EXTREME_CHANNELS", "Extremes", "ExceedanceCurve", "extremes", "plotting_positions",
           "fit_extremes", "exceedance_curve", "exceedance", "compare", "isf", "check_sample", "distribution_of",
           "cluster_bootstrap"]

#: extreme channel -> segment-table column it is the maximum of
EXTREME_CHANNELS = {"tower_base_fa": "tower_base_fa_max", "blade_root_moop": "blade_root_moop_max",
                    "shaft_resultant": "shaft_resultant_max"}
PLOTTING_POSITIONS = {"weibull": (0.0, 1.0), "gringorten": (0.44, 0.12)}  # (a, b): (i - a) / (n + b)
DISTRIBUTIONS = ("gumbel", "gev")


@dataclass(frozen=True, eq=False)
class Extremes:
    """Block maxima: ``table`` has one row per block (``per`` = "segment" or "run") with the case
    columns, ``case``, ``segment`` (-1 for runs), ``duration`` [s] and one column per channel of
    ``channels`` [N m]."""

    table: pd.DataFrame
    channels: tuple[str, ...]
    per: str

    def values(self, channel: str) -> np.ndarray:
        if channel not in self.channels:
            raise ConfigError("channel", channel, "one of " + ", ".join(self.channels))
        return self.table[channel].to_numpy(float)


@dataclass(frozen=True, eq=False)
class ExceedanceCurve:
    """Empirical and fitted exceedance of one channel's block maxima (loads in N m).

    ``values`` (n,): extremes sorted from largest to smallest; ``probability`` (n,): their
    plotting positions; ``params``: scipy parameters of the fit (gumbel: loc, scale [N m];
    gev: c [-], loc, scale [N m]); ``p_grid`` (k,): exceedance probabilities, decreasing;
    ``fitted`` (k,): the fitted load exceeded with probability ``p_grid``; ``band_lower`` /
    ``band_upper`` (k,): bootstrap band (NaN when ``n_boot`` = 0); ``targets`` (t,) with
    ``target_loads``, ``target_lower``, ``target_upper`` (t,) likewise; ``n_groups``: seeds
    (bootstrap clusters); ``n_failed``: resamples whose fit failed (left out)."""

    channel: str
    values: np.ndarray
    probability: np.ndarray
    plotting_position: str
    distribution: str
    params: tuple[float, ...]
    p_grid: np.ndarray
    fitted: np.ndarray
    band_lower: np.ndarray
    band_upper: np.ndarray
    confidence: float
    n_boot: int
    n_groups: int
    n_failed: int
    targets: np.ndarray
    target_loads: np.ndarray
    target_lower: np.ndarray
    target_upper: np.ndarray

    def load_at(self, p):
        """Fitted load [N m] exceeded with probability ``p`` per block (the fit's ``isf``)."""
        return isf(self.distribution, _probabilities("p", p), self.params)


def _probabilities(name: str, p) -> np.ndarray:
    a = np.asarray(p, float)
    if a.size == 0 or not np.all((a > 0) & (a < 1)):
        raise ConfigError(name, p, "probabilities in (0, 1)")
    return a


def _choice(name: str, value: str, allowed) -> str:
    if value not in allowed:
        raise ConfigError(name, value, "one of " + ", ".join(repr(a) for a in allowed))
    return value


def extremes(source: RunData | pd.DataFrame, per: str = "segment", segment_length: float = 100.0,
             channels: Sequence[str] | None = None) -> Extremes:
    """Block maxima of the :data:`EXTREME_CHANNELS` present, from a RunData or a segment table."""
    _choice("per", per, ("segment", "run"))
    table = segment_table(source, segment_length) if isinstance(source, RunData) else source
    if not isinstance(table, pd.DataFrame) or table.empty:
        raise ConfigError("source", type(table).__name__, "a RunData or a non-empty segment table")
    present = [c for c, col in EXTREME_CHANNELS.items() if col in table.columns]
    channels = tuple(present if channels is None else channels)
    if not channels or any(c not in present for c in channels):
        raise ConfigError("channels", channels,
                          "a non-empty subset of " + (", ".join(present) or "(none present)"))
    cols = [EXTREME_CHANNELS[c] for c in channels]
    case_cols = [c for c in table.columns if c in ("model", "dlc", "wind_speed", "seed", "direction_deg",
                                                    "turbulence_class", "transient", "label", "case")]
    out = table[case_cols].copy()
    out["segment"] = table["segment"].to_numpy()
    out["duration"] = (table["t_end"] - table["t_start"]).to_numpy()
    out[list(channels)] = table[cols].to_numpy(float)
    if per == "run":
        agg = {c: "first" for c in case_cols if c != "case"} | {"duration": "sum"}
        agg |= {c: "max" for c in channels}
        out = out.groupby("case", sort=True).agg(agg).reset_index()
        out.insert(out.columns.get_loc("duration"), "segment", -1)
    return Extremes(table=out.reset_index(drop=True), channels=channels, per=per)


def plotting_positions(n: int, method: str = "weibull") -> np.ndarray:
    """Exceedance probabilities of the 1st..n-th largest of n values: ``(i - a) / (n + b)``."""
    a, b = PLOTTING_POSITIONS[_choice("plotting_position", method, tuple(PLOTTING_POSITIONS))]
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError("n", n, "a positive integer")
    i = np.arange(1, n + 1, dtype=float)
    return (i - a) / (n + b)


def distribution_of(distribution: str):
    """The scipy.stats distribution of ``distribution`` ("gumbel" or "gev")."""
    from scipy import stats  # deferred: importing scipy.stats costs the app ~0.8 s of start-up
    _choice("distribution", distribution, DISTRIBUTIONS)
    return stats.gumbel_r if distribution == "gumbel" else stats.genextreme


def isf(distribution: str, p, params: tuple[float, ...]):
    """Load exceeded with probability ``p`` under the fit (float for a scalar ``p``)."""
    out = distribution_of(distribution).isf(np.asarray(p, float), *params)
    return float(out) if np.ndim(out) == 0 else out


def check_sample(values) -> np.ndarray:
    x = np.asarray(values, float).ravel()
    if x.size < 3 or not np.all(np.isfinite(x)) or np.ptp(x) == 0:
        raise ConfigError("values", f"{x.size} values", "at least 3 finite values, not all equal")
    return x


def fit_extremes(values, distribution: str = "gumbel") -> tuple[float, ...]:
    """Maximum-likelihood fit: gumbel -> (loc, scale); gev -> (c, loc, scale) (scipy's c)."""
    from scipy import stats  # deferred: importing scipy.stats costs the app ~0.8 s of start-up
    _choice("distribution", distribution, DISTRIBUTIONS)
    x = check_sample(values)
    mu, sd = float(x.mean()), float(x.std())
    z = (x - mu) / sd
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # optimiser probes outside the support
        loc, scale = stats.gumbel_r.fit(z)
        if distribution == "gumbel":
            return (mu + sd * float(loc), sd * float(scale))
        c, loc, scale = stats.genextreme.fit(z, 0.0, loc=loc, scale=scale)  # start from the Gumbel fit
    return (float(c), mu + sd * float(loc), sd * float(scale))


def cluster_bootstrap(statistic, inverse, n_labels: int, n_boot: int, size: int, seed, confidence: float):
    """Percentile interval of ``statistic(indices)`` (an array of ``size``) over ``n_boot``
    resamples of whole clusters: each draws ``n_labels`` of the labels 0..n_labels-1 of
    ``inverse`` (one per value) with replacement and passes the indices of their values.
    Returns (lower, upper, n_failed); a resample whose statistic raises ConfigError,
    ValueError or FloatingPointError (degenerate, e.g. all values equal) is left out and
    counted, and the interval is NaN when every resample failed or ``n_boot`` is 0."""
    boot = np.full((n_boot, size), np.nan)
    rng = np.random.default_rng(seed)
    members = [np.flatnonzero(inverse == k) for k in range(n_labels)]
    for b in range(n_boot):
        sel = np.concatenate([members[k] for k in rng.integers(0, n_labels, n_labels)])
        try:
            boot[b] = statistic(sel)
        except (ConfigError, ValueError, FloatingPointError):
            pass
    failed = int(np.isnan(boot).all(axis=1).sum()) if n_boot else 0
    if n_boot and failed < n_boot:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            lower, upper = np.nanquantile(boot, [(1 - confidence) / 2, (1 + confidence) / 2], axis=0)
    else:
        lower = upper = np.full(size, np.nan)
    return lower, upper, failed


def exceedance_curve(values, *, channel: str = "", groups=None, plotting_position: str = "weibull",
                     distribution: str = "gumbel", probabilities: Sequence[float] = (0.1, 0.01),
                     n_boot: int = 200, seed: int | np.random.Generator = 0, confidence: float = 0.9,
                     p_grid=None) -> ExceedanceCurve:
    """Empirical exceedance, fit and seed-bootstrap band of one sample of block maxima.

    ``groups`` (n,): bootstrap cluster of each value (the seed); None makes every value its own
    cluster. ``p_grid``: exceedance probabilities of the fitted curve (default: 120 points
    log-spaced from min(1e-3, targets, 0.5/(n+1)) to 0.99). ``n_boot`` = 0 skips the band."""
    x = check_sample(values)
    targets = _probabilities("probabilities", probabilities).ravel()
    if not (isinstance(confidence, (int, float)) and 0 < confidence < 1):
        raise ConfigError("confidence", confidence, "a number in (0, 1)")
    if not isinstance(n_boot, (int, np.integer)) or n_boot < 0:
        raise ConfigError("n_boot", n_boot, "an integer >= 0")
    lo = min(1e-3, float(targets.min()), 0.5 / (x.size + 1))
    grid = np.geomspace(0.99, lo, 120) if p_grid is None else _probabilities("p_grid", p_grid).ravel()
    params = fit_extremes(x, distribution)
    order = np.argsort(-x, kind="stable")
    g = np.arange(x.size) if groups is None else np.asarray(groups).ravel()
    if g.shape != x.shape:
        raise ConfigError("groups", np.shape(groups), f"one label per value ({x.size})")
    labels, inverse = np.unique(g, return_inverse=True)
    if n_boot > 0 and labels.size < 2:
        raise ConfigError("groups", labels.tolist(),
                          "at least 2 distinct seeds for the bootstrap (or n_boot=0)")
    all_p = np.concatenate([grid, targets])
    lower, upper, failed = cluster_bootstrap(
        lambda sel: isf(distribution, all_p, fit_extremes(x[sel], distribution)), inverse, labels.size, n_boot,
        all_p.size, seed, confidence)
    k = grid.size
    return ExceedanceCurve(
        channel=channel, values=x[order], probability=plotting_positions(x.size, plotting_position),
        plotting_position=plotting_position, distribution=distribution, params=params, p_grid=grid,
        fitted=np.asarray(isf(distribution, grid, params), float),
        band_lower=lower[:k], band_upper=upper[:k],
        confidence=float(confidence), n_boot=int(n_boot), n_groups=int(labels.size), n_failed=failed,
        targets=targets, target_loads=np.asarray(isf(distribution, targets, params), float).reshape(-1),
        target_lower=lower[k:], target_upper=upper[k:])


def exceedance(ext: Extremes, channels: Sequence[str] | None = None, group_by: str = "seed",
               **kwargs) -> dict[str, ExceedanceCurve]:
    """:func:`exceedance_curve` of each channel of ``ext``, bootstrapping over ``group_by``
    ("seed", or "case" to resample runs); further keyword arguments go to exceedance_curve."""
    _choice("group_by", group_by, ("seed", "case"))
    if group_by not in ext.table.columns:
        raise ConfigError("group_by", group_by,
                          "a column of the extremes table (" + ", ".join(ext.table.columns) + ")")
    channels = ext.channels if channels is None else tuple(channels)
    groups = ext.table[group_by].to_numpy()
    return {c: exceedance_curve(ext.values(c), channel=c, groups=groups, **kwargs) for c in channels}


def compare(baseline_extremes: Extremes | Mapping[str, ExceedanceCurve],
            tlac_extremes: Extremes | Mapping[str, ExceedanceCurve],
            probabilities: Sequence[float] = (0.1, 0.01), distribution: str = "gumbel") -> pd.DataFrame:
    """Fitted loads at ``probabilities`` (per block), baseline vs TLAC, per common channel.

    Accepts Extremes (fitted here with ``distribution``) or curves from :func:`exceedance` (their
    own fits are used). Columns: channel, probability, baseline, tlac, change [N m] (tlac -
    baseline) and change_percent (100 change / baseline; negative where TLAC lowers the load)."""
    p = _probabilities("probabilities", probabilities).ravel()

    def loads(src, name):
        if isinstance(src, Extremes):
            return {c: isf(distribution, p, fit_extremes(src.values(c), distribution)) for c in src.channels}
        if isinstance(src, Mapping) and all(isinstance(v, ExceedanceCurve) for v in src.values()):
            return {c: v.load_at(p) for c, v in src.items()}
        raise ConfigError(name, type(src).__name__, "Extremes or a mapping of ExceedanceCurve")

    base, tlac = loads(baseline_extremes, "baseline_extremes"), loads(tlac_extremes, "tlac_extremes")
    common = [c for c in base if c in tlac]
    if not common:
        raise ConfigError("tlac_extremes", sorted(tlac),
                          "channels shared with the baseline: " + ", ".join(base))
    rows = []
    for c in common:
        for pk, b, t in zip(p, np.atleast_1d(base[c]), np.atleast_1d(tlac[c]), strict=True):
            rows.append(dict(channel=c, probability=float(pk), baseline=float(b), tlac=float(t),
                             change=float(t - b), change_percent=float(100.0 * (t - b) / b)))
    return pd.DataFrame(rows)
