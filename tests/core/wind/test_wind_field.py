"""WindField (tlac_core.wind.field): node values, Taylor advection, periodic wrap, lateral
clamping, the mean profile and the wind direction with the DESIGN.md sign conventions."""

import gc
import math
import mmap
import pickle

import numpy as np
import pytest
from wind_helpers import make_field_boxes

from tlac_core.config import BoxConfig, Case, SiteConfig
from tlac_core.schema import ConfigError
from tlac_core.wind import WindField, iec

BOX = BoxConfig(nx=64, ny=8, nz=10, dx=2.0, dy=5.0, dz=4.0)
ZH = 100.0


def field(boxes, theta=(0.0,), alpha=0.0, speed=None, sigma=None, index=None):
    n = len(theta)
    index = np.zeros(n, int) if index is None else np.asarray(index)
    speed = np.full(n, 10.0) if speed is None else speed
    sigma = np.full(n, 1.5) if sigma is None else sigma
    return WindField(boxes, BOX, index, speed, sigma, np.asarray(theta), ZH, alpha)


def node_grid():
    y = (np.arange(BOX.ny) - (BOX.ny - 1) / 2) * BOX.dy
    z = (np.arange(BOX.nz) - (BOX.nz - 1) / 2) * BOX.dz
    return np.meshgrid(y, z, indexing="ij")


def test_sampling_at_grid_nodes_returns_node_values():
    """At t = i dx/U the hub plane is box plane i; at the lateral nodes the sample is
    U (1 + z/z_hub)^alpha + sigma box exactly, for u, v, w, in a batch of 3 cases on 2 boxes."""
    rng = np.random.default_rng(0)
    boxes = make_field_boxes(rng, 2, BOX)
    f = field(boxes, theta=(0.0, 0.0, 0.0), alpha=0.2, speed=np.array([10.0, 12.0, 8.0]),
              sigma=np.array([1.5, 2.0, 1.0]), index=[0, 1, 1])
    yy, zz = node_grid()
    planes = np.array([7, 20, 63])
    t = planes * BOX.dx / f.wind_speed
    pts = np.broadcast_to(yy, (3,) + yy.shape)
    u, v, w = f.sample(t, np.zeros_like(pts), pts, np.broadcast_to(zz, pts.shape))
    for c in range(3):
        b, i = f.box_index[c], planes[c]
        prof = f.wind_speed[c] * (1 + zz / ZH) ** 0.2
        assert np.allclose(u[c], prof + f.sigma_u[c] * boxes[b, 0, i], rtol=0, atol=2e-6)
        assert np.allclose(v[c], f.sigma_u[c] * boxes[b, 1, i], rtol=0, atol=2e-6)
        assert np.allclose(w[c], f.sigma_u[c] * boxes[b, 2, i], rtol=0, atol=2e-6)


def test_trilinear_between_nodes_and_shapes():
    """Midway between nodes in x, y, z the sample is the mean of the 8 corners; any trailing
    point shape (n, 3, 16) is kept and t may be a scalar or one time per case."""
    rng = np.random.default_rng(1)
    boxes = make_field_boxes(rng, 1, BOX)
    f = field(boxes, theta=(0.0, 0.0))
    yy, zz = node_grid()
    t = 10.5 * BOX.dx / 10.0
    y, z = (yy[2, 0] + yy[3, 0]) / 2, (zz[0, 4] + zz[0, 5]) / 2
    u, _, _ = f.sample(t, np.zeros((2, 1)), np.full((2, 1), y), np.full((2, 1), z))
    corners = boxes[0, 0, 10:12, 2:4, 4:6]
    assert u[0, 0] == pytest.approx(10.0 + 1.5 * corners.mean(), abs=1e-5)
    pts = rng.normal(size=(3, 2, 3, 16)) * 10
    out = f.sample(np.array([3.0, 3.0]), *pts)
    assert all(a.shape == (2, 3, 16) for a in out)
    assert np.array_equal(out[0], f.sample(3.0, *pts)[0])


