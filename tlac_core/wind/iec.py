"""IEC 61400-1 (ed. 3/4) turbulence and wind-profile formulas.

All speeds in m/s, heights and lengths in m. The constants come from
:data:`tlac_core.config.TURBULENCE_CLASSES` (I_ref) and :data:`tlac_core.config.TURBINE_CLASSES`
(V_ref); the formulas are those of DESIGN.md 4.1 and notes/turbulence.md 1.
Bad input raises :class:`~tlac_core.schema.ConfigError` naming the field and the allowed values.
"""

from __future__ import annotations

import math

import numpy as np

from tlac_core.config import TURBINE_CLASSES, TURBULENCE_CLASSES, TURBULENCE_MODELS, Case
from tlac_core.schema import ConfigError

__all__ = [
    "ETM_C",
    "NTM_B",
    "reference_intensity",
    "reference_wind_speed",
    "average_wind_speed",
    "ntm_sigma",
    "etm_sigma",
    "sigma_1",
    "case_sigma",
    "turbulence_scale_parameter",
    "mann_length_scale",
    "profile_factor",
    "wind_profile",
]

#: ETM constant c [m/s] (ed. 3 6.3.2.3).
ETM_C = 2.0
#: NTM offset b [m/s] in sigma_1 = I_ref (0.75 V + b).
NTM_B = 5.6


def _choices(mapping) -> str:
    return "one of " + ", ".join(repr(k) for k in mapping)


def reference_intensity(turbulence_class: str) -> float:
    """I_ref [-], the expected turbulence intensity at 15 m/s, of an IEC turbulence category."""
    try:
        return TURBULENCE_CLASSES[turbulence_class]
    except (KeyError, TypeError):
        raise ConfigError("turbulence_class", turbulence_class, _choices(TURBULENCE_CLASSES)) from None


def reference_wind_speed(turbine_class: str) -> float:
    """V_ref [m/s] of an IEC turbine class."""
    try:
        return TURBINE_CLASSES[turbine_class]
    except (KeyError, TypeError):
        raise ConfigError("turbine_class", turbine_class, _choices(TURBINE_CLASSES)) from None


def average_wind_speed(turbine_class: str) -> float:
    """V_ave = 0.2 V_ref [m/s], the annual average wind speed at hub height."""
    return 0.2 * reference_wind_speed(turbine_class)


def _check_speed(wind_speed, field: str = "wind_speed") -> np.ndarray:
    v = np.asarray(wind_speed, dtype=float)
    if v.size == 0 or not np.all(np.isfinite(v)) or np.any(v <= 0.0):
        raise ConfigError(field, wind_speed, "a finite number > 0 m/s")
    return v


def _out(v: np.ndarray):
    return float(v) if v.ndim == 0 else v


def ntm_sigma(wind_speed, turbulence_class: str = "A"):
    """Normal turbulence model: sigma_1 = I_ref (0.75 V_hub + 5.6 m/s) [m/s].

    ``wind_speed`` [m/s] is the hub-height mean, scalar or array (result has its shape)."""
    v = _check_speed(wind_speed)
    return _out(reference_intensity(turbulence_class) * (0.75 * v + NTM_B))


def etm_sigma(wind_speed, turbulence_class: str = "A", turbine_class: str = "I"):
    """Extreme turbulence model: sigma_1 = c I_ref (0.072 (V_ave/c + 3)(V_hub/c - 4) + 10) [m/s],
    c = 2 m/s; V_ave [m/s] follows the turbine class."""
    v = _check_speed(wind_speed)
    c, i_ref, v_ave = ETM_C, reference_intensity(turbulence_class), average_wind_speed(turbine_class)
    return _out(c * i_ref * (0.072 * (v_ave / c + 3.0) * (v / c - 4.0) + 10.0))


def sigma_1(model: str, wind_speed, turbulence_class: str = "A", turbine_class: str = "I"):
    """Hub-height longitudinal standard deviation sigma_1 [m/s] of the IEC model ``model``
    ('NTM' or 'ETM') at mean hub wind ``wind_speed`` [m/s]."""
    if model == "NTM":
        reference_wind_speed(turbine_class)  # validate even though NTM does not use it
        return ntm_sigma(wind_speed, turbulence_class)
    if model == "ETM":
        return etm_sigma(wind_speed, turbulence_class, turbine_class)
    raise ConfigError("model", model, "one of " + ", ".join(repr(m) for m in TURBULENCE_MODELS))


def case_sigma(case: Case) -> float:
    """sigma_1 [m/s] of a :class:`~tlac_core.config.Case`."""
    return sigma_1(case.model, case.wind_speed, case.turbulence_class, case.turbine_class)


def _check_height(hub_height: float) -> float:
    if isinstance(hub_height, bool) or not isinstance(hub_height, (int, float, np.floating, np.integer)) \
            or not math.isfinite(hub_height) or hub_height <= 0.0:
        raise ConfigError("hub_height", hub_height, "a finite number > 0 m")
    return float(hub_height)


def turbulence_scale_parameter(hub_height: float) -> float:
    """Longitudinal turbulence scale parameter Lambda_1 [m]: 0.7 z_hub up to 60 m, else 42 m."""
    z = _check_height(hub_height)
    return 0.7 * z if z <= 60.0 else 42.0


def mann_length_scale(hub_height: float) -> float:
    """IEC Mann length scale L = 0.8 Lambda_1 [m] (ed. 3 B.2 / ed. 4 C.2); 33.6 m above 60 m."""
    return 0.8 * turbulence_scale_parameter(hub_height)


def profile_factor(z, hub_height: float, exponent: float = 0.2):
    """Normal wind profile shape (z / z_hub)^alpha [-] at heights ``z`` [m] above ground.

    Heights at or below the ground give 0 (no negative base to the power law)."""
    zh = _check_height(hub_height)
    if not math.isfinite(exponent) or exponent < 0.0:
        raise ConfigError("shear_exponent", exponent, "a finite number >= 0")
    ratio = np.maximum(np.asarray(z, dtype=float) / zh, 0.0)
    return _out(ratio**exponent)


def wind_profile(z, hub_height: float, wind_speed, exponent: float = 0.2):
    """Normal wind profile V(z) = V_hub (z / z_hub)^alpha [m/s] at heights ``z`` [m] above ground."""
    v = _check_speed(wind_speed)
    return _out(v * np.asarray(profile_factor(z, hub_height, exponent)))
