"""The inflow of a batch of cases: unit turbulence boxes, scaled, advected and rotated.

Frames (DESIGN.md 3): the rotor frame has x downwind along the rotor axis, y to the left seen
from upwind, z up, origin at the hub centre. The wind frame is the rotor frame turned about z
by the wind direction theta [rad] (positive turns the wind towards +y), so the mean wind is
U(z) (cos theta, sin theta, 0) in rotor coordinates. A box's x axis is the wind frame's x
reversed in time (Taylor's frozen turbulence: box x = U t - x_w, so plane x_b reaches the hub
at t = x_b / U); its y/z node grids are centred on the hub.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tlac_core._hermite import hermite
from tlac_core._jit import deferred, njit
from tlac_core.config import BoxConfig, Case, SiteConfig
from tlac_core.schema import ConfigError
from tlac_core.wind import iec
from tlac_core.wind.boxes import case_boxes, component_view, node_major
from tlac_core.wind.deterministic import ALPHA, N_TERMS, deterministic_table

__all__ = ["WindField"]



def _hub_height(value) -> float:
    iec.turbulence_scale_parameter(value)  # validates: finite and > 0
    return float(value)


def _per_case(name: str, value, n: int, *, lo: float | None = None, lo_open: bool = False) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.shape != (n,):
        raise ConfigError(name, value, f"an array of shape ({n},) (one value per case)")
    bad = ~np.isfinite(a)
    if lo is not None:
        bad |= (a <= lo) if lo_open else (a < lo)
    if bad.any():
        what = "finite numbers" if lo is None else f"finite numbers {'>' if lo_open else '>='} {lo:g}"
        raise ConfigError(name, a[bad][0] if a[bad].size else value, what)
    return a


class WindField:
    """Inflow sampler for ``n`` cases sharing one box shape (nx, ny, nz, dy, dz).

    ``boxes``: the unit boxes, float32 (n_boxes, 3, nx, ny, nz) or a sequence of (3, nx, ny, nz)
    arrays (e.g. memory maps); ``box``: their BoxConfig; per case (shape (n,)): ``box_index``
    into ``boxes``, mean hub ``wind_speed`` U [m/s], turbulence scale ``sigma_u`` [m/s] (the unit
    box is multiplied by it), ``direction`` theta [rad]; ``hub_height`` [m] above ground and the
    power-law ``shear_exponent`` [-] of the mean profile; ``dx`` the x spacing of each case's box
    [m] (shape (n,); default ``box.dx`` for all). ``deterministic`` (optional, shape
    (n, N_TERMS), from :func:`tlac_core.wind.deterministic.deterministic_table`) adds per case a
    profile exponent (overriding ``shear_exponent``), linear shears and the IEC EOG/EWS events
    to the mean wind. ``box_files`` (optional, one per box, each a path or None) names the cache
    file a box was read from: derived data of the box may be cached beside it
    (:func:`tlac_core.wind.rotor_average.rotor_average` keeps its plane fits there).

    The boxes are not copied: the field keeps the arrays it is given (for cached boxes, the
    read-only memory maps of the cache files, so a batch's boxes are page-cache pages shared by
    every worker; a copy into fresh memory cost 0.5 CPU-s per GB on a quiet machine and up to
    10 s per GB of page faults on a VM that hands freed memory back to its host).
    :meth:`sample` is a compiled loop over the points (numba: the numpy version spent ~0.1 ms per
    call of the simulation hot loop in small-array overhead).
    """

    def __init__(self, boxes, box: BoxConfig, box_index, wind_speed, sigma_u, direction,
                 hub_height: float, shear_exponent: float = 0.2, dx=None, deterministic=None, box_files=None):
        self.box = box
        bi = np.asarray(box_index)
        n = bi.shape[0] if bi.ndim == 1 else -1
        if n < 1 or not np.issubdtype(bi.dtype, np.integer):
            raise ConfigError("box_index", box_index, "a 1-d integer array (one box index per case)")
        self.wind_speed = _per_case("wind_speed", wind_speed, n, lo=0.0, lo_open=True)
        self.sigma_u = _per_case("sigma_u", sigma_u, n, lo=0.0)
        self.direction = _per_case("direction", direction, n)
        self.hub_height = _hub_height(hub_height)
        if not (math.isfinite(shear_exponent) and 0.0 <= shear_exponent <= 1.0):
            raise ConfigError("shear_exponent", shear_exponent, "a number >= 0 and <= 1")
        self.shear_exponent = float(shear_exponent)
        if dx is None:
            if box.dx is None:
                raise ConfigError("dx", None, "per-case spacings, or a box with an explicit dx")
            dx = np.full(n, box.dx)
        self.dx = _per_case("dx", dx, n, lo=0.0, lo_open=True)
        # deterministic terms (issue 16): one table row per case, the exponent in column ALPHA
        if deterministic is None:
            deterministic = np.zeros((n, N_TERMS))
            deterministic[:, ALPHA] = self.shear_exponent
        det = np.ascontiguousarray(deterministic, dtype=float)
        if det.shape != (n, N_TERMS) or not np.all(np.isfinite(det)):
            raise ConfigError("deterministic", f"array of shape {det.shape}",
                              f"finite values of shape ({n}, {N_TERMS})")
        self.deterministic = det
        nb = len(boxes)
        if bi.min() < 0 or bi.max() >= nb:
            raise ConfigError("box_index", box_index, f"integers >= 0 and < {nb} (the number of boxes)")
        self.box_index = bi.astype(np.intp)
        files = [None] * nb if box_files is None else [None if f is None else Path(f) for f in box_files]
        if len(files) != nb:
            raise ConfigError("box_files", f"{len(files)} entries", f"one per box ({nb})")
        self.box_files: list[Path | None] = files
        self.n_cases = n
        shape = (3, box.nx, box.ny, box.nz)
        self._boxes: list[np.ndarray] = []  # node-major (nx, ny, nz, 3) float32, C-ordered
        for b in range(nb):
            unit = boxes[b]
            if tuple(unit.shape) != shape:
                raise ConfigError("boxes", f"array of shape {tuple(unit.shape)}", f"unit boxes of shape {shape}")
            # a cached box is a view of its node-major file (no copy); other arrays are copied
            self._boxes.append(node_major(unit))
        # the kernels read the boxes through their data addresses (one array per box, any number of
        # boxes, no copy); self._boxes keeps them alive as long as the field
        self._box_address = np.array([a.ctypes.data for a in self._boxes], dtype=np.intp)
        self._box_shape = np.array(shape[1:], dtype=np.intp)
        self._precompute()

    def __setstate__(self, state: dict) -> None:
        """Unpickled or deep-copied: the boxes are new arrays, so are their addresses."""
        self.__dict__.update(state)
        self._box_address = np.array([a.ctypes.data for a in self._boxes], dtype=np.intp)

    def _precompute(self) -> None:
        self._cos = np.cos(self.direction)
        self._sin = np.sin(self.direction)
        self._inv_zh = 1.0 / self.hub_height
        # one profile table per distinct exponent, and each case's row
        exponents, self._profile_row = np.unique(self.deterministic[:, ALPHA], return_inverse=True)
        self._profile_row = self._profile_row.astype(np.intp).reshape(-1)
        self._profile = np.stack([profile_table(float(a)) for a in exponents])

    @classmethod
    def for_cases(cls, cases: Sequence[Case], box: BoxConfig, site: SiteConfig, hub_height: float,
                  cache_dir: Path, rotor_diameter: float) -> WindField:
        """The field of ``cases``: sigma_1 per case from IEC 61400-1 and one unit box per distinct
        case, its own field (seed rule :func:`~tlac_core.wind.boxes.case_seed`) with dx resolved for
        the case (from the cache in ``cache_dir`` or generated, one tensor per geometry). Raises
        :class:`ConfigError` when a box does not cover its case or a rotor of ``rotor_diameter`` [m]."""
        cases = list(cases)
        if not cases or not all(isinstance(c, Case) for c in cases):
            raise ConfigError("cases", cases, "a non-empty sequence of Case")
        det = deterministic_table(cases, site.shear_exponent, rotor_diameter, hub_height)
        turbulent = [i for i, c in enumerate(cases) if not c.deterministic]
        for i in turbulent:
            c = cases[i]
            box.for_case(c.wind_speed, c.duration).check_covers(c.wind_speed, c.duration, rotor_diameter)
        index = np.zeros(len(cases), dtype=np.intp)
        dx = np.ones(len(cases))  # deterministic cases: sigma 0, any positive spacing
        if not turbulent:  # deterministic cases only: one short all-zero box of the cross-section
            box.check_covers(1.0, 1.0, rotor_diameter)
            box = box.replace(nx=16)
            sources: list = [_zero_box(box)]
        else:
            # a case that appears more than once (one case under several controllers) has one box
            sub = list(dict.fromkeys(cases[i] for i in turbulent))
            sources = [None] * len(sub)
            files: list[Path | None] = [None] * len(sub)
            spacing = {}
            for j, resolved, arr in case_boxes(sub, box, hub_height, cache_dir):
                spacing[sub[j]] = (j, resolved.dx)
                sources[j] = arr  # a memory map of the cache file (in memory when it could not be cached)
                if isinstance(arr, np.memmap):  # a view of the cache file, which it names
                    files[j] = Path(arr.filename)
            for i in turbulent:
                index[i], dx[i] = spacing[cases[i]]
            if len(turbulent) < len(cases):  # the deterministic cases of a mixed batch share one zero box
                sources.append(_zero_box(box))
                files.append(None)
                index[[i for i, c in enumerate(cases) if c.deterministic]] = len(sources) - 1
        return cls(sources, box, index, [c.wind_speed for c in cases],
                   [0.0 if c.deterministic else iec.case_sigma(c) for c in cases], [c.direction for c in cases],
                   hub_height, site.shear_exponent, dx=dx, deterministic=det, box_files=files if turbulent else None)

    # -- geometry ---------------------------------------------------------------------------

    @property
    def n_boxes(self) -> int:
        return len(self._boxes)

    @property
    def y_nodes(self) -> np.ndarray:
        """Lateral node coordinates of the box, relative to the hub, wind frame [m] (ny,)."""
        return (np.arange(self.box.ny) - (self.box.ny - 1) / 2.0) * self.box.dy

    @property
    def z_nodes(self) -> np.ndarray:
        """Vertical node coordinates of the box, relative to the hub [m] (nz,)."""
        return (np.arange(self.box.nz) - (self.box.nz - 1) / 2.0) * self.box.dz

    def node_box(self, b: int) -> np.ndarray:
        """Unit box ``b`` node-major, float32 (nx, ny, nz, 3) [-], C-ordered (read-only when it is
        the cache file's memory map)."""
        return self._boxes[b]

    def unit_component(self, b: int, c: int) -> np.ndarray:
        """View (nx, ny, nz) of component ``c`` (0 u, 1 v, 2 w) of unit box ``b`` [-]."""
        return self._boxes[b][..., c]

    def profile_factor(self, z, case: int | None = None) -> np.ndarray:
        """Mean-profile shape (1 + z/z_hub)^alpha [-] at heights ``z`` [m] relative to the hub
        (zero at and below the ground), with the exponent of ``case`` (default: the field's)."""
        ratio = np.maximum(np.asarray(z, dtype=float) * self._inv_zh + 1.0, 0.0)
        return ratio ** (self.shear_exponent if case is None else self.deterministic[case, ALPHA])

    # -- the hot path -----------------------------------------------------------------------

    def sample(self, t, x, y, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Velocity (u, v, w) [m/s] in the rotor frame at time ``t`` [s] (scalar or (n,)) and
        rotor-frame points ``x, y, z`` [m] relative to the hub, shape (n, ...) (n = cases).

        Trilinear in the box (periodic along the wind, clamped at the lateral edges), turbulence
        sigma_u * box, plus the mean profile U (z_abs / z_hub)^alpha along the wind."""
        x, y, z = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(z, dtype=float)
        shape = x.shape
        n = self.n_cases
        if not (y.shape == shape == z.shape and x.flags.c_contiguous and y.flags.c_contiguous
                and z.flags.c_contiguous):  # the hot loop passes ready arrays; others get copied
            shape = np.broadcast_shapes(x.shape, y.shape, z.shape)
            x, y, z = (np.ascontiguousarray(np.broadcast_to(a, shape)) for a in (x, y, z))
        if not shape or shape[0] != n:
            raise ValueError(f"points must have a leading case axis of length {n}, got shape {shape}")
        x, y, z = x.reshape(n, -1), y.reshape(n, -1), z.reshape(n, -1)
        t = np.asarray(t, dtype=float)
        if t.shape != (n,):
            t = np.ascontiguousarray(np.broadcast_to(t, (n,)))
        out = np.empty((3, n, x.shape[1]))
        b = self.box
        _sample_kernel(self._box_address, self._box_shape, self.box_index, t, x, y, z, self.wind_speed,
                       self.sigma_u, self._cos, self._sin, self.dx, b.dy, b.dz, self._inv_zh, self.deterministic,
                       self._profile, self._profile_row, out)
        return out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape)


def _zero_box(box: BoxConfig) -> np.ndarray:
    """An all-zero unit box (3, nx, ny, nz), viewing a node-major array: the field takes it without
    a copy, and its pages stay the kernel's shared zero page (never written)."""
    return component_view(np.zeros((box.nx, box.ny, box.nz, 3), np.float32))


def _float32_at_intrinsic():
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _float32_at(typingctx, address):
        """The float32 pointer at integer ``address`` (a box's data address, see WindField)."""
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))
        return types.CPointer(types.float32)(types.intp), codegen
    return _float32_at


