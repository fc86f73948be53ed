"""The 'actual' rotor-averaged wind: least-squares fit u = U_eff + delta_h y + delta_v z.

DESIGN.md 4.1 / the method's paper: the fit of the rotor-axis component over the grid points
inside the rotor disk at the rotor plane, every time step; then I_eff = std(U_eff)/mean(U_eff)
and the resultant shear delta = sqrt(delta_h^2 + delta_v^2). y is positive to the left seen from
upwind, z up, both relative to the hub [m]; shears are in 1/s.

For a yawed inflow (theta != 0) the rotor plane is skewed against the box cross-section by up to
R |sin theta| along the wind (12 m, about 1 s of travel, at 8 deg for the DTU 10 MW). The reference
average uses the box cross-section through the hub, i.e. the box grid nodes inside the disk of
the given radius, as the paper's fit of box planes does; the rotor-axis component there is
u_r = u_w cos theta - v_w sin theta.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from tlac_core._jit import njit
from tlac_core.paths import write_atomically
from tlac_core.schema import ConfigError
from tlac_core.wind.deterministic import deterministic_terms

if TYPE_CHECKING:
    from tlac_core.wind.field import WindField

__all__ = [
    "LinearShear",
    "RotorAverage",
    "linear_shear_weights",
    "fit_linear_shear",
    "disk_mask",
    "rotor_average",
    "summarize",
]


class LinearShear(NamedTuple):
    """Least-squares linear inflow: ``u_eff`` [m/s], ``delta_h`` [1/s] (d u/d y, y to the left),
    ``delta_v`` [1/s] (d u/d z, z up); arrays of the batch shape."""

    u_eff: np.ndarray
    delta_h: np.ndarray
    delta_v: np.ndarray

    @property
    def delta(self) -> np.ndarray:
        """Resultant shear sqrt(delta_h^2 + delta_v^2) [1/s]."""
        return np.hypot(self.delta_h, self.delta_v)


@dataclass(frozen=True)
class RotorAverage:
    """Statistics of a rotor-average time series (per case when batched): mean U_eff [m/s],
    I_eff = std(U_eff)/mean(U_eff) [-], mean and standard deviation of delta [1/s]."""

    u_eff_mean: np.ndarray | float
    i_eff: np.ndarray | float
    delta_mean: np.ndarray | float
    delta_std: np.ndarray | float


def summarize(fit: LinearShear, axis: int = -1) -> RotorAverage:
    """:class:`RotorAverage` of a fitted time series along ``axis`` (the time axis)."""
    u = np.asarray(fit.u_eff, dtype=float)
    mean = u.mean(axis=axis)
    delta = fit.delta
    out = (mean, u.std(axis=axis) / mean, delta.mean(axis=axis), delta.std(axis=axis))
    return RotorAverage(*(float(a) if np.ndim(a) == 0 else a for a in out))


def linear_shear_weights(y, z, mask=None) -> np.ndarray:
    """Least-squares weights (3, *P) such that (U_eff, delta_h, delta_v) = sum over points of
    weights * u. ``y``, ``z`` [m] and the boolean ``mask`` (points used) broadcast to the point
    shape P; weights are zero outside the mask."""
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    mask = np.ones((), bool) if mask is None else np.asarray(mask, dtype=bool)
    shape = np.broadcast_shapes(y.shape, z.shape, mask.shape)
    y, z, mask = (np.broadcast_to(a, shape) for a in (y, z, mask))
    design = np.stack([np.ones(int(mask.sum())), y[mask], z[mask]], axis=1)
    if design.shape[0] < 3 or np.linalg.matrix_rank(design) < 3:
        raise ConfigError("mask", f"{design.shape[0]} points", "at least 3 points not on one line")
    w = np.zeros((3,) + shape)
    w[:, mask] = np.linalg.pinv(design)
    return w


def fit_linear_shear(u, y, z, mask=None) -> LinearShear:
    """Fit u = U_eff + delta_h y + delta_v z over the points selected by ``mask``.

    ``u`` [m/s] has shape (..., *P) where P is the broadcast shape of ``y``, ``z`` [m] and
    ``mask``; leading axes are a batch (cases, times). Returns arrays of the batch shape."""
    w = linear_shear_weights(y, z, mask)
    u = np.asarray(u, dtype=float)
    p = w.ndim - 1
    if u.shape[u.ndim - p:] != w.shape[1:]:
        raise ValueError(f"u must end with the point shape {w.shape[1:]}, got {u.shape}")
    coef = np.tensordot(u, w, axes=(list(range(u.ndim - p, u.ndim)), list(range(1, p + 1))))
    return LinearShear(coef[..., 0], coef[..., 1], coef[..., 2])


def disk_mask(y, z, radius: float) -> np.ndarray:
    """Boolean (len(y), len(z)) grid mask of the nodes with y^2 + z^2 <= radius^2 [m]."""
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    return y[:, None] ** 2 + z[None, :] ** 2 <= radius**2 * (1.0 + 1e-12)


_PLANE_FITS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # field -> {radius: fits}

#: Tag of the plane fits kept beside a cached box (a change of their computation changes it).
PLANE_FIT_VERSION = 1


def _fits_path(box_file: Path, radius: float) -> Path:
    """Where the plane fits of the box cached in ``box_file`` over the disk of ``radius`` [m] are
    kept: beside it. The box file's name holds its content key, so the fits stay its fits."""
    return box_file.with_name(f"{box_file.stem}.planes-r{radius!r}-v{PLANE_FIT_VERSION}.npy")


