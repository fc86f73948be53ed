"""The inflow at rotor scale on the reference geometry (4096 x 33 x 33 kept of a 4096 x 64 x 64
domain, 6 m lateral spacing, dx = U T / nx) against Mann theory by quadrature and against a box
on a domain four times as wide and tall: no periodic image across the rotor, the model spectrum
at the hub up to 1 Hz, an own field per case."""

import math

import numpy as np
import pytest
from wind_helpers import GAMMA, L_IEC, REF_SPEED, f11_quadrature

from tlac_core.config import BoxConfig, Case, SimulationConfig, SiteConfig
from tlac_core.wind.field import WindField
from tlac_core.wind.mann import MannTensor, sheared_amplitude
from tlac_core.wind.rotor_average import rotor_average

SEP = 178.0  # m, about the rotor diameter


def _field(raw, box):
    """A WindField over raw boxes, sigma_u = 1, no mean shear (turbulence only in u - U)."""
    n = raw.shape[0]
    return WindField(raw, box, np.arange(n), np.full(n, REF_SPEED), np.ones(n), np.zeros(n), 119.0, 0.0)


def _series(field, times, y, z):
    """u - U at the rotor-frame point (0, y, z) [m] at ``times`` [s]: (n_cases, n_times)."""
    n = field.n_cases
    shape = (n, times.size)
    # Taylor: the point at time t sees what the point U t upwind sees at t = 0
    x = np.broadcast_to(-REF_SPEED * times, shape).copy()
    u, _, _ = field.sample(0.0, x, np.full(shape, float(y)), np.full(shape, float(z)))
    return u - REF_SPEED


def _panels(edges, order=4):
    x, w = np.polynomial.legendre.leggauss(order)
    half = (edges[1:] - edges[:-1]) / 2
    nodes = ((edges[1:] + edges[:-1]) / 2)[:, None] + half[:, None] * x
    return nodes.ravel(), (half[:, None] * w).ravel()


def _cross_spectrum_theory(k1, sep_y, sep_z):
    """chi(k1) = int int Phi_11(k1, k2, k3) exp(i (k2 sep_y + k3 sep_z)) dk2 dk3 [m^3/s^2]: the
    separated axis on short panels (<= 0.008 rad/m, oscillation period 2 pi/178 = 0.035 rad/m)
    up to 1.2 rad/m, the other on geometric panels to 300 rad/m."""
    fine = np.concatenate([[0.0], np.geomspace(1e-5, 0.04, 24)[:-1], np.arange(0.04, 1.2001, 0.008)])
    coarse = np.concatenate([[0.0], np.geomspace(1e-5, 300.0, 40)])
    nf, wf = _panels(fine)
    nc, wc = _panels(coarse)
    nf, wf, nc, wc = (np.concatenate([-a, a]) if i % 2 == 0 else np.concatenate([a, a])
                      for i, a in enumerate((nf, wf, nc, wc)))
    if sep_y:
        k2, w2, k3, w3 = nf, wf, nc, wc
    else:
        k2, w2, k3, w3 = nc, wc, nf, wf
    c = sheared_amplitude(k1, k2[:, None], k3[None, :], L_IEC, GAMMA)
    phi11 = (c[..., 0, :] ** 2).sum(-1)
    phase = np.exp(1j * (k2[:, None] * sep_y + k3[None, :] * sep_z))
    return w2 @ (phi11 * phase) @ w3


@pytest.mark.parametrize("sep_y, sep_z", [(SEP, 0.0), (0.0, SEP)], ids=["lateral", "vertical"])
def test_u_coherence_across_the_rotor_is_low_and_follows_theory(reference_raw_boxes, sep_y, sep_z):
    """Magnitude-squared coherence of u between points 178 m apart (y = +-89 m or z = +-89 m),
    pooled over 0.005-0.05 Hz (31 bins of the 700 s record) and 3 seeds at 12 m/s: <= 0.25 (the
    periodic 192 m box gave 0.5-0.9) and within 0.1 of the Mann-theory coherence pooled over
    the same bins (|sum chi(178 m)|^2 / (sum chi(0))^2, chi by quadrature). Pooling 93 spectral
    estimates leaves a bias of ~0.01 and a seed noise of a few hundredths."""
    raw, box = reference_raw_boxes
    field = _field(raw, box)
    dt = 0.5
    times = np.arange(0.0, 700.0, dt)  # the box is exactly one 700 s period long
    a = _series(field, times, -sep_y / 2, -sep_z / 2)
    b = _series(field, times, sep_y / 2, sep_z / 2)
    fa, fb = np.fft.rfft(a, axis=1), np.fft.rfft(b, axis=1)
    f = np.fft.rfftfreq(times.size, dt)
    band = (f >= 0.005) & (f <= 0.05)
    sab = (fa[:, band] * np.conj(fb[:, band])).sum()
    coh = abs(sab) ** 2 / ((np.abs(fa[:, band]) ** 2).sum() * (np.abs(fb[:, band]) ** 2).sum())
    k1 = 2 * math.pi * f[band] / REF_SPEED
    nodes = np.geomspace(k1[0], k1[-1], 9)
    chi = np.array([_cross_spectrum_theory(k, sep_y, sep_z) for k in nodes])
    chi0 = np.array([f11_quadrature(k, L_IEC, GAMMA, 300.0, 300.0, 40) for k in nodes])
    interp = np.interp(np.log(k1), np.log(nodes), chi.real) + 1j * np.interp(np.log(k1), np.log(nodes), chi.imag)
    theory = abs(interp.sum()) ** 2 / np.interp(np.log(k1), np.log(nodes), chi0).sum() ** 2
    print(f"coherence at {SEP:g} m: box {coh:.3f}, theory {theory:.3f}")
    assert coh <= 0.25
    assert coh == pytest.approx(theory, abs=0.1)


