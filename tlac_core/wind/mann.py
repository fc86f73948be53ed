"""Mann (1994) uniform-shear turbulence: spectral tensor and FFT box generator.

Written from the published equations: J. Mann, "The spatial structure of neutral atmospheric
surface-layer turbulence", J. Fluid Mech. 273 (1994), and "Wind field simulation", Prob. Eng.
Mech. 13 (1998) (low-wavenumber correction, eq. 47; high-frequency compensation, appendix A).
Strength alpha*eps^(2/3) = 1 m^(4/3)/s^2 throughout; boxes are rescaled to unit sigma_u anyway
(see :meth:`MannTensor.generate`).

Generation domain: nx x ny_domain x nz_domain points, periodic in all three axes (an FFT box);
the box returned is the window of its first ny x nz lateral points, so two points of the window
see each other through a periodic image no closer than ny_domain dy - (ny - 1) dy (192 m for the
default 64-point, 6 m domain and 33-point window), i.e. the window is not periodic in y and z.

Box layout: float32 array (3, nx, ny, nz) of (u, v, w) [m/s] on the grid x_i = i dx (periodic
along x), components along the box axes: x along the mean wind, y to the left seen from upwind,
z up. High-frequency compensation (on by default): per k1, each component's row of the amplitude
tensor is scaled so that the grid holds the whole one-point variance F_ii(k1) of the model (the
part above the lateral Nyquist wavenumbers pi/dy, pi/dz is folded onto the grid, as in Mann 1998
eq. A.6 summed over all aliases); without it the 6 m grid loses most u-variance above ~U/(2 dy).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numpy as np

from tlac_core._jit import njit
from tlac_core.config import BoxConfig
from tlac_core.schema import ConfigError
from tlac_core.wind.iec import mann_length_scale

__all__ = [
    "GENERATOR_VERSION",
    "von_karman_energy",
    "eddy_lifetime",
    "sheared_amplitude",
    "spectral_tensor",
    "length_scale_for",
    "MannTensor",
    "generate_box",
]

#: Bump when the numbers a seed produces change (part of the box cache key).
GENERATOR_VERSION = "tlac-mann-2"

_K1_CHUNK = 32  # k1 planes per chunk: bounds the float64 temporaries to ~100 MB at 64 x 64
_FFT_WORKERS = 2
_NOISE_THREADS = 2  # noise chunks have their own streams: the numbers do not depend on threading


def von_karman_energy(k, length_scale: float):
    """Von Karman energy spectrum E(k) = L^(5/3) (kL)^4 / (1 + (kL)^2)^(17/6) [m^3/s^2]
    for alpha*eps^(2/3) = 1; ``k`` [rad/m], ``length_scale`` L [m]."""
    kl2 = (np.asarray(k, dtype=float) * length_scale) ** 2
    return length_scale ** (5.0 / 3.0) * kl2**2 / (1.0 + kl2) ** (17.0 / 6.0)


def _lifetime_exact(kl):
    """beta/Gamma = (kL)^(-2/3) / sqrt(2F1(1/3, 17/6; 4/3; -(kL)^-2)) (Mann 1994 eq. 3.13)."""
    from scipy.special import hyp2f1  # scipy's special and fft on use: the dashboard's start needs neither

    kl = np.asarray(kl, dtype=float)
    return kl ** (-2.0 / 3.0) / np.sqrt(hyp2f1(1.0 / 3.0, 17.0 / 6.0, 4.0 / 3.0, -(kl**-2)))


@lru_cache(maxsize=1)
def _lifetime_table() -> tuple[np.ndarray, np.ndarray]:
    # log(beta/Gamma) is smooth in log(kL) (slopes -1 to -2/3): a fine table interpolated
    # linearly is accurate to ~1e-6 and ten times cheaper than hyp2f1 on millions of k.
    logkl = np.linspace(math.log(1e-7), math.log(1e5), 6001)
    return logkl, np.log(_lifetime_exact(np.exp(logkl)))


def eddy_lifetime(k, length_scale: float, gamma: float, *, exact: bool = False):
    """Non-dimensional eddy lifetime beta(k) = Gamma t_e dU/dz [-] (Mann 1994 eq. 3.13).

    ``k`` [rad/m] > 0. Uses a tabulated fit of log beta unless ``exact``."""
    kl = np.asarray(k, dtype=float) * length_scale
    if exact:
        return gamma * _lifetime_exact(kl)
    logkl, logb = _lifetime_table()
    x = np.log(np.maximum(kl, 1e-300))
    out = np.asarray(np.exp(np.interp(x, logkl, logb)), dtype=float)
    outside = (x < logkl[0]) | (x > logkl[-1])
    if np.any(outside):  # rare (quadrature nodes near k = 0): evaluate those exactly
        out[outside] = _lifetime_exact(kl[outside])
    return gamma * out


def sheared_amplitude(k1, k2, k3, length_scale: float, gamma: float) -> np.ndarray:
    """Square-root spectral tensor C(k) (shape (..., 3, 3)) [m^(5/2)/s] of the Mann
    uniform-shear model, Phi = C C^T, for alpha*eps^(2/3) = 1; k components [rad/m].

    C = A(k) C_iso(k0): C_iso is the isotropic von Karman square root at the undistorted wave
    vector k0 = (k1, k2, k3 + beta k1), A the rapid-distortion matrix with zeta_1, zeta_2 of
    Mann 1994 eq. 3.16-3.17. The arctan there is the difference atan(k30/s) - atan(k3/s) of the
    distortion integral; we evaluate it with arctan2 so it stays on the right branch when the
    printed denominator k0^2 - beta k1 k30 turns negative (large beta at low k). C(0) = 0.
    """
    k1, k2, k3 = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (k1, k2, k3)))
    ksq = k1 * k1 + k2 * k2 + k3 * k3
    zero = ksq == 0.0
    ksq = np.where(zero, 1.0, ksq)
    beta = np.where(zero, 0.0, eddy_lifetime(np.sqrt(ksq), length_scale, gamma))
    bk1 = beta * k1
    k30 = k3 + bk1
    k0sq = k1 * k1 + k2 * k2 + k30 * k30
    s2 = k1 * k1 + k2 * k2
    on_axis = s2 == 0.0  # k1 = k2 = 0: c1, c2 are 0/0 there; the k1 = 0 limits below apply
    s2 = np.where(on_axis, 1.0, s2)
    s = np.sqrt(s2)
    c1 = bk1 * k1 * (k0sq - 2.0 * k30 * k30 + bk1 * k30) / (ksq * s2)
    c2 = k2 * k0sq / (s2 * s) * np.arctan2(bk1 * s, k0sq - k30 * bk1)
    k1_zero = k1 == 0.0
    safe_k1 = np.where(k1_zero, 1.0, k1)
    # k1 -> 0 limits: zeta_1 -> -beta, zeta_2 -> 0 (the shear tilts w into u linearly in beta)
    zeta1 = np.where(k1_zero, -beta, c1 - k2 / safe_k1 * c2)
    zeta2 = np.where(k1_zero, 0.0, k2 / safe_k1 * c1 + c2)
    zeta2 = np.where(on_axis, 0.0, zeta2)
    k0sq = np.where(zero, 1.0, k0sq)
    a = np.where(zero, 0.0, np.sqrt(von_karman_energy(np.sqrt(k0sq), length_scale) / (4.0 * math.pi)) / k0sq)
    a33 = k0sq / ksq
    out = np.empty(k1.shape + (3, 3))
    out[..., 0, 0] = a * zeta1 * k2
    out[..., 0, 1] = a * (k30 - zeta1 * k1)
    out[..., 0, 2] = -a * k2
    out[..., 1, 0] = a * (zeta2 * k2 - k30)
    out[..., 1, 1] = -a * zeta2 * k1
    out[..., 1, 2] = a * k1
    out[..., 2, 0] = a * a33 * k2
    out[..., 2, 1] = -a * a33 * k1
    out[..., 2, 2] = 0.0
    return out


def spectral_tensor(k1, k2, k3, length_scale: float, gamma: float) -> np.ndarray:
    """Mann spectral velocity tensor Phi_ij(k) (shape (..., 3, 3)) [m^5/s^2] for
    alpha*eps^(2/3) = 1; k components [rad/m]."""
    c = sheared_amplitude(k1, k2, k3, length_scale, gamma)
    return c @ np.swapaxes(c, -1, -2)


def length_scale_for(box: BoxConfig, hub_height: float) -> float:
    """The Mann length scale L [m] of ``box``: its own, else 0.8 Lambda_1 at ``hub_height`` [m]."""
    return box.length_scale if box.length_scale is not None else mann_length_scale(hub_height)


def _gauss_sinc2(dk: float, n_cells: int = 2, per_half_cell: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights for the average over kappa with the weight sinc^2(kappa l/2) l/(2 pi),
    l = 2 pi/dk (the finite-box window of Mann 1998 eq. 46), truncated to +-n_cells*dk and
    renormalised (the main lobe and first side lobe hold ~95 % of the weight)."""
    x, w = np.polynomial.legendre.leggauss(per_half_cell)
    edges = np.arange(-2 * n_cells, 2 * n_cells + 1) * (dk / 2.0)
    nodes = ((edges[:-1, None] + edges[1:, None]) / 2.0 + x[None, :] * dk / 4.0).ravel()
    weights = (np.broadcast_to(w, (len(edges) - 1, per_half_cell)) * dk / 4.0).ravel()
    weights = weights * np.sinc(nodes / dk) ** 2  # np.sinc(t) = sin(pi t)/(pi t)
    return nodes, weights / weights.sum()