def _carray():
    from numba import carray

    return carray


def _prefetch_intrinsic():
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _prefetch(typingctx, address):
        """A read prefetch of the cache line at integer ``address`` (llvm.prefetch, kept in every
        cache level); a hint: it changes no value."""
        def codegen(context, builder, signature, args):
            i8p, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
            # declared by llvmlite, which mangles the name for its LLVM's pointers (p0i8 or p0)
            fn = builder.module.declare_intrinsic("llvm.prefetch", [i8p],
                                                  ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]))
            builder.call(fn, [builder.inttoptr(args[0], i8p), i32(0), i32(3), i32(1)])
            return context.get_dummy_value()
        return types.none(types.intp), codegen
    return _prefetch


_float32_at = deferred(_float32_at_intrinsic)
_as_array = deferred(_carray)  # numba.carray: an array over a pointer, in compiled code
_prefetch = deferred(_prefetch_intrinsic)

#: The mean profile's factor s^alpha (s = 1 + z/z_hub) comes from a cubic Hermite table on
#: PROFILE_LO <= s < PROFILE_HI, a rotor's range (the DTU 10 MW's is 0.25..1.75), for
#: 0 < alpha <= 1 (the configurations allow 0..0.6), and from ``pow`` elsewhere: libm's pow, a
#: call per point, was a quarter of the sampler's time. The table's error is below 1e-13
#: (h^4/384 max|f|, with |f| at most 625 at s = 0.2; tests/core/wind/test_wind_field.py
#: checks it against pow).
PROFILE_N, PROFILE_LO, PROFILE_HI = 4096, 0.2, 2.0