def test_trilinear_anywhere_in_a_cell_agrees_with_scipys_interpolator():
    """At random points inside the box (no wrap, no clamp), 3 cases on 2 boxes, each component is
    scipy's trilinear RegularGridInterpolator of the case's box at its fractional grid position,
    times sigma (plus U along the wind): every corner's weight is checked, not only the midpoint's."""
    from scipy.interpolate import RegularGridInterpolator

    rng = np.random.default_rng(7)
    boxes = make_field_boxes(rng, 2, BOX)
    f = field(boxes, theta=(0.0, 0.0, 0.0), speed=np.array([10.0, 12.0, 8.0]), sigma=np.array([1.5, 2.0, 1.0]),
              index=[0, 1, 1])
    t = np.array([3.1, 5.7, 2.2])
    n_p = 40
    x = rng.uniform(-8.0, 8.0, (3, n_p))
    y = rng.uniform(-0.49, 0.49, (3, n_p)) * (BOX.ny - 1) * BOX.dy
    z = rng.uniform(-0.49, 0.49, (3, n_p)) * (BOX.nz - 1) * BOX.dz
    out = f.sample(t, x, y, z)
    grid = (np.arange(BOX.nx), np.arange(BOX.ny), np.arange(BOX.nz))
    for c in range(3):
        at = np.stack([f.wind_speed[c] * t[c] / BOX.dx - x[c] / BOX.dx, y[c] / BOX.dy + (BOX.ny - 1) / 2,
                       z[c] / BOX.dz + (BOX.nz - 1) / 2], axis=1)
        for k in range(3):
            ref = f.sigma_u[c] * RegularGridInterpolator(grid, boxes[f.box_index[c], k].astype(float))(at)
            np.testing.assert_allclose(out[k][c], ref + (f.wind_speed[c] if k == 0 else 0.0), rtol=0, atol=1e-9)


def test_taylor_advection_and_periodic_wrap():
    """A point d upwind sees at t what the hub sees at t + d/U (box x = U t - x_w), and the field
    repeats after the box length nx dx / U (periodic in x), also for points behind the rotor."""
    rng = np.random.default_rng(2)
    f = field(make_field_boxes(rng, 1, BOX))
    y, z = np.array([[3.0, -7.0]]), np.array([[1.0, 5.0]])
    d = 13.0
    a = f.sample(4.0, np.full((1, 2), -d), y, z)
    b = f.sample(4.0 + d / 10.0, np.zeros((1, 2)), y, z)
    assert np.allclose(a, b, atol=1e-6)
    period = BOX.nx * BOX.dx / 10.0
    c = f.sample(0.0, np.full((1, 2), 2.5), y, z)  # downwind of the rotor at t = 0: box x < 0
    e = f.sample(period, np.full((1, 2), 2.5), y, z)
    assert np.allclose(c, e, atol=1e-6)


def test_points_across_the_boxs_ends_interpolate_between_the_wrapped_planes():
    """With the hub plane near either end of the box, points a few planes up- and downwind read
    the planes their box x wraps to (box x = U t - x_w, periodic), in the box's x-interpolation."""
    rng = np.random.default_rng(5)
    boxes = make_field_boxes(rng, 1, BOX)
    f = field(boxes, sigma=np.array([1.0]))
    y_n, z_n = 2 * BOX.dy - (BOX.ny - 1) / 2 * BOX.dy, 3 * BOX.dz - (BOX.nz - 1) / 2 * BOX.dz  # nodes 2, 3
    x_w = np.arange(-3.0, 3.25, 0.25) * BOX.dx
    for hub_plane in (0.4, BOX.nx - 0.6, 3 * BOX.nx + 0.3):
        t = hub_plane * BOX.dx / 10.0
        u, _, _ = f.sample(t, x_w[None, :], np.full((1, x_w.size), y_n), np.full((1, x_w.size), z_n))
        fx = hub_plane - x_w / BOX.dx
        i = np.floor(fx).astype(int)
        w = fx - i
        line = boxes[0, 0, :, 2, 3]
        expected = 10.0 + (1 - w) * line[i % BOX.nx] + w * line[(i + 1) % BOX.nx]
        assert np.allclose(u[0], expected, rtol=0, atol=1e-5), hub_plane


