"""Steady states of the turbine model: equilibria, coefficient tables and the operating curve.

Everything here solves the same blade-element kernel as the time-domain model
(:mod:`tlac_core.turbine.model`) with the structure at rest, the induction at its equilibrium
and a uniform wind along the ground x axis, averaged over rotor azimuths (tilt makes the loads
vary once per revolution). So the time-domain model settles where this module says.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from tlac_core._numba_cache import sources_digest
from tlac_core.paths import tables_dir, write_atomically
from tlac_core.turbine.model import TurbineModel

__all__ = [
    "Schedule",
    "Equilibrium",
    "converged_state",
    "equilibrium",
    "CoefficientTables",
    "coefficient_tables",
    "OperatingPoints",
    "operating_points",
    "solve_operating_points",
]

_AZIMUTHS = (0.0, math.pi / 3.0)  # with three blades: six blade positions 60 deg apart


@dataclass(frozen=True)
class Schedule:
    """The baseline controller's steady schedule (from its parameters)."""

    min_speed: float  #: minimum rotor speed [rad/s]
    rated_speed: float  #: rated rotor speed [rad/s]
    rated_power: float  #: rated electrical power [W]
    optimal_gain: float  #: below-rated torque law Q_g = K Omega^2 at the low-speed shaft [N m s^2]
    min_pitch_wind: tuple[float, ...]  #: wind speeds of the minimum-pitch table [m/s]
    min_pitch: tuple[float, ...]  #: minimum pitch at those wind speeds [rad]

    def min_pitch_at(self, wind_speed: np.ndarray) -> np.ndarray:
        """Minimum pitch [rad] at ``wind_speed`` [m/s] (linear, held beyond the table)."""
        return np.interp(wind_speed, self.min_pitch_wind, self.min_pitch)


@dataclass(frozen=True)
class Equilibrium:
    """Azimuth-averaged steady aerodynamics at operating points (arrays (n,))."""

    aero_torque: np.ndarray  #: [N m]
    thrust: np.ndarray  #: along the shaft [N]
    blade_root_moop: np.ndarray  #: aerodynamic blade-root out-of-plane moment [N m]
    blade_force: np.ndarray  #: integral of the out-of-plane force along a blade [N]
    p_n: np.ndarray  #: out-of-plane force per length at the elements, (n, n_el) [N/m]

    @property
    def r_eq(self) -> np.ndarray:
        """Equivalent radius R_eq = M_oop / integral F_oop dr, measured from the blade root [m]."""
        return self.blade_root_moop / np.where(np.abs(self.blade_force) > 1e-9, self.blade_force, np.nan)


def converged_state(model: TurbineModel, wind_speed, omega, pitch, azimuth=0.0, *, tol: float = 1e-6,
                    max_iter: int = 300) -> np.ndarray:
    """Model states (n, n_states) with the structure at rest and the induction in equilibrium at
    ``wind_speed`` [m/s] (uniform, along x), rotor speed ``omega`` [rad/s], pitch and azimuth
    [rad] (all broadcast to (n,)), by fixed-point iteration of the induced velocities until they
    change by less than ``tol`` [m/s] (a few deep-stall points converge slowly and stop at
    ``max_iter`` within ~1e-3 m/s)."""
    ws, om, pi, az = (np.ravel(a).astype(float) for a in np.broadcast_arrays(wind_speed, omega, pitch, azimuth))
    L, n = model.layout, ws.size
    x = np.zeros((n, L.size))
    x[:, L.AZIMUTH], x[:, L.OMEGA], x[:, L.PITCH] = az, om, pi
    inflow = _uniform_inflow(model, ws)
    zero = np.zeros(n)
    active = np.arange(n)
    for _ in range(max_iter):  # iterate only the points not yet converged
        sub = tuple(a[active] for a in inflow)
        ev = model.derivatives(x[active], pi[active], zero[active], sub, steady=True)
        step = ev.dx[:, L.INDUCTION:]
        x[active, L.INDUCTION:] += 0.5 * step  # relaxed substitution; converges also at high induction
        active = active[np.max(np.abs(step), axis=1) >= tol]
        if active.size == 0:
            break
    return x


def _uniform_inflow(model: TurbineModel, wind_speed: np.ndarray) -> tuple[np.ndarray, ...]:
    shape = (wind_speed.size, 3, model.n_elements)
    return (np.broadcast_to(wind_speed[:, None, None], shape).copy(), np.zeros(shape), np.zeros(shape))