def _low_k_amplitudes(k1, k2, k3, dks, length_scale, gamma) -> np.ndarray:
    """Mann 1998 eq. 47: square root of the window-averaged tensor at lattice points (m,) ->
    (m, 3, 3). Cell average (box-car) along k1, sinc^2 window along k2 and k3."""
    g1, w1 = np.polynomial.legendre.leggauss(3)
    n1, w1 = g1 * dks[0] / 2.0, w1 / 2.0
    n2, w2 = _gauss_sinc2(dks[1])
    n3, w3 = _gauss_sinc2(dks[2])
    q1, q2, q3 = (a.ravel() for a in np.meshgrid(n1, n2, n3, indexing="ij"))
    wq = np.einsum("i,j,k->ijk", w1, w2, w3).ravel()
    out = np.empty((len(k1), 3, 3))
    for i in range(0, len(k1), 32):  # ~1700 points at the reference grid, 768 nodes each
        sl = slice(i, i + 32)
        phi = spectral_tensor(k1[sl, None] + q1, k2[sl, None] + q2, k3[sl, None] + q3, length_scale, gamma)
        avg = np.einsum("q,pqij->pij", wq, phi)
        lam, vec = np.linalg.eigh(avg)
        out[sl] = (vec * np.sqrt(np.clip(lam, 0.0, None))[:, None, :]) @ np.swapaxes(vec, -1, -2)
    return out