def profile_table(alpha: float) -> np.ndarray:
    """(PROFILE_N + 1, 2): s^alpha and its slope per grid step at s = PROFILE_LO + i h
    (h = (PROFILE_HI - PROFILE_LO) / PROFILE_N), with libm's scalar pow (machines agree on it)."""
    h = (PROFILE_HI - PROFILE_LO) / PROFILE_N
    out = np.empty((PROFILE_N + 1, 2))
    for i in range(PROFILE_N + 1):
        s = PROFILE_LO + i * h
        out[i, 0] = math.pow(s, alpha)
        out[i, 1] = alpha * math.pow(s, alpha - 1.0) * h
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _case_terms(row, t):
    """(gust [m/s], delta_v [1/s], delta_h [1/s]) of one row of a deterministic_table at time ``t``
    [s]: tlac_core.wind.deterministic.deterministic_terms, compiled (here, beside the kernel that
    inlines it: numba's cache would not see a change made in another file)."""
    g = 0.0
    dv = row[1]
    dh = row[2]
    if row[3] > 0.5:  # an EOG or EWS event
        tau = t - row[4]
        period = row[5]
        if 0.0 <= tau <= period:
            c = 1.0 - math.cos(2.0 * math.pi * tau / period)
            g = -0.37 * row[6] * math.sin(3.0 * math.pi * tau / period) * c
            dv += row[7] * c
            dh += row[8] * c
    return g, dv, dh


