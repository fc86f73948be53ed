"""Our Mann generator against DTU's hipersim (an independent implementation, test-time only: it
is installed with --no-deps by test.sh, because its full dependency set pulls GPL wetb).

Matched: alpha eps^(2/3) = 1, L = 33.6 m, Gamma = 3.9, grid 2048 x 32 x 32 kept of a
2048 x 64 x 64 domain (hipersim's default y/z doubling), spacing 4.8 x 6 x 6 m, no
high-frequency compensation on either side (hipersim's compensations differ from ours; ours is
checked against theory in test_wind_mann / test_wind_inflow). Both keep the first 32 x 32 lateral
points. Seeds cannot be matched (different random streams), so the fields are compared through
their statistics, with tolerances of about three times the seed noise of 4 seeds each."""

import os

import numpy as np
import pytest
from wind_helpers import GAMMA, L_IEC

from tlac_core.config import BoxConfig
from tlac_core.wind.mann import MannTensor, spectral_tensor

if os.environ.get("CI"):
    import hipersim  # noqa: F401  (CI installs it: test.sh)
else:
    pytest.importorskip("hipersim", reason="test oracle; test.sh installs it (pip install --no-deps hipersim)")

NX, NY, NZ, DX, DY, DZ = 2048, 32, 32, 4.8, 6.0, 6.0
SEEDS = (11, 12, 13, 14)


def test_spectral_tensor_matches_hipersim_at_random_k():
    """Phi_ij at 300 random wave vectors (|k| log-uniform in 1e-3..2 rad/m, random directions):
    within 0.5 % of sqrt(Phi_ii Phi_jj) (hipersim uses a rational fit of the eddy lifetime; ours
    the hypergeometric function)."""
    from hipersim.turbgen.manntensor import manntensorcomponents

    rng = np.random.default_rng(0)
    mag = np.exp(rng.uniform(np.log(1e-3), np.log(2.0), 300))
    d = rng.normal(size=(300, 3))
    k = d / np.linalg.norm(d, axis=1)[:, None] * mag[:, None]
    ours = spectral_tensor(k[:, 0], k[:, 1], k[:, 2], L_IEC, GAMMA)
    theirs = manntensorcomponents(k[:, 0], k[:, 1], k[:, 2], GAMMA, L_IEC, 1.0, 2)  # 11 22 33 12 13 23
    for phi, (i, j) in zip(theirs, [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)], strict=True):
        scale = np.sqrt(ours[:, i, i] * ours[:, j, j])
        assert np.max(np.abs(ours[:, i, j] - phi) / scale) < 5e-3, (i, j)


@pytest.fixture(scope="module")
def box_pairs():
    """4 raw boxes from each generator, float32 (4, 3, NX, NY, NZ) each."""
    from hipersim import MannSpectralTensor

    theirs_tensor = MannSpectralTensor(1.0, L_IEC, GAMMA, (NX, NY, NZ), (DX, DY, DZ), HighFreqComp=0,
                                       double_xyz=(False, True, True), n_cpu=1)
    theirs = np.stack([np.asarray(theirs_tensor.generate(seed=s).uvw, dtype=np.float32) for s in SEEDS])
    del theirs_tensor
    box = BoxConfig(nx=NX, ny=NY, nz=NZ, ny_domain=2 * NY, nz_domain=2 * NZ, dx=DX, dy=DY, dz=DZ,
                    high_frequency_compensation=False)
    tensor = MannTensor(box, L_IEC)
    ours = np.stack([tensor.generate_raw(s) for s in SEEDS])
    return ours, theirs


K1_BANDS = [(0.002, 0.008), (0.008, 0.03), (0.03, 0.1), (0.1, 0.3), (0.3, 0.65)]  # rad/m


