"""The tail of a sample of block maxima: empirical quantiles, Gumbel and GEV fits, goodness of fit.

Empirical load at exceedance probability ``p`` per block: the ``1 - p`` sample quantile with the
Weibull plotting positions of :mod:`tlac_core.analysis.exceedance` (numpy's ``method="weibull"``:
the i-th largest of n sits at ``p = i / (n + 1)``, linear in between). It cannot see beyond the
largest value (``p < 1 / (n + 1)``), and below about ``2 / n`` it rests on one or two blocks:
:func:`resolution_warning` says so.

Fits: maximum likelihood of ``scipy.stats.gumbel_r`` and ``scipy.stats.genextreme`` (scipy's GEV
shape ``c`` = -xi) through :func:`tlac_core.analysis.exceedance.fit_extremes`. Goodness of fit:
the log-likelihood, AIC = 2 k - 2 ln L (k = 2 Gumbel, 3 GEV), the Anderson-Darling statistic A^2
of the fitted CDF (weights the tails), and the quantile-quantile table behind a Q-Q figure.
The better fit is the lower AIC: GEV nests Gumbel (c = 0), so GEV wins only when its extra shape
parameter raises ln L by more than 1 (for nested models, a likelihood-ratio test at about 16 %).

Bootstrap refits (:func:`refit`) use the same maximum-likelihood estimator warm-started from the
full-sample fit (Nelder-Mead on genextreme's log-likelihood written out in numpy): about 10x
faster than a cold ``genextreme.fit``, which matters with hundreds of resamples per load.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from tlac_core.analysis.exceedance import DISTRIBUTIONS, fit_extremes, isf
from tlac_core.analysis.exceedance import check_sample as _sample
from tlac_core.analysis.exceedance import distribution_of as _dist
from tlac_core.schema import ConfigError

__all__ = ["TailFit", "fit_tails", "better_fit", "refit", "isf", "empirical_load_at", "resolution_limit",
           "resolution_warning", "qq_table", "N_PARAMS"]

N_PARAMS = {"gumbel": 2, "gev": 3}


@dataclass(frozen=True)
class TailFit:
    """One maximum-likelihood fit: ``params`` as scipy's (gumbel: loc, scale [N m]; gev: c [-],
    loc, scale [N m]), ``loglik`` [-], ``aic`` [-], ``anderson_darling`` A^2 [-], ``n`` blocks."""

    distribution: str
    params: tuple[float, ...]
    loglik: float
    aic: float
    anderson_darling: float
    n: int

    def load_at(self, p):
        """Load [N m] exceeded with probability ``p`` per block."""
        return isf(self.distribution, p, self.params)


def _anderson_darling(x_sorted: np.ndarray, cdf: np.ndarray) -> float:
    """A^2 = -n - (1/n) sum (2i - 1) [ln F(x_i) + ln(1 - F(x_{n+1-i}))], ascending x."""
    n = x_sorted.size
    f = np.clip(cdf, 1e-300, 1 - 1e-16)
    i = np.arange(1, n + 1)
    return float(-n - np.sum((2 * i - 1) * (np.log(f) + np.log1p(-f[::-1]))) / n)


def _summary(distribution: str, x: np.ndarray, params: tuple[float, ...]) -> TailFit:
    d = _dist(distribution)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ll = float(np.sum(d.logpdf(x, *params)))
        ad = _anderson_darling(np.sort(x), d.cdf(np.sort(x), *params))
    return TailFit(distribution, tuple(float(v) for v in params), ll, 2 * N_PARAMS[distribution] - 2 * ll, ad,
                   int(x.size))


def fit_tails(values) -> dict[str, TailFit]:
    """Gumbel and GEV maximum-likelihood fits of ``values`` with their goodness of fit."""
    x = _sample(values)
    return {d: _summary(d, x, fit_extremes(x, d)) for d in DISTRIBUTIONS}


def better_fit(fits: dict[str, TailFit]) -> str:
    """The distribution with the lower AIC (Gumbel on a tie: the simpler model)."""
    if set(fits) != set(DISTRIBUTIONS):
        raise ConfigError("fits", sorted(fits), "a fit of each of " + ", ".join(DISTRIBUTIONS))
    return "gev" if fits["gev"].aic < fits["gumbel"].aic else "gumbel"


def _gev_nll(theta: np.ndarray, z: np.ndarray) -> float:
    """Negative log-likelihood of scipy's genextreme at (c, loc, ln scale): with y = (z - loc) /
    scale, -ln f = ln scale + (1 - c y)^(1/c) - (1/c - 1) ln(1 - c y) (Gumbel in the limit c -> 0)."""
    c, loc, log_s = float(theta[0]), float(theta[1]), float(theta[2])
    y = (z - loc) / math.exp(log_s)
    if abs(c) < 1e-9:
        return float(z.size * log_s + np.sum(y) + np.sum(np.exp(-y)))
    t = 1.0 - c * y
    if np.any(t <= 0):
        return np.inf
    lt = np.log(t)
    return float(z.size * log_s + np.sum(np.exp(lt / c)) - (1.0 / c - 1.0) * np.sum(lt))


def refit(values, distribution: str, start: tuple[float, ...]) -> tuple[float, ...]:
    """Maximum-likelihood refit of a resample, warm-started at ``start`` (a fit of the full
    sample, scipy's parameters). Same estimator as :func:`fit_tails`, for the bootstrap."""
    x = _sample(values)
    if distribution == "gumbel":
        return fit_extremes(x, "gumbel")  # scipy solves the Gumbel likelihood equations directly
    from scipy import optimize
    mu, sd = float(x.mean()), float(x.std())
    z = (x - mu) / sd
    c0, loc0, scale0 = start
    theta0 = np.array([c0, (loc0 - mu) / sd, math.log(scale0 / sd)])
    if not np.isfinite(_gev_nll(theta0, z)):
        return fit_extremes(x, "gev")  # the start lies outside this resample's support
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = optimize.minimize(_gev_nll, theta0, args=(z,), method="Nelder-Mead",
                              options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 2000})  # ~1e-5 of a quantile
    c, loc, log_scale = r.x
    return (float(c), mu + sd * float(loc), sd * math.exp(float(log_scale)))


