"""The actual rotor average (tlac_core.wind.rotor_average): exact recovery of imposed linear
fields, agreement with brute-force sampling, the sign of the shears, and the summary."""

import math

import numpy as np
import pytest
from wind_helpers import make_field_boxes

from tlac_core.config import BoxConfig
from tlac_core.schema import ConfigError
from tlac_core.wind import WindField, disk_mask, fit_linear_shear, rotor_average, summarize

BOX = BoxConfig(nx=64, ny=12, nz=12, dx=2.0, dy=4.0, dz=4.0)
R = 20.0


def grid():
    y = (np.arange(BOX.ny) - (BOX.ny - 1) / 2) * BOX.dy
    z = (np.arange(BOX.nz) - (BOX.nz - 1) / 2) * BOX.dz
    return y, z


def test_fit_linear_shear_is_exact_on_a_linear_field_batched():
    """u = a + b y + c z over any masked point set is fitted exactly, per element of a batch
    (4, 5) of coefficients; points outside the mask do not matter."""
    rng = np.random.default_rng(0)
    y, z = grid()
    mask = disk_mask(y, z, R)
    a, b, c = rng.normal(10, 2, (4, 5)), rng.normal(0, 0.05, (4, 5)), rng.normal(0, 0.05, (4, 5))
    u = a[..., None, None] + b[..., None, None] * y[:, None] + c[..., None, None] * z[None, :]
    u = np.where(mask, u, 1e6)  # garbage outside the disk
    fit = fit_linear_shear(u, y[:, None], z[None, :], mask)
    assert np.allclose(fit.u_eff, a, rtol=1e-12) and np.allclose(fit.delta_h, b, atol=1e-12)
    assert np.allclose(fit.delta_v, c, atol=1e-12)
    assert np.allclose(fit.delta, np.hypot(b, c))


def test_rotor_average_recovers_an_imposed_linear_box():
    """A unit box u = g(x) + h(x) y + p(x) z (v = w = 0) under theta = 0, alpha = 0 gives
    U_eff = U + sigma g, delta_h = sigma h, delta_v = sigma p at box x = U t, linear in between
    and periodic (t = 12.7 s lies between the last plane and the first)."""
    y, z = grid()
    ix = np.arange(BOX.nx)
    g, h, p = np.sin(ix / 5.0), 0.01 * np.cos(ix / 7.0), 0.02 * np.sin(ix / 3.0 + 1)
    unit = np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32)
    unit[0, 0] = g[:, None, None] + h[:, None, None] * y[None, :, None] + p[:, None, None] * z[None, None, :]
    f = WindField(unit, BOX, np.array([0, 0]), [10.0, 5.0], [2.0, 0.5], [0.0, 0.0], 100.0, 0.0)
    times = np.array([0.0, 1.0, 2.5, 3.3, 12.7])
    fit = rotor_average(f, times, R)
    for c, (speed, sig) in enumerate([(10.0, 2.0), (5.0, 0.5)]):
        xb = speed * times / BOX.dx

        def interp(a, xb=xb):
            return np.interp(xb, ix, a.astype(np.float32).astype(float), period=BOX.nx)

        assert np.allclose(fit.u_eff[c], speed + sig * interp(g), atol=1e-5)
        assert np.allclose(fit.delta_h[c], sig * interp(h), atol=1e-6)
        assert np.allclose(fit.delta_v[c], sig * interp(p), atol=1e-6)


def test_rotor_average_equals_the_fit_of_sampled_nodes():
    """With turbulence, yaw (+-8 deg) and the 0.2 profile, rotor_average equals the least-squares
    fit of WindField.sample at the box nodes of the hub cross-section (wind frame x_w = 0)."""
    rng = np.random.default_rng(5)
    boxes = make_field_boxes(rng, 2, BOX)
    th = np.radians([0.0, 8.0, -8.0])
    f = WindField(boxes, BOX, np.array([0, 1, 1]), [10.0, 12.0, 8.0], [1.5, 2.0, 1.0], th, 100.0, 0.2)
    y, z = grid()
    yy, zz = np.meshgrid(y, z, indexing="ij")
    mask = disk_mask(y, z, R)
    times = np.linspace(0.0, 20.0, 9)
    fit = rotor_average(f, times, R)
    xs = -yy[None] * np.sin(th)[:, None, None]  # rotor-frame position of wind-frame node (0, y_w, z)
    ys = yy[None] * np.cos(th)[:, None, None]
    for k, t in enumerate(times):
        u, _, _ = f.sample(t, xs, ys, np.broadcast_to(zz, xs.shape))
        brute = fit_linear_shear(u, yy, zz, mask)
        for got, want in zip(fit, brute, strict=True):
            assert np.allclose(got[:, k], want, atol=2e-6)