@njit(cache=True, nogil=True, error_model="numpy")
def _profile_factors(table, z, inv_zh, alpha, out):
    """``out[p]`` = s^alpha (s = max(1 + z[p]/z_hub, 0)) from ``table`` (a :func:`profile_table` of
    ``alpha``) where it covers s, from ``pow`` elsewhere; 1 for alpha 0.

    A pass of its own, before the sampler's: a look-up inside the sampler's loop kept that loop
    scalar (apart, the sampler takes 0.61-0.69 x its time). The table pass has no branch (its index is
    clamped into the table, so any s, NaN included, reads inside it) and the points it does not
    cover are redone after it; a covered point gets exactly the look-up's value."""
    n = z.shape[0]
    if alpha == 0.0:
        for p in range(n):
            out[p] = 1.0
        return
    if not (0.0 < alpha <= 1.0):  # (the table's error bound holds for these exponents)
        for p in range(n):
            out[p] = max(z[p] * inv_zh + 1.0, 0.0) ** alpha
        return
    scale = PROFILE_N / (PROFILE_HI - PROFILE_LO)
    for p in range(n):
        pos = (max(z[p] * inv_zh + 1.0, 0.0) - PROFILE_LO) * scale
        clamped = pos if pos < PROFILE_N - 1 else PROFILE_N - 1.0  # NaN too
        i = int(clamped if clamped > 0.0 else 0.0)
        out[p] = hermite(table[i, 0], table[i, 1], table[i + 1, 0], table[i + 1, 1], pos - i)
    for p in range(n):
        s = max(z[p] * inv_zh + 1.0, 0.0)
        if not (PROFILE_LO <= s < PROFILE_HI):
            out[p] = s**alpha


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _corners(nodes, i, j, row, a00, a01, a10, a11, b00, b01, b10, b11):
    """One component of the trilinear sum over a cell's eight corners in the flat node-major box:
    ``i``, ``j`` the component's offsets at the corner (ix, iy, iz) and (jx, iy, iz); iz + 1 is +3,
    iy + 1 is +``row`` (weights a.. on the plane ix, b.. on jx; the digits: the y and z offsets)."""
    return (nodes[i] * a00 + nodes[i + 3] * a01 + nodes[i + row] * a10 + nodes[i + row + 3] * a11
            + nodes[j] * b00 + nodes[j + 3] * b01 + nodes[j + row] * b10 + nodes[j + row + 3] * b11)