def test_yawed_taylor_advection_is_along_the_wind():
    """Under yaw the field is frozen along the wind direction: the point a distance d upwind
    along (cos theta, sin theta) sees at t what the hub sees at t + d/U (how tlac wind builds
    its hub time series in one call)."""
    rng = np.random.default_rng(6)
    th = math.radians(8.0)
    f = field(make_field_boxes(rng, 1, BOX), theta=(th,), alpha=0.2)
    d = np.array([[0.0, 7.0, 19.0, 61.0]])
    a = f.sample(2.0, -d * math.cos(th), -d * math.sin(th), np.zeros_like(d))
    for j in range(d.shape[1]):
        b = f.sample(2.0 + d[0, j] / 10.0, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
        assert np.allclose([c[0, j] for c in a], [c[0, 0] for c in b], atol=1e-5)


def test_lateral_edges_are_clamped():
    """Beyond the grid in y or z the sample is the edge value (no extrapolation, no wrap)."""
    rng = np.random.default_rng(3)
    boxes = make_field_boxes(rng, 1, BOX)
    f = field(boxes)
    yy, zz = node_grid()
    t = 5 * BOX.dx / 10.0
    u, _, _ = f.sample(t, np.zeros((1, 2)), np.array([[yy[-1, 0] + 40.0, yy[0, 0] - 40.0]]),
                       np.array([[zz[0, -1] + 30.0, zz[0, 0] - 30.0]]))
    assert u[0, 0] == pytest.approx(10.0 + 1.5 * boxes[0, 0, 5, -1, -1], abs=1e-5)
    assert u[0, 1] == pytest.approx(10.0 + 1.5 * boxes[0, 0, 5, 0, 0], abs=1e-5)


def test_direction_sign_convention_uniform_wind():
    """theta > 0 turns the wind towards +y: for a uniform mean wind (zero turbulence) the
    rotor-frame velocity is U (cos theta, sin theta, 0), so v_r > 0 for theta > 0."""
    boxes = np.zeros((1, 3) + (BOX.nx, BOX.ny, BOX.nz), np.float32)
    th = math.radians(8.0)
    f = field(boxes, theta=(th, -th, 0.0))
    u, v, w = f.sample(1.0, np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 1)))
    assert np.allclose(u[:, 0], 10.0 * np.cos([th, -th, 0.0]))
    assert np.allclose(v[:, 0], [10.0 * math.sin(th), -10.0 * math.sin(th), 0.0])
    assert v[0, 0] > 0 and np.all(w == 0)


def test_direction_rotates_turbulence_and_points():
    """With theta the box is sampled in the wind frame (x_w = x cos + y sin, y_w = -x sin + y cos)
    and its (u, v) turned back: u_r = u_w cos - v_w sin, v_r = u_w sin + v_w cos."""
    rng = np.random.default_rng(4)
    boxes = make_field_boxes(rng, 1, BOX)
    th = math.radians(10.0)
    f = field(boxes, theta=(th,))
    f0 = field(boxes, theta=(0.0,))
    x, y, z = np.array([[1.3, -4.0]]), np.array([[6.0, -9.0]]), np.array([[2.0, -3.0]])
    xw, yw = x * math.cos(th) + y * math.sin(th), -x * math.sin(th) + y * math.cos(th)
    uw, vw, ww = f0.sample(7.0, xw, yw, z)  # theta = 0: wind frame = rotor frame
    u, v, w = f.sample(7.0, x, y, z)
    assert np.allclose(u, uw * math.cos(th) - vw * math.sin(th), atol=1e-5)
    assert np.allclose(v, uw * math.sin(th) + vw * math.cos(th), atol=1e-5)
    assert np.allclose(w, ww, atol=1e-6)


def test_mean_profile_is_larger_above_the_hub():
    """The normal wind profile: u(z) = U (1 + z/z_hub)^0.2, so larger above the hub."""
    boxes = np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32)
    f = field(boxes, alpha=0.2)
    u, _, _ = f.sample(0.0, np.zeros((1, 3)), np.zeros((1, 3)), np.array([[15.0, 0.0, -15.0]]))
    assert np.allclose(u[0], 10.0 * np.array([1.15, 1.0, 0.85]) ** 0.2)
    assert u[0, 0] > u[0, 1] > u[0, 2]


def test_the_profile_factor_is_pow_within_1e_13_from_its_table_and_exactly_outside_it():
    """The sampler's (1 + z/z_hub)^alpha comes from a Hermite table on 0.2 <= s < 2 (s = 1 +
    z/z_hub) for 0 < alpha <= 1, and from libm's pow otherwise; alpha 0 gives 1 exactly.
    Per-case exponents: each case reads its own exponent's table."""
    from tlac_core.wind.deterministic import ALPHA, N_TERMS
    from tlac_core.wind.field import PROFILE_HI, PROFILE_LO

    alphas = np.array([0.0, 0.05, 0.2, 0.5, 1.0, 0.2, 1.5])  # the last: pow everywhere
    n = alphas.size
    det = np.zeros((n, N_TERMS))
    det[:, ALPHA] = alphas
    boxes = np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32)
    f = WindField(boxes, BOX, np.zeros(n, int), np.full(n, 10.0), np.full(n, 1.5), np.zeros(n), ZH, 0.3,
                  deterministic=det)
    s = np.concatenate([np.linspace(0.0, 2.5, 20011), [PROFILE_LO, np.nextafter(PROFILE_LO, 0.0),
                                                        np.nextafter(PROFILE_HI, 0.0), PROFILE_HI]])
    z = np.broadcast_to((s - 1.0) * ZH, (n, s.size))
    u, _, _ = f.sample(0.0, np.zeros_like(z), np.zeros_like(z), z)
    s_pts = np.maximum(z[0] * (1.0 / ZH) + 1.0, 0.0)  # the kernel's s, rounded as it rounds it
    for c, a in enumerate(alphas):
        inside = (s_pts >= PROFILE_LO) & (s_pts < PROFILE_HI) & (0.0 < a <= 1.0)
        exact = np.array([10.0 * (math.pow(v, a) if a != 0.0 else 1.0) for v in s_pts])
        assert np.array_equal(u[c, ~inside], exact[~inside])
        assert np.all(np.abs(u[c, inside] - exact[inside]) <= 10.0 * 1e-13), a
    assert np.array_equal(u[0], np.full(s.size, 10.0))