def test_hub_u_spectrum_follows_the_model_to_1_hz(reference_raw_boxes):
    """u at the hub as the turbine samples it (WindField, every 0.05 s, trilinear in the box),
    3 seeds at 12 m/s: band variance within 15 % of the Mann model (F11 over the whole k2-k3
    plane, by quadrature) in bands from 0.01 to 1 Hz, and the log-log slope of the spectrum
    between 0.1 and 1 Hz within 0.2 of -5/3. Raw boxes (alpha eps^(2/3) = 1): absolute."""
    raw, box = reference_raw_boxes
    dt = SimulationConfig().dt
    times = np.arange(0.0, 700.0, dt)
    u = _series(_field(raw, box), times, 0.0, 0.0)
    p = np.abs(np.fft.rfft(u, axis=1) / times.size) ** 2
    p[:, 1:] *= 2.0  # one-sided (no Nyquist bin in the bands)
    p = p.mean(axis=0)
    f = np.fft.rfftfreq(times.size, dt)
    x, w = np.polynomial.legendre.leggauss(10)
    errors = []
    for lo, hi in [(0.01, 0.03), (0.03, 0.1), (0.1, 0.2), (0.2, 0.5), (0.5, 1.0)]:
        la, lb = math.log(2 * math.pi * lo / REF_SPEED), math.log(2 * math.pi * hi / REF_SPEED)
        lk = (la + lb) / 2 + (lb - la) / 2 * x
        model = 2 * sum(wi * (lb - la) / 2 * math.exp(li) * f11_quadrature(math.exp(li), L_IEC, GAMMA, 300.0, 300.0, 40)
                        for wi, li in zip(w, lk, strict=True))
        errors.append(p[(f >= lo) & (f < hi)].sum() / model - 1.0)
    edges = np.geomspace(0.1, 1.0, 11)
    centres = np.sqrt(edges[1:] * edges[:-1])
    psd = [p[(f >= a) & (f < b)].mean() for a, b in zip(edges[:-1], edges[1:], strict=True)]
    slope = np.polyfit(np.log(centres), np.log(psd), 1)[0]
    print("band errors", [f"{e:+.3f}" for e in errors], f"slope {slope:.3f}")
    assert np.all(np.abs(errors) < 0.15)
    assert slope == pytest.approx(-5.0 / 3.0, abs=0.2)


@pytest.mark.slow
def test_rotor_average_shear_std_matches_a_four_times_wider_domain():
    """std of the rotor-average delta_h and delta_v per unit sigma_u, 16 seeds of 3072 s at 12 m/s
    (seed noise of the ratio ~2.3 %):
    the 2x domain (396 m, the window kept) within 5 % of a 4x domain (1584 m). An 18 m grid
    (11 nodes across 180 m) keeps this at tens of seconds: the rotor-average shear lives at
    rotor scale. The periodic 1x domain (216 m, about the old box) must show a loss: the mean of its
    two std ratios to the 4x ones below 0.95 (measured 0.92), so the comparison can tell domains
    apart."""
    stds = {}
    for name, n_dom in (("1x", 12), ("2x", 22), ("4x", 88)):
        box = BoxConfig(nx=2048, ny=11, nz=11, ny_domain=n_dom, nz_domain=n_dom, dx=18.0, dy=18.0, dz=18.0)
        tensor = MannTensor(box, L_IEC)
        out = []
        for seed in range(16):
            unit = tensor.generate(seed)
            field = _field(unit[None], box)
            shear = rotor_average(field, np.arange(0.0, box.length_x / REF_SPEED, 1.0), 89.0)
            out.append((shear.delta_h.std(), shear.delta_v.std()))
        stds[name] = np.mean(out, axis=0)
        del tensor
    ratio = stds["2x"] / stds["4x"]
    print(f"delta_h, delta_v std per unit sigma_u: 1x {stds['1x']}, 2x {stds['2x']}, 4x {stds['4x']}, "
          f"ratio 2x/4x {ratio}, 1x/4x {stds['1x'] / stds['4x']}")
    assert np.all(np.abs(ratio - 1.0) <= 0.05)
    assert np.mean(stds["1x"] / stds["4x"]) < 0.95


@pytest.mark.slow
def test_ntm_and_etm_of_one_seed_are_independent_and_a_case_repeats_bit_for_bit(tmp_path):
    """for_cases on the reference geometry: NTM and ETM of seed 1 at 12 m/s get boxes whose hub u
    correlate below 0.3 (the old one-box-per-seed design gave 1.0); the same case built again in a
    fresh cache is bit-identical."""
    cases = [Case(model="NTM", wind_speed=REF_SPEED, seed=1), Case(model="ETM", wind_speed=REF_SPEED, seed=1)]
    field = WindField.for_cases(cases, BoxConfig(), SiteConfig(), 119.0, tmp_path / "a", 178.3)
    hub = field.unit_component(0, 0)[:, 16, 16], field.unit_component(1, 0)[:, 16, 16]
    r = np.corrcoef(*hub)[0, 1]
    print(f"hub u correlation NTM/ETM seed 1: {r:.3f}")
    assert abs(r) < 0.3
    again = WindField.for_cases(cases[1:], BoxConfig(), SiteConfig(), 119.0, tmp_path / "b", 178.3)
    assert np.array_equal(again.unit_component(0, 0), field.unit_component(1, 0))
    assert all(np.array_equal(again.unit_component(0, k), field.unit_component(1, k)) for k in (1, 2))