def test_lateral_gradient_keeps_its_sign():
    """A unit box with u increasing towards +y (left seen from upwind) gives delta_h > 0 under
    theta = 0, and a profile gives delta_v > 0; U_eff of the 0.2 profile is just below U."""
    y, z = grid()
    unit = np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32)
    unit[0, 0] = 0.05 * y[None, :, None]
    f = WindField(unit, BOX, np.array([0]), [10.0], [1.0], [0.0], 100.0, 0.2)
    fit = rotor_average(f, np.array([0.0, 5.0]), R)
    assert np.allclose(fit.delta_h, 0.05, rtol=1e-6)
    assert np.all(fit.delta_v > 0)  # d/dz of 10 (1 + z/100)^0.2 ~ 0.02 1/s
    assert fit.delta_v[0, 0] == pytest.approx(10 * 0.2 / 100, rel=0.05)
    assert np.all((fit.u_eff > 9.9) & (fit.u_eff < 10.0))


def test_summary_statistics():
    """I_eff = std(U_eff)/mean(U_eff) and delta mean/std per case along time."""
    from tlac_core.wind import LinearShear

    u = np.array([[9.0, 11.0, 9.0, 11.0], [5.0, 5.0, 5.0, 5.0]])
    dh = np.array([[0.03, 0.0, 0.03, 0.0], [0.0, 0.0, 0.0, 0.0]])
    dv = np.array([[0.04, 0.0, 0.04, 0.0], [0.01, 0.01, 0.01, 0.01]])
    s = summarize(LinearShear(u, dh, dv))
    assert np.allclose(s.u_eff_mean, [10.0, 5.0]) and np.allclose(s.i_eff, [0.1, 0.0])
    assert np.allclose(s.delta_mean, [0.025, 0.01]) and np.allclose(s.delta_std, [0.025, 0.0])


def test_bad_radius_and_degenerate_mask():
    """A disk larger than the grid or a non-positive radius is refused; so is a fit on < 3 points."""
    f = WindField(np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32), BOX, np.array([0]), [10.0], [1.0],
                  [0.0], 100.0)
    for bad in (30.0, 0.0, math.nan):
        with pytest.raises(ConfigError, match="radius"):
            rotor_average(f, np.array([0.0]), bad)
    with pytest.raises(ConfigError, match="mask"):
        fit_linear_shear(np.ones(4), np.array([0.0, 1, 2, 3]), np.zeros(4))


def test_the_plane_fits_are_kept_beside_each_cached_box_and_read_back_bit_for_bit(tmp_path, monkeypatch):
    """A field of cached boxes knows their files; the rotor average keeps each box's plane fits
    beside its file, and a later field of the same cases reads them instead of fitting again,
    with the same numbers bit for bit. A damaged fits file is fitted again and replaced; boxes
    without a file (given as arrays) are fitted each time."""
    import sys

    from tlac_core.config import Case, SiteConfig

    ra_mod = sys.modules["tlac_core.wind.rotor_average"]  # (the package's name is the function's)

    box = BoxConfig(nx=128, ny=8, nz=8, ny_domain=16, nz_domain=16, dy=4.0, dz=4.0)
    cases = [Case(model=m, wind_speed=v, seed=3, direction=math.radians(d), duration=20.0, transient=5.0)
             for m, v, d in [("NTM", 10.0, 0), ("ETM", 12.0, 8)]]
    times = np.linspace(0.0, 20.0, 41)
    first = WindField.for_cases(cases, box, SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    assert all(p is not None and p.exists() for p in first.box_files)
    want = rotor_average(first, times, 10.0)
    kept = sorted(tmp_path.rglob("*.planes-*.npy"))
    assert len(kept) == 2

    def no_fitting(*a, **k):
        raise AssertionError("fitted again")

    monkeypatch.setattr(ra_mod, "_fit_planes", no_fitting)
    again = WindField.for_cases(cases, box, SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    for got, exp in zip(rotor_average(again, times, 10.0), want, strict=True):
        assert np.array_equal(got, exp)
    with pytest.raises(AssertionError, match="fitted again"):  # another radius: other fits
        rotor_average(again, times, 9.0)
    monkeypatch.undo()

    np.save(kept[0], np.zeros((2, box.nx - 1, 3)))  # a damaged file: another shape
    kept[1].write_bytes(b"not an array")
    third = WindField.for_cases(cases, box, SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    for got, exp in zip(rotor_average(third, times, 10.0), want, strict=True):
        assert np.array_equal(got, exp)
    assert all(np.load(k).shape == (2, box.nx, 3) for k in kept)
    units = np.stack([np.stack([first.unit_component(b, c) for c in range(3)]) for b in range(2)])
    arrays = WindField(units, first.box, first.box_index, first.wind_speed, first.sigma_u, first.direction, 119.0,
                       0.2, dx=first.dx, deterministic=first.deterministic)
    assert arrays.box_files == [None, None]
    for got, exp in zip(rotor_average(arrays, times, 10.0), want, strict=True):
        assert np.array_equal(got, exp)