@njit(cache=True, nogil=True, error_model="numpy")
def _cells(c, box_address, box_shape, box_index, t, x, y, z, speed, cos_t, sin_t, dx, dy, dz, base, weight, fetch):
    """The cells of case ``c``'s points: ``base`` (2, n_p) the flat offsets of their corner (ix, iy,
    iz) and (jx, iy, iz) in the node-major box, ``weight`` (3, n_p) the fractions along x, y, z;
    with ``fetch``, a prefetch of the four cache lines the corners start in."""
    nx, ny, nz = box_shape[0], box_shape[1], box_shape[2]
    y_hi = (ny - 1) * (1.0 - 1e-12)
    z_hi = (nz - 1) * (1.0 - 1e-12)
    inv_dy, inv_dz = 1.0 / dy, 1.0 / dz
    row = nz * 3
    plane = ny * row
    address = box_address[box_index[c]]
    ct, st = cos_t[c], sin_t[c]
    dxc = dx[c]
    shift = speed[c] * t[c] / dxc
    inv_dx = 1.0 / dxc
    # a point's plane index modulo nx from the case's base plane: the rotor's points lie within
    # a plane or two of it, so a compare mostly replaces an integer division (the same index)
    k0 = math.floor(shift)
    i0 = int(k0) % nx
    for p in range(x.shape[1]):
        xr, yr, zr = x[c, p], y[c, p], z[c, p]
        # wind frame, then fractional grid coordinates (box x = U t - x_w; hub mid-grid)
        fx = shift - (xr * ct + yr * st) * inv_dx
        fy = min(max((yr * ct - xr * st) * inv_dy + 0.5 * (ny - 1), 0.0), y_hi)
        fz = min(max(zr * inv_dz + 0.5 * (nz - 1), 0.0), z_hi)
        gx = math.floor(fx)
        weight[0, p] = fx - gx
        ix = i0 + int(gx - k0)
        if ix < 0 or ix >= nx:  # (also a point at a non-finite position: any int gives a node)
            ix %= nx
        jx = ix + 1 if ix + 1 < nx else 0
        iy = int(fy)
        iz = int(fz)
        weight[1, p] = fy - iy
        weight[2, p] = fz - iz
        off = iy * row + iz * 3
        base[0, p] = ix * plane + off
        base[1, p] = jx * plane + off
        if fetch:
            for q in range(2):
                _prefetch(address + 4 * base[q, p])
                _prefetch(address + 4 * (base[q, p] + row))