def _axis_nodes(k_nyq: float, k_max: float) -> tuple[np.ndarray, int]:
    """Symmetric quadrature nodes for one lateral axis, geometric from 1e-5 rad/m, with +-k_nyq
    among them; returns the nodes and the index range (lo, hi) of |k| <= k_nyq as lo."""
    inner = np.geomspace(1e-5, k_nyq, 64)
    outer = np.geomspace(k_nyq, max(k_max, 40.0 * k_nyq), 48)[1:]
    pos = np.concatenate([inner, outer])
    return np.concatenate([-pos[::-1], [0.0], pos]), len(outer)


@lru_cache(maxsize=8)
def variance_ratio_table(length_scale: float, gamma: float, dy: float, dz: float) -> tuple[np.ndarray, np.ndarray]:
    """High-frequency compensation factors: for k1 [rad/m] on a table (m,), the ratio (m, 3) of
    the model's one-point spectrum F_ii(k1) = int int Phi_ii dk2 dk3 over all (k2, k3) to the same
    integral inside the lateral Nyquist square |k2| < pi/dy, |k3| < pi/dz [-] (trapezoidal rule
    on geometric nodes; the lattice of the box holds the inside part)."""
    k1_tab = np.concatenate([[0.0], np.geomspace(1e-4, 100.0, 60)])
    k2, c2 = _axis_nodes(math.pi / dy, 2000.0 * math.pi / dy)
    k3, c3 = _axis_nodes(math.pi / dz, 2000.0 * math.pi / dz)
    in2, in3 = slice(c2, len(k2) - c2), slice(c3, len(k3) - c3)
    ratio = np.ones((len(k1_tab), 3))
    kk2, kk3 = np.meshgrid(k2, k3, indexing="ij")
    for i, k1 in enumerate(k1_tab):
        c = sheared_amplitude(np.full(kk2.shape, k1), kk2, kk3, length_scale, gamma)
        diag = np.einsum("...ij,...ij->...i", c, c)  # Phi_ii = sum_j C_ij^2
        total = np.trapezoid(np.trapezoid(diag, k3, axis=1), k2, axis=0)
        inside = np.trapezoid(np.trapezoid(diag[in2, in3], k3[in3], axis=1), k2[in2], axis=0)
        ratio[i] = np.where(inside > 0.0, total / np.where(inside > 0.0, inside, 1.0), 1.0)
    return k1_tab, ratio