def equilibrium(model: TurbineModel, wind_speed, omega, pitch, **kwargs) -> Equilibrium:
    """Steady aerodynamics at ``wind_speed`` [m/s], rotor speed ``omega`` [rad/s] and pitch [rad]
    (broadcast to a common shape (n,)), averaged over rotor azimuths (see :func:`converged_state`
    for the iteration and its keyword arguments)."""
    ws, om, pi = (np.ravel(a).astype(float) for a in np.broadcast_arrays(wind_speed, omega, pitch))
    n, n_az, ne = ws.size, len(_AZIMUTHS), model.n_elements
    rep = (np.repeat(ws, n_az), np.repeat(om, n_az), np.repeat(pi, n_az))
    x = converged_state(model, *rep, np.tile(_AZIMUTHS, n), **kwargs)
    elem = np.empty((n * n_az, 3, ne, 4))
    ev = model.derivatives(x, rep[2], np.zeros(n * n_az), _uniform_inflow(model, rep[0]),
                           element_out=elem, steady=True)

    def mean(a):
        return a.reshape(n, n_az, *a.shape[1:]).mean(axis=1)

    sums = mean(ev.blade_sums).mean(axis=1)  # average over blades too
    return Equilibrium(
        aero_torque=mean(ev.aero_torque),
        thrust=model.cos_cone * 3 * sums[:, 0],
        blade_root_moop=sums[:, 2],
        blade_force=sums[:, 0],
        p_n=mean(elem[..., 0]).mean(axis=1),
    )


@dataclass(frozen=True)
class CoefficientTables:
    """Rotor power, thrust and torque coefficients over pitch x tip-speed ratio."""

    pitch: np.ndarray  #: (n_pitch,) [rad]
    tsr: np.ndarray  #: (n_tsr,) tip-speed ratio Omega R / U [-]
    cp: np.ndarray  #: (n_pitch, n_tsr) P / (0.5 rho A U^3)
    ct: np.ndarray  #: (n_pitch, n_tsr) T / (0.5 rho A U^2)
    cq: np.ndarray  #: (n_pitch, n_tsr) Q / (0.5 rho A U^2 R)

    def max_cp(self) -> tuple[float, float, float]:
        """(Cp max, pitch [rad], tip-speed ratio) at the table maximum."""
        i, j = np.unravel_index(np.argmax(self.cp), self.cp.shape)
        return float(self.cp[i, j]), float(self.pitch[i]), float(self.tsr[j])


def _rotor_area(model: TurbineModel) -> float:
    return math.pi * model.el.tip_radius**2


def coefficient_tables(
    model: TurbineModel,
    pitch: np.ndarray | None = None,
    tsr: np.ndarray | None = None,
    cache_dir: Path | None = None,
) -> CoefficientTables:
    """Cp, Ct, Cq over ``pitch`` [rad] x ``tsr`` (defaults: -4..30 deg in 0.5 deg, 1..16 in 0.25),
    computed by our BEM at 10 m/s (the coefficients do not depend on the wind speed in this
    model), cached in ``cache_dir`` keyed by the turbine, the discretisation and the grids."""
    pitch = np.radians(np.arange(-4.0, 30.001, 0.5)) if pitch is None else np.asarray(pitch, float)
    tsr = np.arange(1.0, 16.001, 0.25) if tsr is None else np.asarray(tsr, float)
    key = hashlib.sha256(json.dumps([
        model.turbine.digest, model.n_elements, model.rho, pitch.tolist(), tsr.tolist(), 1,
    ]).encode()).hexdigest()[:24]
    path = tables_dir(cache_dir) / f"coefficients-{key}.npz" if cache_dir is not None else None
    if path is not None and path.is_file():
        try:
            with np.load(path, allow_pickle=False) as z:
                return CoefficientTables(pitch, tsr, z["cp"], z["ct"], z["cq"])
        except (OSError, ValueError, KeyError):
            path.unlink(missing_ok=True)  # unreadable cache: compute again
    u, radius = 10.0, model.el.tip_radius
    pp, ll = np.meshgrid(pitch, tsr, indexing="ij")
    eq = equilibrium(model, u, ll.ravel() * u / radius, pp.ravel())
    q = 0.5 * model.rho * _rotor_area(model) * u**2
    shape = pp.shape
    tables = CoefficientTables(
        pitch, tsr,
        cp=(eq.aero_torque * ll.ravel() * u / radius / (q * u)).reshape(shape),
        ct=(eq.thrust / q).reshape(shape),
        cq=(eq.aero_torque / (q * radius)).reshape(shape),
    )
    if path is not None:
        write_atomically(path, lambda fh: np.savez(fh, cp=tables.cp, ct=tables.ct, cq=tables.cq))
    return tables



@dataclass(frozen=True)
class OperatingPoints:
    """The steady operating curve under the baseline schedule (arrays (n,))."""

    wind_speed: np.ndarray  #: [m/s]
    pitch: np.ndarray  #: [rad]
    rotor_speed: np.ndarray  #: [rad/s]
    power_aero: np.ndarray  #: [W]
    power_electrical: np.ndarray  #: [W]
    thrust: np.ndarray  #: [N]
    aero_torque: np.ndarray  #: [N m]
    cp: np.ndarray  #: [-]
    ct: np.ndarray  #: [-]
    r_eq: np.ndarray  #: equivalent radius from the blade root [m]
    blade_root_moop: np.ndarray  #: aerodynamic [N m]


