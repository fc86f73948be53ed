"""Calibration of the wind-condition estimator: constant offsets per wind speed.

The thrust balance leaves out gravity, centrifugal and inertial blade loads, the cone and the
tilt, and dynamic effects; each biases the estimates by an amount that depends mainly on the
operating point. The calibration is the mean estimation error (estimate minus the field's actual
rotor average) per mean wind speed, fitted on calibration runs and subtracted online, with the
offsets interpolated in the (filtered) estimated wind speed.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from tlac_core.schema import ConfigError, Params, dump_toml, load_toml, param

__all__ = ["EstimatorConfig", "fit_offsets", "load_estimator_config", "write_estimator_config",
           "default_calibration_path", "CALIBRATED"]

#: The calibrated quantities, in this order.
CALIBRATED = ("u_eff", "delta_v", "delta_h")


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

    def _check(self) -> None:
        n = len(self.wind_speeds)
        for name in ("offset_u_eff", "offset_delta_v", "offset_delta_h"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per wind speed)")
        if n < 1 or np.any(np.diff(self.wind_speeds) <= 0):
            raise ConfigError("wind_speeds", self.wind_speeds, "at least one, strictly increasing")

    def offsets(self, wind_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(U_eff, delta_v, delta_h) offsets at ``wind_speed`` [m/s]; zero when not calibrating."""
        if not self.calibrate:
            z = np.zeros_like(np.asarray(wind_speed, float))
            return z, z, z
        return tuple(np.interp(wind_speed, self.wind_speeds, getattr(self, f"offset_{q}")) for q in CALIBRATED)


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