class _StrictTable(np.ndarray):
    """A table that refuses any index outside it (numpy would wrap a negative one)."""

    def __getitem__(self, index):
        for k, n in zip(index, self.shape, strict=True):
            assert 0 <= k < n, f"index {index} outside the table {self.shape}"
        return np.ndarray.__getitem__(self, index)


def test_the_profile_pass_reads_only_inside_its_table_and_redoes_what_it_does_not_cover():
    """The table pass clamps its index into the table for any height, NaN and infinities
    included (run as Python on a table that refuses other indices), and the points the table
    does not cover come out of pow; the compiled pass gives the same numbers. In the sampler,
    non-finite heights give NaN (the deterministic terms' 0 * inf) and leave the other points
    as they are."""
    from tlac_core.wind.field import _profile_factors, profile_table

    table = profile_table(0.2).view(_StrictTable)
    z = np.array([np.inf, -np.inf, np.nan, -ZH, -2 * ZH, 0.0, 15.0, 0.99 * ZH, 1.5 * ZH, -0.81 * ZH])
    out_py, out_jit = np.empty_like(z), np.empty_like(z)
    with np.errstate(invalid="ignore"):  # the clamped look-up of z = inf (inf - inf), redone after it
        _profile_factors.__wrapped__(table, z, 1.0 / ZH, 0.2, out_py)
    _profile_factors(np.asarray(table), z, 1.0 / ZH, 0.2, out_jit)
    s = np.maximum(z / ZH + 1.0, 0.0)
    assert np.array_equal(out_py, out_jit, equal_nan=True)
    outside = ~((s >= 0.2) & (s < 2.0))
    assert np.array_equal(out_py[outside], s[outside] ** 0.2, equal_nan=True)
    assert np.allclose(out_py[~outside], s[~outside] ** 0.2, rtol=1e-13, atol=0.0)

    boxes = np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32)
    pts = np.array([[np.inf, -np.inf, np.nan, 0.0, 15.0] * 64])
    u, _, _ = field(boxes, alpha=0.2).sample(0.0, np.zeros_like(pts), np.zeros_like(pts), pts)
    assert np.all(np.isnan(u[0].reshape(64, 5)[:, :3]))
    assert np.array_equal(u[0, 3::5], np.full(64, 10.0)) and np.allclose(u[0, 4::5], 10.0 * 1.15**0.2, rtol=1e-13)


def test_bad_construction_input():
    """Per-case arrays of the wrong length or sign, and box indices out of range, are refused."""
    boxes = np.zeros((1, 3, BOX.nx, BOX.ny, BOX.nz), np.float32)
    with pytest.raises(ConfigError, match="wind_speed"):
        WindField(boxes, BOX, np.array([0]), [0.0], [1.0], [0.0], ZH)
    with pytest.raises(ConfigError, match="sigma_u"):
        WindField(boxes, BOX, np.array([0, 0]), [10.0, 10.0], [1.0], [0.0, 0.0], ZH)
    with pytest.raises(ConfigError, match="box_index"):
        WindField(boxes, BOX, np.array([1]), [10.0], [1.0], [0.0], ZH)
    with pytest.raises(ConfigError, match="hub_height"):
        WindField(boxes, BOX, np.array([0]), [10.0], [1.0], [0.0], -1.0)
    with pytest.raises(ConfigError, match="boxes"):
        WindField(boxes[:, :, :32], BOX, np.array([0]), [10.0], [1.0], [0.0], ZH)
    with pytest.raises(ConfigError, match="box_files"):
        WindField(boxes, BOX, np.array([0]), [10.0], [1.0], [0.0], ZH, box_files=[None, None])