def variance_ratio(k1, length_scale: float, gamma: float, dy: float, dz: float) -> np.ndarray:
    """:func:`variance_ratio_table` interpolated to ``k1`` >= 0 [rad/m]: shape (len(k1), 3)."""
    tab, ratio = variance_ratio_table(float(length_scale), float(gamma), float(dy), float(dz))
    k1 = np.abs(np.asarray(k1, dtype=float))
    x, xt = np.log(np.maximum(k1, 1e-4)), np.log(tab[1:])
    return np.stack([np.interp(x, xt, ratio[1:, i]) for i in range(3)], axis=-1)


@njit(cache=True, nogil=True)
def _mix(amp, noise, out):
    """out[i, a, j, l] = sum_m amp[a, i, m, j, l] noise[a, m, j, l] (one k1 chunk, no temporaries)."""
    for a in range(amp.shape[0]):
        for j in range(amp.shape[3]):
            for m in range(amp.shape[4]):
                n0 = noise[a, 0, j, m]
                n1 = noise[a, 1, j, m]
                n2 = noise[a, 2, j, m]
                for i in range(3):
                    out[i, a, j, m] = amp[a, i, 0, j, m] * n0 + amp[a, i, 1, j, m] * n1 + amp[a, i, 2, j, m] * n2


def _seed_sequence(seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):  # draws the entropy from it (advances it)
        return np.random.SeedSequence(seed.integers(0, 2**32, size=4, dtype=np.uint64).tolist())
    if isinstance(seed, (list, tuple)):
        if not seed:
            raise ConfigError("seed", seed, "a non-empty sequence of integers >= 0 and < 2**32")
        return np.random.SeedSequence([_check_seed(s) for s in seed])
    return np.random.SeedSequence(_check_seed(seed))