@njit(cache=True, nogil=True, error_model="numpy")
def _sample_kernel(box_address, box_shape, box_index, t, x, y, z, speed, sigma, cos_t, sin_t, dx, dy, dz, inv_zh,
                   det, profile, profile_row, out):
    """Trilinear sampling of every point (see WindField.sample): per case, the profile's factors
    (:func:`_profile_factors`) go into ``out[0]`` first, then the corners. ``det`` holds each
    case's deterministic terms (tlac_core.wind.deterministic); the mean profile's factor of case
    ``c`` comes from table ``profile[profile_row[c]]`` (its exponent's).

    ``box_address`` (n_boxes,) holds the data addresses of the float32 unit boxes, each C-ordered
    node-major (nx, ny, nz, 3) with ``box_shape`` (nx, ny, nz), periodic along x; ``dx`` (n,) is
    the x spacing of each case's box [m].

    The corners' reads wait on memory: the rotor moves through new cells of each case's box (18
    boxes of a batch: 87 us a call, against 52 us when all read one box). So the next case's
    cells (:func:`_cells`) come first and are prefetched while this case's corners are read; the
    arithmetic is the one of a point at a time, in the same order (the same numbers)."""
    nx, ny, nz = box_shape[0], box_shape[1], box_shape[2]
    n, n_p = x.shape
    row = nz * 3
    base = np.empty((2, 2, n_p), np.intp)  # two cases' cells: this one's, and the next one's
    weight = np.empty((2, 3, n_p))
    if n:
        _cells(0, box_address, box_shape, box_index, t, x, y, z, speed, cos_t, sin_t, dx, dy, dz, base[0], weight[0],
               False)
    for c in range(n):
        if c + 1 < n:
            _cells(c + 1, box_address, box_shape, box_index, t, x, y, z, speed, cos_t, sin_t, dx, dy, dz,
                   base[(c + 1) % 2], weight[(c + 1) % 2], True)
        cells, w = base[c % 2], weight[c % 2]
        nodes = _as_array(_float32_at(box_address[box_index[c]]), (nx * ny * nz * 3,))
        ct, st = cos_t[c], sin_t[c]
        alpha = det[c, 0]
        table = profile[profile_row[c]]
        gust, d_v, d_h = _case_terms(det[c], t[c])
        _profile_factors(table, z[c], inv_zh, alpha, out[0, c])  # read below, then overwritten
        for p in range(n_p):
            wx, wy, wz = w[0, p], w[1, p], w[2, p]
            # the eight corners' weights (digits: the y and z offsets), shared by the three components
            yz00, yz01, yz10, yz11 = (1.0 - wy) * (1.0 - wz), (1.0 - wy) * wz, wy * (1.0 - wz), wy * wz
            a00, a01, a10, a11 = (1.0 - wx) * yz00, (1.0 - wx) * yz01, (1.0 - wx) * yz10, (1.0 - wx) * yz11
            b00, b01, b10, b11 = wx * yz00, wx * yz01, wx * yz10, wx * yz11
            i, j = cells[0, p], cells[1, p]
            vel0 = _corners(nodes, i, j, row, a00, a01, a10, a11, b00, b01, b10, b11)
            vel1 = _corners(nodes, i + 1, j + 1, row, a00, a01, a10, a11, b00, b01, b10, b11)
            vel2 = _corners(nodes, i + 2, j + 2, row, a00, a01, a10, a11, b00, b01, b10, b11)
            xr, yr, zr = x[c, p], y[c, p], z[c, p]
            prof = speed[c] * out[0, c, p]
            prof += gust + d_v * zr + d_h * (yr * ct - xr * st)  # deterministic terms, wind frame
            out[0, c, p] = sigma[c] * (vel0 * ct - vel1 * st) + prof * ct
            out[1, c, p] = sigma[c] * (vel0 * st + vel1 * ct) + prof * st
            out[2, c, p] = sigma[c] * vel2