def _bisect(f, lo: np.ndarray, hi: np.ndarray, iters: int = 40) -> np.ndarray:
    """Vectorised bisection for a root of f (sign change between ``lo`` and ``hi``)."""
    f_lo = f(lo)
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        f_mid = f(mid)
        same = np.sign(f_mid) == np.sign(f_lo)
        lo, f_lo = np.where(same, mid, lo), np.where(same, f_mid, f_lo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


_CURVES: dict[tuple, OperatingPoints] = {}  # per-process memo: every batch asks for the same curves


def operating_points(model: TurbineModel, schedule: Schedule, wind_speeds, cache_dir: Path | None = None
                     ) -> OperatingPoints:
    """Steady operating points at ``wind_speeds`` (see :func:`solve_operating_points`), memoised
    per process and, with ``cache_dir``, on disk (every worker of a run asks for the same curve;
    solving it costs some 12,000 derivative evaluations, about 2 CPU-s). The disk key holds the
    sources of the physics (:func:`tlac_core._numba_cache.sources_digest` and this module), so a
    change of the model's code never serves an old curve."""
    u = tuple(float(v) for v in np.atleast_1d(np.asarray(wind_speeds, float)))
    key = (model.turbine.digest, model.n_elements, model.rho, schedule, u)
    if key not in _CURVES:
        if len(_CURVES) > 64:
            _CURVES.clear()
        _CURVES[key] = _cached_curve(model, schedule, u, cache_dir)
    return _CURVES[key]


def _cached_curve(model: TurbineModel, schedule: Schedule, u: tuple[float, ...], cache_dir: Path | None
                  ) -> OperatingPoints:
    if cache_dir is None:
        return solve_operating_points(model, schedule, u)
    digest = hashlib.sha256(json.dumps([
        model.turbine.digest, model.n_elements, model.rho, repr(schedule), u, sources_digest(),
        hashlib.sha256(Path(__file__).read_bytes()).hexdigest(),
    ]).encode()).hexdigest()[:24]
    path = tables_dir(Path(cache_dir)) / f"operating-{digest}.npz"
    names = [f.name for f in fields(OperatingPoints)]
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: np.asarray(z[k], dtype=float) for k in names}
            if all(a.shape == (len(u),) for a in arrays.values()):
                return OperatingPoints(**arrays)
        except (OSError, ValueError, KeyError):
            pass
        path.unlink(missing_ok=True)  # unreadable or inconsistent cache: solve again
    op = solve_operating_points(model, schedule, u)
    write_atomically(path, lambda fh: np.savez(fh, **{k: getattr(op, k) for k in names}))
    return op


def solve_operating_points(model: TurbineModel, schedule: Schedule, wind_speeds) -> OperatingPoints:
    """Steady operating points at ``wind_speeds`` [m/s] under ``schedule``: K Omega^2 torque
    between the minimum and rated speeds at the minimum pitch, the speed held at the minimum or at
    rated speed outside that band, the torque capped at rated electrical power, and at rated speed
    and power the pitch that keeps both."""
    u = np.atleast_1d(np.asarray(wind_speeds, float))
    eta = model.turbine.generator.efficiency
    beta_min = schedule.min_pitch_at(u)
    w_min = np.full_like(u, schedule.min_speed)
    w_rat = np.full_like(u, schedule.rated_speed)

    def torque_gap(om):
        return equilibrium(model, u, om, beta_min).aero_torque - schedule.optimal_gain * om**2

    omega = _bisect(torque_gap, w_min, w_rat)
    omega = np.where(torque_gap(w_min) <= 0, w_min, omega)
    omega = np.where(torque_gap(w_rat) >= 0, w_rat, omega)
    pitch = beta_min.copy()

    def power_gap(om, beta, sel):
        return eta * equilibrium(model, u[sel], om, beta).aero_torque * om - schedule.rated_power

    # the K Omega^2 curve reaches rated power below rated speed: constant power lets the rotor
    # speed up (at minimum pitch) until aerodynamic power balances, or rated speed is reached
    over = power_gap(omega, pitch, slice(None)) > 0
    if np.any(over):
        at_rated = power_gap(w_rat[over], beta_min[over], over) >= 0
        sel = np.flatnonzero(over)[~at_rated]
        if sel.size:
            omega[sel] = _bisect(lambda om: power_gap(om, beta_min[sel], sel), omega[sel], w_rat[sel])
        sel = np.flatnonzero(over)[at_rated]
        if sel.size:
            omega[sel] = w_rat[sel]
            pitch[sel] = _bisect(lambda b: power_gap(w_rat[sel], b, sel), beta_min[sel],
                                 np.full(sel.size, math.radians(40.0)))
    eq = equilibrium(model, u, omega, pitch)
    q = 0.5 * model.rho * _rotor_area(model) * u**2
    p_aero = eq.aero_torque * omega
    return OperatingPoints(
        wind_speed=u, pitch=pitch, rotor_speed=omega, power_aero=p_aero, power_electrical=eta * p_aero,
        thrust=eq.thrust, aero_torque=eq.aero_torque, cp=p_aero / (q * u), ct=eq.thrust / q, r_eq=eq.r_eq,
        blade_root_moop=eq.blade_root_moop,
    )