def test_for_cases_scales_by_iec_sigma_and_gives_each_case_its_box(tmp_path, monkeypatch):
    """for_cases: sigma_1 per case from IEC, one box per case (NTM and ETM of seed 3 differ), one
    tensor per geometry (dx = U T / nx: 10 and 12 m/s, two tensors), the cases' directions and
    spacings; a rotor wider than the box, or a box too short with an explicit dx, is refused."""
    from tlac_core.wind import boxes as boxes_mod

    built = []
    real = boxes_mod.MannTensor

    def counting(*a, **k):
        built.append(a[0].dx)
        return real(*a, **k)

    monkeypatch.setattr(boxes_mod, "MannTensor", counting)
    box = BoxConfig(nx=128, ny=8, nz=8, ny_domain=16, nz_domain=16, dy=4.0, dz=4.0)
    cases = [Case(model=m, wind_speed=v, seed=s, direction=math.radians(d), duration=20.0, transient=5.0)
             for m, v, s, d in [("NTM", 10.0, 3, 0), ("ETM", 12.0, 3, 8), ("NTM", 12.0, 4, -8)]]
    f = WindField.for_cases(cases, box, SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    assert sorted(built) == [10.0 * 20 / 128, 12.0 * 20 / 128] and f.n_boxes == 3
    assert list(f.box_index) == [0, 1, 2]
    assert np.allclose(f.dx, [10.0 * 20 / 128, 12.0 * 20 / 128, 12.0 * 20 / 128])
    assert not np.allclose(f.unit_component(1, 0), f.unit_component(2, 0))
    assert np.allclose(f.sigma_u, [iec.case_sigma(c) for c in cases])
    assert np.allclose(f.direction, np.radians([0, 8, -8]))
    assert f.shear_exponent == 0.2
    again = WindField.for_cases(cases[::-1], box, SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    assert np.array_equal(again.unit_component(2, 0), f.unit_component(0, 0))  # read back: same box
    with pytest.raises(ConfigError, match="duration"):
        WindField.for_cases([Case(wind_speed=14.0, duration=20.0, transient=5.0)], box.replace(dx=2.0),
                            SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    with pytest.raises(ConfigError, match="ny"):
        WindField.for_cases(cases, box, SiteConfig(), 119.0, tmp_path, rotor_diameter=178.3)


def test_a_field_reads_the_cached_boxes_in_place(tmp_path):
    """for_cases keeps the cache files' memory maps: no copy of a batch's boxes into fresh memory
    (a GB per worker, the largest set-up cost before)."""
    box = BoxConfig(nx=64, ny=8, nz=8, ny_domain=16, nz_domain=16, dy=4.0, dz=4.0)
    cases = [Case(wind_speed=v, seed=1, duration=20.0, transient=5.0) for v in (10.0, 12.0)]
    f = WindField.for_cases(cases, box, SiteConfig(), 119.0, tmp_path, rotor_diameter=20.0)
    for b in range(f.n_boxes):
        a = f.unit_component(b, 0)
        while not isinstance(a, mmap.mmap):
            assert a is not None, f"box {b} is not a view of a memory map"
            a = a.base


def test_sampling_does_not_depend_on_the_callers_references_to_the_boxes():
    """The kernels read the boxes through their addresses: the field must keep them alive."""
    rng = np.random.default_rng(5)
    boxes = [rng.standard_normal((3, 16, 6, 6)).astype(np.float32) for _ in range(2)]
    box = BoxConfig(nx=16, ny=6, nz=6, ny_domain=12, nz_domain=12, dx=3.0, dy=3.0, dz=3.0)
    field = WindField(boxes, box, [1, 0], [10.0, 12.0], [1.0, 1.5], [0.0, 0.1], hub_height=119.0)
    y = np.linspace(-6.0, 6.0, 7)[None, :].repeat(2, 0)
    expected = field.sample(3.0, np.zeros_like(y), y, 0.5 * y)
    del boxes
    gc.collect()
    junk = [np.full((3, 16, 6, 6), 1e6, np.float32) for _ in range(8)]  # reuse any freed memory
    again = field.sample(3.0, np.zeros_like(y), y, 0.5 * y)
    assert junk and all(np.array_equal(a, b) for a, b in zip(expected, again, strict=True))
    copied = pickle.loads(pickle.dumps(field))  # new arrays, new addresses
    del field
    gc.collect()
    junk += [np.full((3, 16, 6, 6), 1e6, np.float32) for _ in range(8)]
    again = copied.sample(3.0, np.zeros_like(y), y, 0.5 * y)
    assert all(np.array_equal(a, b) for a, b in zip(expected, again, strict=True))
