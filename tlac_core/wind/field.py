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

from tlac_core.config import BoxConfig, Case, SiteConfig
from tlac_core.schema import ConfigError
from tlac_core.wind import iec
from tlac_core.wind.boxes import iter_unit_boxes

__all__ = ["WindField"]

_CORNERS = np.array([(bx, by, bz) for bx in (0, 1) for by in (0, 1) for bz in (0, 1)])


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
    """Inflow sampler for ``n`` cases sharing one box geometry.

    ``boxes``: the unit boxes, float32 (n_boxes, 3, nx, ny, nz) or a sequence of (3, nx, ny, nz)
    arrays (e.g. memory maps); ``box``: their BoxConfig; per case (shape (n,)): ``box_index``
    into ``boxes``, mean hub ``wind_speed`` U [m/s], turbulence scale ``sigma_u`` [m/s] (the unit
    box is multiplied by it), ``direction`` theta [rad]; ``hub_height`` [m] above ground and the
    power-law ``shear_exponent`` [-] of the mean profile.

    The boxes are copied once into an internal node-major layout, 4 float32 per node (u, v, w and
    a slot that carries the profile through the final matmul; 1/3 more memory than the boxes),
    so that one 16-byte gather fetches all components of a corner. :meth:`sample` reuses work
    buffers between calls, so one field must not be sampled from several threads at once.
    """

    def __init__(self, boxes, box: BoxConfig, box_index, wind_speed, sigma_u, direction,
                 hub_height: float, shear_exponent: float = 0.2):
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
        nb = len(boxes)
        if bi.min() < 0 or bi.max() >= nb:
            raise ConfigError("box_index", box_index, f"integers >= 0 and < {nb} (the number of boxes)")
        self.box_index = bi.astype(np.intp)
        self.n_cases = n
        nx, ny, nz = box.nx, box.ny, box.nz
        # node-major copy with one extra x-plane (a copy of plane 0): the x+1 corner of any plane
        # is then a constant offset, and the periodic wrap needs only ix mod nx
        self._nodes = np.zeros((nb, nx + 1, ny, nz, 4), dtype=np.float32)
        for b in range(nb):
            self._set_box(b, boxes[b])
        self._gather = self._nodes.reshape(-1, 4).view(np.complex128).reshape(-1)
        self._precompute()

    def _set_box(self, b: int, unit: np.ndarray) -> None:
        shape = (3, self.box.nx, self.box.ny, self.box.nz)
        if tuple(unit.shape) != shape:
            raise ConfigError("boxes", f"array of shape {tuple(unit.shape)}", f"unit boxes of shape {shape}")
        for c in range(3):
            self._nodes[b, :-1, :, :, c] = unit[c]
        self._nodes[b, -1] = self._nodes[b, 0]

    def _precompute(self) -> None:
        b = self.box
        n, nx, ny, nz = self.n_cases, b.nx, b.ny, b.nz
        col = (lambda a: np.ascontiguousarray(a, dtype=float).reshape(n, 1))
        c, s = np.cos(self.direction), np.sin(self.direction)
        self._u_dx = col(self.wind_speed / b.dx)
        sc, ss = self.sigma_u * c, self.sigma_u * s
        # rows: box x (negated x_w, the U t term is added per call) and lateral y_w, in grid units
        self._rx = np.stack([col(-c / b.dx), col(-s / b.dy)])
        self._ry = np.stack([col(-s / b.dx), col(c / b.dy)])
        self._inv_dz = 1.0 / b.dz
        self._lat_hi = np.array([ny - 1.0, nz - 1.0]).reshape(2, 1, 1) * (1.0 - 1e-12)
        # row vector (u_w, v_w, w_w, profile) times rot = (u_r, v_r, w_r, 0): sigma_u scales the
        # box, theta turns (u, v), the profile slot adds U (cos theta, sin theta)
        rot = np.zeros((n, 4, 4), dtype=np.float32)
        rot[:, 0, 0], rot[:, 0, 1] = sc, ss
        rot[:, 1, 0], rot[:, 1, 1] = -ss, sc
        rot[:, 2, 2] = self.sigma_u
        rot[:, 3, 0], rot[:, 3, 1] = self.wind_speed * c, self.wind_speed * s
        self._rot = rot
        sx = ny * nz
        self._strides = np.array([sx, nz, 1], dtype=np.intp).reshape(3, 1, 1)
        self._xbox = col(self.box_index * (nx + 1)).astype(np.intp)
        self._off8 = (_CORNERS @ np.array([sx, nz, 1])).astype(np.intp).reshape(8, 1)
        self._xmask = nx - 1 if nx & (nx - 1) == 0 else None  # power of two: wrap with a bit mask
        self._inv_zh = 1.0 / self.hub_height
        self._offset = np.zeros((3, n, 1))  # row 0: U t/dx per call; rows 1-2: hub mid-grid
        self._offset[1:] = np.array([(ny - 1) / 2.0, (nz - 1) / 2.0]).reshape(2, 1, 1)
        self._work: dict[int, dict[str, np.ndarray]] = {}

    @classmethod
    def for_cases(cls, cases: Sequence[Case], box: BoxConfig, site: SiteConfig, hub_height: float,
                  cache_dir: Path, rotor_diameter: float) -> WindField:
        """The field of ``cases``: sigma_1 per case from IEC 61400-1, one unit box per distinct
        seed (from the cache in ``cache_dir`` or generated with one shared tensor). Raises
        :class:`ConfigError` when the box does not cover the longest case at the highest speed
        or a rotor of ``rotor_diameter`` [m]."""
        cases = list(cases)
        if not cases or not all(isinstance(c, Case) for c in cases):
            raise ConfigError("cases", cases, "a non-empty sequence of Case")
        box.check_covers(max(c.wind_speed for c in cases), max(c.duration for c in cases), rotor_diameter)
        seeds = sorted({c.seed for c in cases})
        where = {s: i for i, s in enumerate(seeds)}
        units = [arr for _, arr in iter_unit_boxes(box, seeds, hub_height, cache_dir)]  # memory maps
        return cls(units, box, np.array([where[c.seed] for c in cases]), [c.wind_speed for c in cases],
                   [iec.case_sigma(c) for c in cases], [c.direction for c in cases], hub_height,
                   site.shear_exponent)

    # -- geometry ---------------------------------------------------------------------------

    @property
    def n_boxes(self) -> int:
        return self._nodes.shape[0]

    @property
    def y_nodes(self) -> np.ndarray:
        """Lateral node coordinates of the box, relative to the hub, wind frame [m] (ny,)."""
        return (np.arange(self.box.ny) - (self.box.ny - 1) / 2.0) * self.box.dy

    @property
    def z_nodes(self) -> np.ndarray:
        """Vertical node coordinates of the box, relative to the hub [m] (nz,)."""
        return (np.arange(self.box.nz) - (self.box.nz - 1) / 2.0) * self.box.dz

    def unit_component(self, b: int, c: int) -> np.ndarray:
        """View (nx, ny, nz) of component ``c`` (0 u, 1 v, 2 w) of unit box ``b`` [-]."""
        return self._nodes[b, :-1, :, :, c]

    def profile_factor(self, z) -> np.ndarray:
        """Mean-profile shape (1 + z/z_hub)^alpha [-] at heights ``z`` [m] relative to the hub
        (zero at and below the ground)."""
        ratio = np.maximum(np.asarray(z, dtype=float) * self._inv_zh + 1.0, 0.0)
        return ratio**self.shear_exponent

    # -- the hot path -----------------------------------------------------------------------

    def _workspace(self, m: int) -> dict[str, np.ndarray]:
        # Reused work buffers per point count: fresh allocations of these sizes cost more than
        # the arithmetic (page faults). This makes sample() not thread-safe (one field per thread).
        ws = self._work.get(m)
        if ws is None:
            n = self.n_cases * m
            ws = {"pos": np.empty((3, self.n_cases, m)), "offset": self._offset.copy(),
                  "idx": np.empty((8, n), dtype=np.intp),
                  "gathered": np.empty((8, n), dtype=np.complex128),
                  "r": np.empty((4, 4 * n), dtype=np.float32), "s": np.empty((2, 4 * n), dtype=np.float32)}
            if len(self._work) > 8:
                self._work.clear()
            self._work[m] = ws
        return ws

    def sample(self, t, x, y, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Velocity (u, v, w) [m/s] in the rotor frame at time ``t`` [s] (scalar or (n,)) and
        rotor-frame points ``x, y, z`` [m] relative to the hub, shape (n, ...) (n = cases).

        Trilinear in the box (periodic along the wind, clamped at the lateral edges), turbulence
        sigma_u * box, plus the mean profile U (z_abs / z_hub)^alpha along the wind."""
        x, y, z = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(z, dtype=float)
        shape = x.shape
        if y.shape != shape or z.shape != shape:
            shape = np.broadcast_shapes(x.shape, y.shape, z.shape)
            x, y, z = (np.broadcast_to(a, shape) for a in (x, y, z))
        n = self.n_cases
        if not shape or shape[0] != n:
            raise ValueError(f"points must have a leading case axis of length {n}, got shape {shape}")
        x, y, z = x.reshape(n, -1), y.reshape(n, -1), z.reshape(n, -1)
        t = np.asarray(t, dtype=float)
        ws = self._workspace(x.shape[1])
        # fractional grid coordinates (box x, y, z): box x = (U t - x_w)/dx with
        # x_w = x cos + y sin; lateral y_w = y cos - x sin and z, offset so the hub is mid-grid
        pos, offset = ws["pos"], ws["offset"]
        np.multiply(x, self._rx, out=pos[:2])
        pos[:2] += y * self._ry
        np.multiply(z, self._inv_dz, out=pos[2])
        np.multiply(self._u_dx, t.reshape(n, 1) if t.ndim else t, out=offset[0])
        pos += offset
        lat = pos[1:]
        # clamp at the lateral edges; the upper bound is a hair below the last node so that the
        # floor stays a valid lower corner (the weight there is 1 - 1e-12)
        np.maximum(lat, 0.0, out=lat)
        np.minimum(lat, self._lat_hi, out=lat)
        ipos = np.floor(pos)
        weights = np.subtract(pos, ipos, dtype=np.float32)
        ii = ipos.astype(np.intp)
        if self._xmask is not None:
            ii[0] &= self._xmask
        else:
            ii[0] %= self.box.nx
        ii[0] += self._xbox  # the case's box, in x-planes of the stacked (padded) boxes
        ii *= self._strides
        base = ii.sum(axis=0)
        # one gather of 8 corners x 4 float32 per point (indices are in range by construction),
        # then three linear stages (x, y, z); the large buffers are reused between calls
        idx, gathered, r, s = ws["idx"], ws["gathered"], ws["r"], ws["s"]
        np.add(self._off8, base.reshape(1, -1), out=idx)
        np.take(self._gather, idx, mode="clip", out=gathered)
        g = gathered.view(np.float32)
        w4 = np.repeat(weights.reshape(3, -1), 4, axis=1)
        np.subtract(g[4:8], g[0:4], out=r)
        r *= w4[0]
        r += g[0:4]
        np.subtract(r[2:4], r[0:2], out=s)
        s *= w4[1]
        s += r[0:2]
        q = s[1] - s[0]
        q *= w4[2]
        q += s[0]
        q = q.reshape(n, -1, 4)
        # the 4th (pad) slot carries the mean-profile shape, so that one batched matmul per case
        # gives sigma_u * (rotated turbulence) + U (z_abs/z_hub)^alpha (cos, sin) at once
        if self.shear_exponent:
            prof = z * self._inv_zh
            prof += 1.0
            np.maximum(prof, 0.0, out=prof)
            np.power(prof, self.shear_exponent, out=q[..., 3], dtype=np.float32, casting="same_kind")
        else:
            q[..., 3] = 1.0
        vel = np.matmul(q, self._rot)
        out = np.empty((3,) + q.shape[:2])
        for c in range(3):  # three strided copies beat one strided astype
            out[c] = vel[..., c]
        u, v, w = out
        return u.reshape(shape), v.reshape(shape), w.reshape(shape)
