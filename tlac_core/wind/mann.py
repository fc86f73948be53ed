"""Mann (1994) uniform-shear turbulence: spectral tensor and FFT box generator.

Written from the published equations: J. Mann, "The spatial structure of neutral atmospheric
surface-layer turbulence", J. Fluid Mech. 273 (1994), and "Wind field simulation", Prob. Eng.
Mech. 13 (1998) (low-wavenumber correction, eq. 47). Strength alpha*eps^(2/3) = 1 m^(4/3)/s^2
throughout; boxes are rescaled to unit sigma_u anyway (see :meth:`MannTensor.generate`).

Box layout: float32 array (3, nx, ny, nz) of (u, v, w) [m/s] on the grid x_i = i dx (periodic in
all three axes as an FFT box), components along the box axes: x along the mean wind, y to the
left seen from upwind, z up. No high-frequency compensation: the lateral grid removes the
u-variance above about U/(2 dy) (notes/turbulence.md 3.4b), acceptable for controller studies.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import scipy.fft
from scipy.special import hyp2f1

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
GENERATOR_VERSION = "tlac-mann-1"

_K1_CHUNK = 256  # k1 planes per chunk: bounds the float64 temporaries to tens of MB
_FFT_WORKERS = 2


def von_karman_energy(k, length_scale: float):
    """Von Karman energy spectrum E(k) = L^(5/3) (kL)^4 / (1 + (kL)^2)^(17/6) [m^3/s^2]
    for alpha*eps^(2/3) = 1; ``k`` [rad/m], ``length_scale`` L [m]."""
    kl2 = (np.asarray(k, dtype=float) * length_scale) ** 2
    return length_scale ** (5.0 / 3.0) * kl2**2 / (1.0 + kl2) ** (17.0 / 6.0)


def _lifetime_exact(kl):
    """beta/Gamma = (kL)^(-2/3) / sqrt(2F1(1/3, 17/6; 4/3; -(kL)^-2)) (Mann 1994 eq. 3.13)."""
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


class MannTensor:
    """The amplitude tensor of one box geometry, computed once and reused for every seed.

    ``box`` gives the grid and Gamma; ``length_scale`` L [m] (see :func:`length_scale_for`).
    ``low_k_correction`` (default on; switching it off is for demonstration only: sigma_w/sigma_u
    then comes out near 1.1 instead of 0.5) applies Mann 1998 eq. 47 for |k1| < 3/L,
    |k2| < 4 pi/L_y, |k3| < 4 pi/L_z. Memory: 9 float32 per half-spectrum point
    (160 MB for the 8192 x 32 x 32 reference box).
    """

    def __init__(self, box: BoxConfig, length_scale: float, *, low_k_correction: bool = True):
        self.box, self.length_scale, self.gamma = box, float(length_scale), box.gamma
        self.low_k_correction = low_k_correction
        nx, ny, nz = box.nx, box.ny, box.nz
        lx, ly, lz = nx * box.dx, ny * box.dy, nz * box.dz
        k1 = 2.0 * math.pi * np.fft.fftfreq(nx, box.dx)
        k2 = 2.0 * math.pi * np.fft.fftfreq(ny, box.dy)
        k3 = 2.0 * math.pi * np.fft.rfftfreq(nz, box.dz)
        dks = (2 * math.pi / lx, 2 * math.pi / ly, 2 * math.pi / lz)
        # Amplitude of one lattice coefficient: sqrt(dk) for E|n|^2 = 1. The noise has E|n|^2 = 2
        # (unit real and imaginary parts); on the k3 = 0 and Nyquist planes irfftn keeps only
        # the Hermitian part (half the power), so those planes get sqrt(2) back.
        plane = np.full(len(k3), math.sqrt(dks[0] * dks[1] * dks[2] / 2.0))
        plane[0] *= math.sqrt(2.0)
        if nz % 2 == 0:
            plane[-1] *= math.sqrt(2.0)
        nzh = len(k3)
        self._amp = np.empty((nx, 3, 3, ny, nzh), dtype=np.float32)
        for c0 in range(0, nx, _K1_CHUNK):
            kk1, kk2, kk3 = np.meshgrid(k1[c0:c0 + _K1_CHUNK], k2, k3, indexing="ij")
            c = sheared_amplitude(kk1, kk2, kk3, self.length_scale, self.gamma) * plane[:, None, None]
            self._amp[c0:c0 + _K1_CHUNK] = np.moveaxis(c, (3, 4), (1, 2))
        if low_k_correction:
            i1 = np.flatnonzero(np.abs(k1) < 3.0 / self.length_scale)
            i2 = np.flatnonzero(np.abs(k2) < 2.0 * dks[1] - 1e-12)
            i3 = np.flatnonzero(np.abs(k3) < 2.0 * dks[2] - 1e-12)
            g1, g2, g3 = (a.ravel() for a in np.meshgrid(i1, i2, i3, indexing="ij"))
            corr = _low_k_amplitudes(k1[g1], k2[g2], k3[g3], dks, self.length_scale, self.gamma)
            self._amp[g1, :, :, g2, g3] = corr * plane[g3][:, None, None]
        # the k = 0 mode would be a random box-mean offset; the mean wind is added analytically
        self._amp[0, :, :, 0, 0] = 0.0

    @property
    def nbytes(self) -> int:
        """Memory held by the tensor [bytes]."""
        return self._amp.nbytes

    def generate_raw(self, seed: int | np.random.Generator) -> np.ndarray:
        """A box for alpha*eps^(2/3) = 1 m^(4/3)/s^2 (no rescaling): float32 (3, nx, ny, nz) [m/s].

        The noise is drawn in k1 order, so the numbers depend only on the seed, not on chunking."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(_check_seed(seed))
        nx, ny, nz = self.box.nx, self.box.ny, self.box.nz
        nzh = self._amp.shape[-1]
        spec = np.empty((3, nx, ny, nzh), dtype=np.complex64)
        tmp = np.empty((_K1_CHUNK, ny, nzh), dtype=np.complex64)
        for c0 in range(0, nx, _K1_CHUNK):
            c1 = min(c0 + _K1_CHUNK, nx)
            noise = rng.standard_normal((c1 - c0, 3, ny, nzh, 2), dtype=np.float32).view(np.complex64)[..., 0]
            amp, t = self._amp[c0:c1], tmp[: c1 - c0]
            for i in range(3):
                out = spec[i, c0:c1]
                np.multiply(amp[:, i, 0], noise[:, 0], out=out)
                for j in (1, 2):
                    np.multiply(amp[:, i, j], noise[:, j], out=t)
                    out += t
        return scipy.fft.irfftn(
            spec, s=(nx, ny, nz), axes=(1, 2, 3), norm="forward", workers=_FFT_WORKERS, overwrite_x=True
        )

    def generate(self, seed: int | np.random.Generator) -> np.ndarray:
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
        raise ConfigError("seed", seed, "an integer >= 0 and < 2**32, or a numpy Generator")
    return int(seed)


def generate_box(box: BoxConfig, seed: int, hub_height: float, *,
                 low_k_correction: bool = True) -> np.ndarray:
    """One unit-sigma_u box (see :meth:`MannTensor.generate`); builds the tensor for it alone."""
    tensor = MannTensor(box, length_scale_for(box, hub_height), low_k_correction=low_k_correction)
    return tensor.generate(seed)
