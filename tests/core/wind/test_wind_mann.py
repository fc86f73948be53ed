"""The Mann tensor and FFT box generator (tlac_core.wind.mann) against independent results:
the isotropic von Karman tensor, the rapid-distortion ODE integrated numerically, the closed-form
isotropic 1-D spectrum, and the 1-D u spectrum of the sheared tensor by quadrature."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from wind_helpers import L_IEC, STAT_BOX, STAT_SEEDS, f11_quadrature

from tlac_core.config import BoxConfig
from tlac_core.wind import mann
from tlac_core.wind.mann import MannTensor, component_std, eddy_lifetime, sheared_amplitude, spectral_tensor

GAMMA = 3.9


def iso_amplitude(k, length_scale):
    """Isotropic von Karman square root: sqrt(E/(4 pi))/k^2 [k x] (alpha eps^(2/3) = 1)."""
    k1, k2, k3 = k
    kk = math.sqrt(k1 * k1 + k2 * k2 + k3 * k3)
    e = length_scale ** (5 / 3) * (kk * length_scale) ** 4 / (1 + (kk * length_scale) ** 2) ** (17 / 6)
    return math.sqrt(e / (4 * math.pi)) / kk**2 * np.array([[0, k3, -k2], [-k3, 0, k1], [k2, -k1, 0]])


def rdt_amplitude(k, length_scale, gamma):
    """C(k) by integrating the uniform-shear rapid-distortion equations (Mann 1994 sec. 3) from
    the undistorted k0 = (k1, k2, k3 + beta k1) over beta with scipy: no closed-form zeta."""
    k1, k2, k3 = k
    beta = float(eddy_lifetime(math.sqrt(k1 * k1 + k2 * k2 + k3 * k3), length_scale, gamma, exact=True))
    k30 = k3 + beta * k1

    def rhs(b, y):
        a = np.reshape(y, (3, 3))  # d(velocity)/d(initial velocity), columns = initial components
        kb = np.array([k1, k2, k30 - b * k1])
        ksq = kb @ kb
        # du1 = (-1 + 2 k1^2/k^2) u3, du2 = 2 k1 k2/k^2 u3, du3 = 2 k1 k3/k^2 u3 (per unit beta)
        g = np.array([-1 + 2 * k1 * k1 / ksq, 2 * k1 * k2 / ksq, 2 * k1 * kb[2] / ksq])
        return (g[:, None] * a[2][None, :]).ravel()

    sol = solve_ivp(rhs, (0.0, beta), np.eye(3).ravel(), rtol=1e-10, atol=1e-12)
    return np.reshape(sol.y[:, -1], (3, 3)) @ iso_amplitude((k1, k2, k30), length_scale)


def test_isotropic_limit_is_von_karman():
    """Gamma = 0: Phi = E(k)/(4 pi k^4) (k^2 delta_ij - k_i k_j) exactly."""
    rng = np.random.default_rng(3)
    k = rng.normal(size=(50, 3)) * 0.1
    phi = spectral_tensor(k[:, 0], k[:, 1], k[:, 2], L_IEC, 0.0)
    for kv, p in zip(k, phi, strict=True):
        c = iso_amplitude(kv, L_IEC)
        assert np.allclose(p, c @ c.T, rtol=1e-10, atol=0)
        kk = kv @ kv
        e = mann.von_karman_energy(math.sqrt(kk), L_IEC)
        assert np.allclose(p, e / (4 * math.pi * kk**2) * (kk * np.eye(3) - np.outer(kv, kv)), rtol=1e-10)


@pytest.mark.parametrize(
    "k",
    [
        (0.02, 0.01, -0.03),
        (-0.05, 0.08, 0.02),
        (0.3, -0.2, 0.1),
        (0.015, 0.001, -0.012),  # large beta: the printed arctan denominator is negative here
        (0.004, -0.002, -0.003),
        (0.0, 0.02, 0.01),  # k1 = 0: zeta_1 = -beta, zeta_2 = 0
    ],
)
def test_sheared_amplitude_matches_the_rapid_distortion_ode(k):
    """The closed-form zeta_1, zeta_2 (with the arctan on the right branch) equal the numerically
    integrated distortion, including a wave vector where k0^2 - beta k1 k30 < 0."""
    k1, k2, k3 = k
    expect = rdt_amplitude(k, L_IEC, GAMMA)
    got = sheared_amplitude(k1, k2, k3, L_IEC, GAMMA)
    assert np.allclose(got, expect, rtol=1e-5, atol=1e-6 * np.abs(expect).max())


def test_lifetime_table_matches_hyp2f1():
    """The tabulated eddy lifetime equals the hypergeometric formula to 1e-6 over 16 decades."""
    k = np.geomspace(1e-9, 1e7, 2000)
    assert np.allclose(eddy_lifetime(k, L_IEC, GAMMA), eddy_lifetime(k, L_IEC, GAMMA, exact=True), rtol=1e-6)


def test_unit_boxes_have_exact_sigma_u_and_mann_ratios(stat_tensor):
    """After rescaling, the realised sigma_u over the whole box is 1 to 1e-6 for every seed; v and
    w share the factor, so the 4-seed mean ratios are the Mann ones: sigma_v/sigma_u = 0.7 +- 0.07,
    sigma_w/sigma_u = 0.5 +- 0.07. Shape (3, nx, ny, nz), float32; the window of a larger domain
    has a small mean (the domain's is zero)."""
    ratios = []
    for seed in STAT_SEEDS[:4]:
        b = stat_tensor.generate(seed)
        assert b.dtype == np.float32 and b.shape == (3, STAT_BOX.nx, STAT_BOX.ny, STAT_BOX.nz)
        su = float(np.std(b[0], dtype=np.float64))
        assert su == pytest.approx(1.0, rel=1e-6)
        assert abs(float(np.mean(b, dtype=np.float64))) < 0.1
        ratios.append([np.std(b[1], dtype=np.float64) / su, np.std(b[2], dtype=np.float64) / su])
    rv, rw = np.mean(ratios, axis=0)
    print(f"sigma_v/sigma_u {rv:.3f}, sigma_w/sigma_u {rw:.3f}")
    assert rv == pytest.approx(0.7, abs=0.07)
    assert rw == pytest.approx(0.5, abs=0.07)


def test_low_wavenumber_correction_matters():
    """Without the Mann (1998) cell averaging the lowest-k1 lattice points put a huge w variance
    in the box (sigma_w/sigma_u > 0.62 on the 384 m domain, 1.1 on the old 192 m one); with it,
    about 0.5. Same seed, same geometry."""
    box = BoxConfig(nx=1024, dx=9.6)  # same 9830 m length; only k1 < 0.33 rad/m matter here
    with_fix = MannTensor(box, L_IEC).generate_raw(5)
    without = MannTensor(box, L_IEC, low_k_correction=False).generate_raw(5)
    r_with = component_std(with_fix[2]) / component_std(with_fix[0])
    r_without = component_std(without[2]) / component_std(without[0])
    print(f"sigma_w/sigma_u with {r_with:.2f}, without {r_without:.2f}")
    assert r_without > 0.62
    assert r_with == pytest.approx(0.5, abs=0.07)


def _f11_within_grid(k1, box, length_scale, gamma):
    """F11(k1) = integral of Phi_11 over |k2| < pi/dy, |k3| < pi/dz [m^3/s^2] by Gauss-Legendre on
    geometric panels (Phi_11 peaks near k2 = k3 = 0 on the scale 1/L)."""

    def panels(hi):
        edges = np.concatenate([[0.0], np.geomspace(1e-5, hi, 28)])
        x, w = np.polynomial.legendre.leggauss(4)
        half = (edges[1:] - edges[:-1]) / 2
        nodes = ((edges[1:] + edges[:-1]) / 2)[:, None] + half[:, None] * x
        n, w = nodes.ravel(), (half[:, None] * w).ravel()
        return np.concatenate([-n, n]), np.concatenate([w, w])

    k2, w2 = panels(math.pi / box.dy)
    k3, w3 = panels(math.pi / box.dz)
    c = sheared_amplitude(k1, k2[:, None], k3[None, :], length_scale, gamma)
    return w2 @ (c[..., 0, :] ** 2).sum(-1) @ w3


def _band_variance(f_lo, f_hi, speed, box, length_scale, gamma, *, whole_plane=False):
    """Two-sided integral of F11 over the band [f_lo, f_hi] Hz at mean speed ``speed`` (k = 2 pi f/U),
    F11 within the grid's lateral Nyquist limits or (``whole_plane``) over all k2, k3."""
    x, w = np.polynomial.legendre.leggauss(12)
    la, lb = math.log(2 * math.pi * f_lo / speed), math.log(2 * math.pi * f_hi / speed)
    lk = (la + lb) / 2 + (lb - la) / 2 * x
    if whole_plane:
        f11 = [f11_quadrature(math.exp(li), length_scale, gamma, 300.0, 300.0, 40) for li in lk]
    else:
        f11 = [_f11_within_grid(math.exp(li), box, length_scale, gamma) for li in lk]
    return 2 * sum(wi * (lb - la) / 2 * math.exp(li) * fi for wi, li, fi in zip(w, lk, f11, strict=True))


def test_quadrature_reproduces_the_isotropic_one_dimensional_spectrum():
    """The F11 quadrature itself, on a huge k2-k3 domain with Gamma = 0, gives the closed form
    F1(k1) = 9/55 L^(5/3) / (1 + (k1 L)^2)^(5/6) to 1 %."""
    wide = BoxConfig(dy=0.5, dz=0.5)  # |k| < 6.3 rad/m = 200/L
    for k1 in (0.003, 0.03, 0.3):
        exact = 9 / 55 * L_IEC ** (5 / 3) / (1 + (k1 * L_IEC) ** 2) ** (5 / 6)
        assert _f11_within_grid(k1, wide, L_IEC, 0.0) == pytest.approx(exact, rel=0.01)


def test_point_u_spectrum_follows_the_mann_model_with_compensation(raw_boxes):
    """u band variance at the grid nodes around the hub (central 16 x 16, mean of 8 seeds, U =
    12 m/s) within 15 % of the analytic Mann F11 over the whole (k2, k3) plane (the compensation
    puts back what the 6 m grid cannot hold: without it the 0.5-1 Hz band is ~45 % low), in five
    bands between 0.02 and 1 Hz. Raw boxes (alpha eps^(2/3) = 1): absolute, not shape."""
    speed = 12.0
    bands = [(0.02, 0.05), (0.05, 0.1), (0.1, 0.2), (0.2, 0.5), (0.5, 1.0)]
    u = raw_boxes[:, 0, :, 8:24, 8:24].astype(np.float64)
    p = np.abs(np.fft.rfft(u, axis=1) / STAT_BOX.nx) ** 2  # periodic box: no window needed
    p[:, 1:-1] *= 2.0  # one-sided
    p = p.mean(axis=(0, 2, 3))
    f = np.fft.rfftfreq(STAT_BOX.nx, STAT_BOX.dx / speed)
    errors = []
    for lo, hi in bands:
        box_var = p[(f >= lo) & (f < hi)].sum()
        errors.append(box_var / _band_variance(lo, hi, speed, STAT_BOX, L_IEC, GAMMA, whole_plane=True) - 1)
    print("band errors", [f"{e:+.3f}" for e in errors])
    assert np.all(np.abs(errors) < 0.15)


def test_same_seed_same_box_different_seed_different_box():
    """Determinism: a seed gives identical numbers (also with one noise thread instead of two, and
    from a Generator seeded alike); entropy words equal their SeedSequence; another seed gives a
    different box."""
    box = BoxConfig(nx=512, ny=8, nz=8, ny_domain=16, nz_domain=16, dx=4.0, dy=8.0, dz=8.0)
    tensor = MannTensor(box, L_IEC)
    a = tensor.generate(7)
    assert np.array_equal(a, tensor.generate(7))
    g1, g2 = np.random.default_rng(7), np.random.default_rng(7)
    from_g = MannTensor(box, L_IEC).generate(g1)
    assert np.array_equal(from_g, tensor.generate(g2)) and not np.array_equal(from_g, tensor.generate(g1))
    old = mann._NOISE_THREADS
    try:
        mann._NOISE_THREADS = 1
        assert np.array_equal(a, MannTensor(box, L_IEC).generate(7))
    finally:
        mann._NOISE_THREADS = old
    assert np.array_equal(tensor.generate((5, 6)), tensor.generate(np.random.SeedSequence([5, 6])))
    b = tensor.generate(8)
    assert not np.allclose(a, b)
    assert abs(np.corrcoef(a[0].ravel(), b[0].ravel())[0, 1]) < 0.2


def test_length_scale_default_and_bad_seed():
    """L defaults to 0.8 Lambda_1 of the hub height; BoxConfig's own L wins; bad seeds are refused."""
    assert mann.length_scale_for(BoxConfig(), 119.0) == pytest.approx(33.6)
    assert mann.length_scale_for(BoxConfig(), 50.0) == pytest.approx(28.0)
    assert mann.length_scale_for(BoxConfig(length_scale=29.4), 119.0) == 29.4
    from tlac_core.schema import ConfigError

    box = BoxConfig(nx=16, ny=4, nz=4, ny_domain=4, nz_domain=4, dx=1.0)
    for bad in (1.5, -1, "3", True, (), (1, -2), [2**32]):
        with pytest.raises(ConfigError, match="seed"):
            MannTensor(box, L_IEC).generate(bad)