class MannTensor:
    """The amplitude tensor of one box geometry, computed once and reused for every seed.

    ``box`` gives the grid (with dx resolved: :meth:`BoxConfig.for_case`), Gamma and whether to
    compensate high frequencies; ``length_scale`` L [m] (see :func:`length_scale_for`).
    ``low_k_correction`` (default on; switching it off is for demonstration only: sigma_w/sigma_u
    then comes out near 1.1 instead of 0.5) applies Mann 1998 eq. 47 for |k1| < 3/L,
    |k2| < 4 pi/L_y, |k3| < 4 pi/L_z (L_y, L_z of the generation domain). The half spectrum is
    kept along k1 (k1 >= 0), so the lateral transforms run first and only the kept window goes
    through the long x transform. Memory: 9 float32 per half-spectrum point (302 MB for the
    4096 x 64 x 64 reference domain).
    """

    def __init__(self, box: BoxConfig, length_scale: float, *, low_k_correction: bool = True):
        if box.dx is None:
            raise ConfigError("dx", None, "a resolved spacing (BoxConfig.for_case(wind_speed, duration))")
        self.box, self.length_scale, self.gamma = box, float(length_scale), box.gamma
        self.low_k_correction = low_k_correction
        nx, n2, n3 = box.nx, box.ny_domain, box.nz_domain
        lx, ly, lz = nx * box.dx, n2 * box.dy, n3 * box.dz
        k1 = 2.0 * math.pi * np.fft.rfftfreq(nx, box.dx)
        k2 = 2.0 * math.pi * np.fft.fftfreq(n2, box.dy)
        k3 = 2.0 * math.pi * np.fft.fftfreq(n3, box.dz)
        dks = (2 * math.pi / lx, 2 * math.pi / ly, 2 * math.pi / lz)
        # Amplitude of one lattice coefficient: sqrt(dk) for E|n|^2 = 1. The noise has E|n|^2 = 2
        # (unit real and imaginary parts); on the k1 = 0 and Nyquist planes the x transform keeps
        # only the real part (half the power), so those planes get sqrt(2) back.
        plane = np.full(len(k1), math.sqrt(dks[0] * dks[1] * dks[2] / 2.0))
        plane[0] *= math.sqrt(2.0)
        plane[-1] *= math.sqrt(2.0)  # nx is even
        if box.high_frequency_compensation:
            plane = plane[:, None] * np.sqrt(variance_ratio(k1, self.length_scale, self.gamma, box.dy, box.dz))
        else:
            plane = np.repeat(plane[:, None], 3, axis=1)
        self._amp = np.empty((len(k1), 3, 3, n2, n3), dtype=np.float32)
        for c0 in range(0, len(k1), _K1_CHUNK):
            kk1, kk2, kk3 = np.meshgrid(k1[c0:c0 + _K1_CHUNK], k2, k3, indexing="ij")
            c = sheared_amplitude(kk1, kk2, kk3, self.length_scale, self.gamma)
            c *= plane[c0:c0 + _K1_CHUNK, None, None, :, None]  # row i scaled by its own factor
            self._amp[c0:c0 + _K1_CHUNK] = np.moveaxis(c, (3, 4), (1, 2))
        if low_k_correction:
            i1 = np.flatnonzero(k1 < 3.0 / self.length_scale)
            i2 = np.flatnonzero(np.abs(k2) < 2.0 * dks[1] - 1e-12)
            i3 = np.flatnonzero(np.abs(k3) < 2.0 * dks[2] - 1e-12)
            g1, g2, g3 = (a.ravel() for a in np.meshgrid(i1, i2, i3, indexing="ij"))
            corr = _low_k_amplitudes(k1[g1], k2[g2], k3[g3], dks, self.length_scale, self.gamma)
            self._amp[g1, :, :, g2, g3] = corr * plane[g1][:, :, None]
        # the k = 0 mode would be a random box-mean offset; the mean wind is added analytically
        self._amp[0, :, :, 0, 0] = 0.0

    @property
    def nbytes(self) -> int:
        """Memory held by the tensor [bytes]."""
        return self._amp.nbytes

    def generate_raw(self, seed: int | Sequence[int] | np.random.SeedSequence | np.random.Generator) -> np.ndarray:
        """A box for alpha*eps^(2/3) = 1 m^(4/3)/s^2 (no rescaling): float32 (3, nx, ny, nz) [m/s],
        the window of the first ny x nz lateral points of the generation domain.

        ``seed``: an integer, a sequence of integers (entropy words of a SeedSequence), a
        SeedSequence, or a Generator (four entropy words are drawn from it). The noise of each
        chunk of k1 planes comes from its own spawned stream, so the numbers depend only on the
        seed and the geometry, not on the threads."""
        import scipy.fft

        children = _seed_sequence(seed).spawn((self._amp.shape[0] + _K1_CHUNK - 1) // _K1_CHUNK)
        box = self.box
        n2, n3 = box.ny_domain, box.nz_domain
        nxh = self._amp.shape[0]
        spec = np.empty((3, nxh, n2, n3), dtype=np.complex64)
        local = threading.local()  # one noise buffer per thread, reused over its chunks

        def fill(ci: int) -> None:
            c0, c1 = ci * _K1_CHUNK, min((ci + 1) * _K1_CHUNK, nxh)
            if not hasattr(local, "buf"):
                local.buf = np.empty((_K1_CHUNK, 3, n2, n3, 2), dtype=np.float32)
            raw = local.buf[: c1 - c0]
            np.random.Generator(np.random.PCG64(children[ci])).standard_normal(out=raw, dtype=np.float32)
            _mix(self._amp[c0:c1], raw.view(np.complex64)[..., 0], spec[:, c0:c1])

        with ThreadPoolExecutor(_NOISE_THREADS) as pool:
            list(pool.map(fill, range(len(children))))
        out = np.empty((3, box.nx, box.ny, box.nz), dtype=np.float32)
        for i in range(3):
            # lateral transforms, each followed by the crop to the window (z first: fewer y rows)
            lat = scipy.fft.ifft(spec[i], axis=2, norm="forward", workers=_FFT_WORKERS, overwrite_x=True)
            lat = scipy.fft.ifft(lat[:, :, : box.nz], axis=1, norm="forward", workers=_FFT_WORKERS)
            window = np.ascontiguousarray(np.moveaxis(lat[:, : box.ny], 0, -1))  # x last: contiguous FFTs
            del lat
            out[i] = np.moveaxis(scipy.fft.irfft(window, n=box.nx, axis=-1, norm="forward", workers=_FFT_WORKERS),
                                 -1, 0)
        return out

    def generate(self, seed: int | Sequence[int] | np.random.SeedSequence | np.random.Generator) -> np.ndarray:
        """A unit box: float32 (3, nx, ny, nz), rescaled so that its realised sigma_u over the
        whole box is exactly 1 [-]. v and w are scaled by the same factor, which keeps the Mann
        ratios sigma_v/sigma_u ~ 0.7 and sigma_w/sigma_u ~ 0.5 of the realisation.
        Multiply by sigma_1 [m/s] to get the turbulence of a case."""
        box = self.generate_raw(seed)
        box *= np.float32(1.0 / component_std(box[0]))
        return box


def component_std(a: np.ndarray) -> float:
    """Population standard deviation of a float32 array, accumulated in float64 in slices
    (no full-size float64 temporary)."""
    n, s, s2 = a.size, 0.0, 0.0
    for c in np.array_split(a.reshape(a.shape[0], -1), max(1, a.shape[0] // 512)):
        d = c.astype(np.float64).ravel()
        s += d.sum()
        s2 += d @ d
    mean = s / n
    return math.sqrt(max(s2 / n - mean * mean, 0.0))


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**32:
        raise ConfigError("seed", seed, "an integer >= 0 and < 2**32")
    return int(seed)


def generate_box(box: BoxConfig, seed: int, hub_height: float, *,
                 low_k_correction: bool = True) -> np.ndarray:
    """One unit-sigma_u box (see :meth:`MannTensor.generate`); builds the tensor for it alone."""
    tensor = MannTensor(box, length_scale_for(box, hub_height), low_k_correction=low_k_correction)
    return tensor.generate(seed)