def _band_spectra(boxes):
    """Band variances [(m/s)^2] of u, v, w and the u-w co-spectrum per k1 band, mean over the
    seeds and all window nodes: (4, bands) per seed -> (n_seeds, 4, bands)."""
    k1 = 2 * np.pi * np.fft.rfftfreq(NX, DX)
    out = np.empty((boxes.shape[0], 4, len(K1_BANDS)))
    for s, b in enumerate(boxes):
        spec = np.fft.rfft(b.astype(np.float64), axis=1) / NX  # (3, nk, ny, nz)
        power = [np.mean(np.abs(spec[c]) ** 2, axis=(1, 2)) for c in range(3)]
        power.append(np.mean((spec[0] * np.conj(spec[2])).real, axis=(1, 2)))
        for i, (lo, hi) in enumerate(K1_BANDS):
            sel = (k1 >= lo) & (k1 < hi)
            out[s, :, i] = [2 * p[sel].sum() for p in power]
    return out


@pytest.mark.slow
def test_one_point_spectra_of_u_v_w_and_uw_match_hipersim(box_pairs):
    """Band variances of u, v, w and the u-w co-spectrum (negative: the shear's Reynolds stress)
    in five k1 bands up to 0.65 rad/m: seed means agree with hipersim's within three standard
    errors of their ratio (estimated from the spread of the 4 + 4 seeds; at least 3 %, at most
    25 %: the lowest band holds 9 k1 modes and its v is ~9 % noisy), and the co-spectrum has
    hipersim's sign. (With 8 + 8 other seeds the worst band differs by 5 %: v, lowest band.)"""
    ours, theirs = (_band_spectra(b) for b in box_pairs)
    n = len(SEEDS)
    a, b = ours.mean(0), theirs.mean(0)
    rel = a / b - 1.0
    se = np.sqrt((ours.std(0, ddof=1) / a) ** 2 + (theirs.std(0, ddof=1) / b) ** 2) / np.sqrt(n)
    tol = np.clip(3.0 * se, 0.03, 0.25)
    print("u v w uw band ratios - 1:\n", np.round(rel, 3), "\ntolerances:\n", np.round(tol, 3))
    assert np.all(np.abs(rel) < tol)
    assert np.all(np.sign(a[3]) == np.sign(b[3])) and np.all(a[3] < 0)


def _pooled_coherence(boxes, axis, steps, k_lo=0.003, k_hi=0.03):
    """u coherence between window nodes ``steps`` apart along ``axis`` (2 y, 3 z of (s, x, y, z)),
    pooled over k1 in [k_lo, k_hi] rad/m, all node pairs and seeds."""
    k1 = 2 * np.pi * np.fft.rfftfreq(NX, DX)
    sel = (k1 >= k_lo) & (k1 <= k_hi)
    spec = np.fft.rfft(boxes[:, 0].astype(np.float64), axis=1)[:, sel]  # (s, nk, ny, nz)
    n = spec.shape[axis]
    a = np.take(spec, np.arange(0, n - steps), axis=axis)
    b = np.take(spec, np.arange(steps, n), axis=axis)
    return abs((a * np.conj(b)).sum()) ** 2 / ((np.abs(a) ** 2).sum() * (np.abs(b) ** 2).sum())


@pytest.mark.slow
@pytest.mark.parametrize("axis, name", [(2, "lateral"), (3, "vertical")])
def test_u_coherence_from_10_to_180_m_matches_hipersim(box_pairs, axis, name):
    """u coherence pooled over k1 0.003-0.03 rad/m (0.006-0.06 Hz at 12 m/s), all node pairs and
    4 seeds, at separations 12, 30, 60, 120 and 180 m: within 0.05 of hipersim's at every
    separation (both fall from ~0.8 at 12 m to ~0 at 180 m)."""
    ours, theirs = box_pairs
    seps = (2, 5, 10, 20, 30)
    a = np.array([_pooled_coherence(ours, axis, s) for s in seps])
    b = np.array([_pooled_coherence(theirs, axis, s) for s in seps])
    print(f"{name} coherence at {[6 * s for s in seps]} m: ours {np.round(a, 3)}, hipersim {np.round(b, 3)}")
    assert np.all(np.abs(a - b) < 0.05)
    assert a[0] > 0.5 and a[-1] < 0.1  # the test spans the coherent and the incoherent range