def _box_plane_fits(field: WindField, b: int, points: np.ndarray, wmat: np.ndarray, radius: float) -> np.ndarray:
    """The fits (2, nx, 3) of box ``b``'s planes: read from beside its cache file, else computed
    (and kept there when the box has a file): 0.02-0.06 CPU-s a box, which every run of its case
    (each TLAC run, a sweep's sets) paid again, against 1 ms to read them."""
    nx = field.box.nx
    box_file = field.box_files[b]
    path = None if box_file is None else _fits_path(box_file, radius)
    if path is not None:
        with contextlib.suppress(OSError, ValueError, EOFError):
            kept = np.load(path, allow_pickle=False)
            if kept.dtype == np.float64 and kept.shape == (2, nx, 3) and np.all(np.isfinite(kept)):
                return kept
    fits = np.empty((2, nx, 3))
    # compiled, not BLAS: a threaded sgemm sums in an order that depends on its thread
    # count, and runs of one case must agree bit for bit on every executor
    _fit_planes(field.node_box(b).reshape(nx, -1, 3), points, wmat, fits)
    if path is not None:
        with contextlib.suppress(OSError):  # a read-only cache: computed each time
            write_atomically(path, lambda fh: np.save(fh, fits, allow_pickle=False))
    return fits


def _plane_fits(field: WindField, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Per unit box and x-plane, the fit (3 coefficients) of its u and v over the disk nodes:
    (n_boxes, 2, nx, 3); and the fit of each case's mean-profile shape (n_cases, 3). Cached on
    the field, and each box's plane fits beside its cache file."""
    cache = _PLANE_FITS.setdefault(field, {})
    if radius in cache:
        return cache[radius]
    y, z = field.y_nodes, field.z_nodes
    mask = disk_mask(y, z, radius)
    w = linear_shear_weights(y[:, None], z[None, :], mask)
    points = np.flatnonzero(mask)  # the weights are exactly 0 elsewhere: skipping them changes no bit
    wmat = np.ascontiguousarray(w.reshape(3, -1).T[points])  # (n_points, 3)
    fits = np.stack([_box_plane_fits(field, b, points, wmat, radius) for b in range(field.n_boxes)])
    zz = np.broadcast_to(z[None, :], mask.shape)
    mean_fit = np.stack([np.tensordot(w, field.profile_factor(zz, c), axes=([1, 2], [0, 1]))
                         for c in range(field.n_cases)])
    cache[radius] = (fits, mean_fit)
    return cache[radius]


@njit(cache=True, nogil=True)
def _fit_planes(nodes, points, wmat, out):
    """out[c, i, :] = sum over k of nodes[i, points[k], c] wmat[k, :] for c = 0, 1 (u, v) in
    float64, in a fixed order; ``nodes`` (nx, ny nz, 3) node-major."""
    for i in range(nodes.shape[0]):
        for c in range(2):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            for k in range(points.shape[0]):
                v = np.float64(nodes[i, points[k], c])
                a0 += v * wmat[k, 0]
                a1 += v * wmat[k, 1]
                a2 += v * wmat[k, 2]
            out[c, i, 0] = a0
            out[c, i, 1] = a1
            out[c, i, 2] = a2


def rotor_average(field: WindField, times, radius: float) -> LinearShear:
    """The actual rotor average of the rotor-axis component u_r for every case of ``field``
    (a :class:`~tlac_core.wind.field.WindField`) at ``times`` [s] (1-d), over the box nodes
    inside the disk of ``radius`` [m]: arrays (n_cases, n_times).

    The fit is linear in the field, so each box x-plane is fitted once (then cached per radius),
    interpolated linearly to box x = U t, scaled by sigma_u, rotated by theta (u_r mixes u and v)
    and added to the constant fit of the mean profile and the deterministic terms (a uniform
    gust and linear shears, fitted exactly) - exactly the fit of the trilinearly sampled field
    at those nodes."""
    real = isinstance(radius, numbers.Real) and not isinstance(radius, bool)
    if not (real and math.isfinite(radius) and radius > 0):
        raise ConfigError("radius", radius, "a finite number > 0 m")
    half = min((field.box.ny - 1) * field.box.dy, (field.box.nz - 1) * field.box.dz) / 2.0
    if radius > half + 1e-9:
        raise ConfigError("radius", radius, f"<= {half:g} m (half the lateral span of the box grid)")
    t = np.asarray(times, dtype=float)
    if t.ndim != 1:
        raise ValueError("times must be 1-d")
    fits, mean_fit = _plane_fits(field, float(radius))
    nx = field.box.nx
    fx = field.wind_speed[:, None] * t[None, :] / field.dx[:, None]  # box x at the hub plane, grid units
    i0 = np.floor(fx)
    a = (fx - i0)[..., None]
    i0 = i0.astype(np.intp) % nx
    i1 = (i0 + 1) % nx
    b = field.box_index[:, None]
    fu = fits[b, 0, i0] * (1.0 - a) + fits[b, 0, i1] * a  # (n, T, 3)
    fv = fits[b, 1, i0] * (1.0 - a) + fits[b, 1, i1] * a
    c, s = np.cos(field.direction)[:, None, None], np.sin(field.direction)[:, None, None]
    sig, u_mean = field.sigma_u[:, None, None], field.wind_speed[:, None, None] * mean_fit[:, None, :]
    gust, d_v, d_h = deterministic_terms(field.deterministic, t)  # (n, T) each
    u_mean = u_mean + np.stack([gust, d_h, d_v], axis=-1)
    coef = c * (u_mean + sig * fu) - s * sig * fv
    return LinearShear(coef[..., 0], coef[..., 1], coef[..., 2])
