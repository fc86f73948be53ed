"""Calibration of the wind-condition estimator: offsets, and a gain and phase on the shear pair.

The thrust balance leaves out gravity, centrifugal and inertial blade loads, the cone and the
tilt, and dynamic effects; each biases the estimates by an amount that depends mainly on the
operating point. Besides, the 1P blade-load response to a shear is neither as large as the
quasi-steady thrust balance says nor in phase with the azimuth (the flap mode, the pitch and
dynamic inflow lag it), so a pure delta_v reads as a scaled delta_v plus some delta_h, and the
scale grows from 0.9 to 2.4 between 8 and 20 m/s.

Model (per wind speed U, the table interpolated in the filtered raw U_eff estimate), writing the
shear pair as one complex number s = delta_v + i delta_h:

    U_eff = U_raw - o_u(U),    s = g(U) exp(i phi(U)) (s_raw - o_s(U))

A lag of the 1P response rotates s_raw in the (delta_v, delta_h) plane by the lag angle and
scales it by the response amplitude, the same for both components: a rotor with three equal
blades has no preferred azimuth, so a rotation and a scale (gain g, phase phi) is the whole
linear map the physics gives, up to the small asymmetries of tilt and gravity, which
:func:`fit_shear_calibration` reports as the 'asymmetry' of each fit. Chosen over a
sensitivity-weighted Coleman radius because that corrects only the scale, not the rotation.
The fit uses steady deterministic cases (imposed linear shears, no turbulence), where the
actual shear is exact and the response is read without noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from tlac_core.schema import ConfigError, Params, dump_toml, load_toml, param, to_dict

__all__ = ["EstimatorConfig", "fit_offsets", "fit_shear_calibration", "load_estimator_config",
           "write_estimator_config", "default_calibration_path", "CALIBRATED", "CALIBRATION_FIELDS"]

#: The calibrated quantities, in this order.
CALIBRATED = ("u_eff", "delta_v", "delta_h")
#: The fields written by ``tlac calibrate`` (the rest are settings that change the raw estimates).
CALIBRATION_FIELDS = ("calibrate", "wind_speeds", "offset_u_eff", "offset_delta_v", "offset_delta_h",
                      "shear_gain", "shear_phase", "setup_digest")


@dataclass(frozen=True)
class EstimatorConfig(Params):
    """Estimator settings and its calibration table (offsets subtracted from the raw estimates)."""

    calibrate: bool = param(True, help="subtract the calibration offsets")
    wind_filter_time: float = param(5.0, unit="s", help="low-pass time constant of the U_eff estimate used to "
                                    "look up R_eq and the offsets", lo=0.0, hi=120.0)
    acceleration_filter_frequency: float = param(0.5, unit="Hz", help="low-pass of the rotor speed before "
                                                 "differentiation (torque balance)", lo=0.05, hi=5.0)
    wind_speeds: tuple[float, ...] = param((10.0,), unit="m/s", help="wind speeds of the calibration table",
                                           lo=0.0, hi=50.0)
    offset_u_eff: tuple[float, ...] = param((0.0,), unit="m/s", help="U_eff offsets", lo=-20.0, hi=20.0)
    offset_delta_v: tuple[float, ...] = param((0.0,), unit="1/s", help="delta_v offsets", lo=-1.0, hi=1.0)
    offset_delta_h: tuple[float, ...] = param((0.0,), unit="1/s", help="delta_h offsets", lo=-1.0, hi=1.0)
    shear_gain: tuple[float, ...] = param((), help="gain g on the shear pair after the offsets (omitted: 1)",
                                          lo=0.05, hi=20.0)
    shear_phase: tuple[float, ...] = param((), unit="rad", edge="deg", help="rotation phi of the shear pair "
                                           "(delta_v towards delta_h) after the offsets (omitted: 0)",
                                           lo=-math.pi / 2, hi=math.pi / 2)
    setup_digest: str | None = param(None, help="Setup.calibration_digest of the setup the table was fitted for "
                                     "(checked before a run uses the table)")

    @property
    def is_identity(self) -> bool:
        """True when the table changes nothing (zero offsets, unit gain, zero phase)."""
        return (not any(self.offset_u_eff) and not any(self.offset_delta_v) and not any(self.offset_delta_h)
                and all(g == 1.0 for g in self.shear_gain) and not any(self.shear_phase))

    def settings(self) -> dict:
        """The fields that are not the calibration (they change the raw estimates)."""
        return {k: v for k, v in to_dict(self, edge=False).items() if k not in CALIBRATION_FIELDS}

    def _check(self) -> None:
        n = len(self.wind_speeds)
        for name in ("offset_u_eff", "offset_delta_v", "offset_delta_h", "shear_gain", "shear_phase"):
            if len(getattr(self, name)) != n and not (name.startswith("shear_") and not getattr(self, name)):
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per wind speed)")
        if n < 1 or np.any(np.diff(self.wind_speeds) <= 0):
            raise ConfigError("wind_speeds", self.wind_speeds, "at least one, strictly increasing")

    def offsets(self, wind_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(U_eff, delta_v, delta_h) offsets at ``wind_speed`` [m/s]; zero when not calibrating."""
        if not self.calibrate:
            z = np.zeros_like(np.asarray(wind_speed, float))
            return z, z, z
        return tuple(np.interp(wind_speed, self.wind_speeds, getattr(self, f"offset_{q}")) for q in CALIBRATED)

    def apply(self, wind_speed, u_raw, dv_raw, dh_raw) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Calibrated (U_eff [m/s], delta_v [1/s], delta_h [1/s]) from the raw estimates, the
        table looked up at ``wind_speed`` [m/s] (the filtered raw U_eff estimate)."""
        o_u, o_v, o_h = self.offsets(wind_speed)
        if not self.calibrate:
            return u_raw - o_u, dv_raw - o_v, dh_raw - o_h
        g = np.interp(wind_speed, self.wind_speeds, self.shear_gain) if self.shear_gain else 1.0
        phi = np.interp(wind_speed, self.wind_speeds, self.shear_phase) if self.shear_phase else 0.0
        a, b = g * np.cos(phi), g * np.sin(phi)
        v, h = dv_raw - o_v, dh_raw - o_h
        return u_raw - o_u, a * v - b * h, b * v + a * h


def fit_offsets(wind_speed: np.ndarray, estimates: dict[str, np.ndarray], actual: dict[str, np.ndarray],
                valid: np.ndarray) -> dict[str, np.ndarray]:
    """Mean error (estimate - actual) per distinct case wind speed.

    ``wind_speed`` (n_cases,) [m/s] groups the cases; ``estimates`` / ``actual``: arrays
    (n_cases, n_t) for each of :data:`CALIBRATED` (raw estimates); ``valid`` (n_t,) or
    (n_cases, n_t) marks the samples to use (after the transient). The table's abscissa is the
    mean raw U_eff estimate of each group, the signal the estimator looks the offsets up with.
    Returns ``"wind_speeds"`` (increasing) and one offset array per quantity.
    """
    ws = np.asarray(wind_speed, float)
    mask = np.broadcast_to(np.asarray(valid, bool), next(iter(estimates.values())).shape)
    groups = np.unique(ws)
    out = {"wind_speeds": np.array([np.asarray(estimates["u_eff"])[ws == g][mask[ws == g]].mean() for g in groups])}
    for q in CALIBRATED:
        err = np.asarray(estimates[q], float) - np.asarray(actual[q], float)
        if not np.all(np.isfinite(err[mask])):
            raise ConfigError(q, "non-finite", "finite estimates and actual values")
        out[q] = np.array([err[ws == g][mask[ws == g]].mean() for g in groups])
    order = np.argsort(out["wind_speeds"])
    return {k: v[order] for k, v in out.items()}


def fit_shear_calibration(raw_shear: np.ndarray, actual_shear: np.ndarray) -> dict[str, float]:
    """Gain and phase of one wind speed from steady cases: ``raw_shear`` and ``actual_shear``
    (m, 2) hold per case the mean (delta_v, delta_h) [1/s] of the raw estimate after the offsets
    and of the imposed shear. Least squares of s_raw = a s over the cases with complex
    a = (1/g) exp(-i phi); ``asymmetry`` is the relative size of the part of the general 2x2
    response that a gain and phase cannot represent (|b| / |a| of s_raw = a s + b conj(s),
    fitted when two independent shears are given; 0 otherwise)."""
    r = np.asarray(raw_shear, float) @ np.array([1.0, 1j])
    s = np.asarray(actual_shear, float) @ np.array([1.0, 1j])
    if s.size < 1 or not np.all(np.isfinite(r)) or np.sum(np.abs(s) ** 2) <= 0.0:
        raise ConfigError("shear", "no imposed shear", "at least one steady case with a non-zero shear")
    a = np.vdot(s, r) / np.vdot(s, s)
    asym = 0.0
    design = np.stack([s, np.conj(s)], axis=1)
    if s.size >= 2 and np.linalg.matrix_rank(design) == 2:
        ab = np.linalg.lstsq(design, r, rcond=None)[0]
        asym = float(abs(ab[1]) / abs(ab[0]))
    if abs(a) <= 0:
        raise ConfigError("shear", "zero response", "a raw estimate that responds to the shear")
    return {"gain": float(1.0 / abs(a)), "phase": float(-np.angle(a)), "asymmetry": asym}


def default_calibration_path() -> Path:
    """The packaged calibration of the DTU 10 MW estimator."""
    return Path(str(resources.files("tlac_core.turbines").joinpath("dtu10mw_estimator.toml")))


def load_estimator_config(path: str | Path | None = None) -> EstimatorConfig:
    """Estimator settings and calibration (default: the packaged DTU 10 MW file; none: zero
    offsets if the packaged file does not exist yet)."""
    path = Path(path) if path is not None else default_calibration_path()
    if not path.is_file():
        if path == default_calibration_path():
            return EstimatorConfig()
        raise ConfigError("estimator", str(path), "an existing estimator TOML file")
    return load_toml(EstimatorConfig, path)


def write_estimator_config(config: EstimatorConfig, path: Path, header: str = "") -> None:
    """Write ``config`` as TOML (with an explanatory comment header)."""
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    path.write_text(comment + dump_toml(config), encoding="utf-8")