def empirical_load_at(values, p) -> np.ndarray | float:
    """Sample load [N m] exceeded with probability ``p`` per block (Weibull positions)."""
    x = _sample(values)
    pa = np.asarray(p, float)
    if not np.all((pa > 0) & (pa < 1)):
        raise ConfigError("probability", p, "probabilities in (0, 1)")
    out = np.quantile(x, 1.0 - pa, method="weibull")
    return float(out) if np.ndim(out) == 0 else out


def resolution_limit(n: int) -> float:
    """Smallest exceedance probability a sample of ``n`` blocks resolves: about 2 / n."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError("n", n, "a positive number of blocks")
    return 2.0 / n


def resolution_warning(p: float, n: int) -> str | None:
    """A warning when ``p`` is below about 2 / n (fewer than two blocks beyond the load), else None."""
    limit = resolution_limit(n)
    if p < limit:
        return (f"p = {p:g} is below 2/n = {limit:.3g} ({n} blocks): fewer than two blocks exceed the load, "
                "the empirical value is the sample maximum and the fitted one an extrapolation")
    return None


def qq_table(values, fits: dict[str, TailFit]) -> dict[str, np.ndarray]:
    """The data of a Q-Q goodness-of-fit figure: ``probability`` (Weibull positions, largest
    first), ``empirical`` (sorted values [N m]) and one column per fit (its load at those
    probabilities [N m])."""
    x = np.sort(_sample(values))[::-1]
    p = np.arange(1, x.size + 1) / (x.size + 1.0)
    return {"probability": p, "empirical": x} | {d: np.asarray(f.load_at(p), float) for d, f in fits.items()}
