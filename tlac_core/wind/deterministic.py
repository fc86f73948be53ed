"""Deterministic inflows: steady wind with linear shears, and the IEC 61400-1 events EOG and EWS.

Every deterministic inflow of a case is, in the wind frame (y_w lateral, positive to the left
seen from upwind; z up, both relative to the hub) at time t:

    u(y_w, z, t) = U (1 + z / z_hub)^alpha + g(t) + delta_v(t) z + delta_h(t) y_w

with the hub mean U [m/s], the power-law exponent alpha [-], a uniform offset g [m/s] (the
gust) and the linear shears delta_v, delta_h [1/s]; the turbulence of such a case is zero. The
models (IEC 61400-1 ed. 3, 2005, section 6.3):

- ``steady``: g = 0, constant delta_v and delta_h (the issue's u = U + delta_h y + delta_v z,
  with alpha = 0 unless a power-law profile is asked for).
- ``EOG``, extreme operating gust (6.3.2.2, eq. 17 and 18), on the normal wind profile:
  V_gust = min(1.35 (V_e1 - V_hub), 3.3 sigma_1 / (1 + 0.1 D / Lambda_1)), and for 0 <= t <= T
  g(t) = -0.37 V_gust sin(3 pi t / T) (1 - cos(2 pi t / T)), T = 10.5 s; zero outside.
  V_e1 = 0.8 V_e50, V_e50 = 1.4 V_ref (6.3.2.1, eq. 14 and 15); sigma_1 of the NTM (6.3.1.3).
- ``EWS``, extreme wind shear (6.3.2.6, eq. 25 vertical and 26 horizontal), on the normal wind
  profile: for 0 <= t <= T the transient shear
  delta(t) = +/- (2.5 m/s + 0.2 beta sigma_1 (D / Lambda_1)^(1/4)) (1 - cos(2 pi t / T)) / D,
  beta = 6.4, T = 12 s, added to delta_v (vertical, (z - z_hub) / D in the standard) or delta_h
  (horizontal, y / D); zero outside.

D is the rotor diameter [m], Lambda_1 the turbulence scale parameter of the hub height (42 m
above 60 m). Times t are measured from the event start (``Case.event_start``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tlac_core.config import DETERMINISTIC_MODELS, EOG_PERIOD, EWS_PERIOD, Case
from tlac_core.schema import ConfigError
from tlac_core.wind import iec

__all__ = ["EOG_PERIOD", "EWS_PERIOD", "EWS_BETA", "extreme_wind_speeds", "eog_gust_amplitude", "eog_offset",
           "ews_amplitude", "ews_shear", "deterministic_table", "deterministic_terms", "N_TERMS"]

# The sampling kernel evaluates the same terms compiled (tlac_core.wind.field._case_terms: kept in
# that file because numba's on-disk cache does not notice changes to functions of other modules).

#: EWS parameter beta [-] (6.3.2.6).
EWS_BETA = 6.4

# columns of the per-case table the sampling kernel reads (see deterministic_table)
ALPHA, DELTA_V, DELTA_H, KIND, START, PERIOD, GUST, EWS_V, EWS_H = range(9)
N_TERMS = 9
_KINDS = {"steady": 0, "EOG": 1, "EWS": 2}


def extreme_wind_speeds(turbine_class: str) -> tuple[float, float]:
    """(V_e50, V_e1) [m/s]: the 50-year and 1-year extreme 3-s gusts at hub height,
    V_e50 = 1.4 V_ref and V_e1 = 0.8 V_e50 (IEC 61400-1 ed. 3 eq. 14, 15)."""
    v_e50 = 1.4 * iec.reference_wind_speed(turbine_class)
    return v_e50, 0.8 * v_e50


def eog_gust_amplitude(wind_speed: float, rotor_diameter: float, hub_height: float, turbulence_class: str = "A",
                       turbine_class: str = "I") -> float:
    """EOG gust magnitude V_gust [m/s] at hub wind ``wind_speed`` [m/s] for a rotor of
    ``rotor_diameter`` D [m] at ``hub_height`` [m]: min(1.35 (V_e1 - V_hub),
    3.3 sigma_1 / (1 + 0.1 D / Lambda_1)) with sigma_1 of the NTM (IEC 61400-1 ed. 3 eq. 17)."""
    _, v_e1 = extreme_wind_speeds(turbine_class)
    sigma = iec.ntm_sigma(wind_speed, turbulence_class)
    lam = iec.turbulence_scale_parameter(hub_height)
    return float(min(1.35 * (v_e1 - wind_speed), 3.3 * sigma / (1.0 + 0.1 * rotor_diameter / lam)))


def eog_offset(t, gust: float, period: float = EOG_PERIOD) -> np.ndarray:
    """EOG change of the wind speed g(t) [m/s] at times ``t`` [s] from the event start:
    -0.37 V_gust sin(3 pi t / T)(1 - cos(2 pi t / T)) inside [0, T], else 0 (eq. 18)."""
    t = np.asarray(t, float)
    inside = (t >= 0.0) & (t <= period)
    g = -0.37 * gust * np.sin(3.0 * np.pi * t / period) * (1.0 - np.cos(2.0 * np.pi * t / period))
    return np.where(inside, g, 0.0)


def ews_amplitude(wind_speed: float, rotor_diameter: float, hub_height: float, turbulence_class: str = "A") -> float:
    """EWS shear amplitude A [1/s]: (2.5 m/s + 0.2 beta sigma_1 (D / Lambda_1)^(1/4)) / D, so that
    the transient shear is A (1 - cos(2 pi t / T)), at most 2 A at t = T/2 (eq. 25, 26)."""
    sigma = iec.ntm_sigma(wind_speed, turbulence_class)
    lam = iec.turbulence_scale_parameter(hub_height)
    return float((2.5 + 0.2 * EWS_BETA * sigma * (rotor_diameter / lam) ** 0.25) / rotor_diameter)


def ews_shear(t, amplitude: float, period: float = EWS_PERIOD) -> np.ndarray:
    """EWS transient shear [1/s] at times ``t`` [s] from the event start: A (1 - cos(2 pi t / T))
    inside [0, T], else 0."""
    t = np.asarray(t, float)
    inside = (t >= 0.0) & (t <= period)
    return np.where(inside, amplitude * (1.0 - np.cos(2.0 * np.pi * t / period)), 0.0)


def deterministic_table(cases: Sequence[Case], site_exponent: float, rotor_diameter: float,
                        hub_height: float) -> np.ndarray:
    """Per-case parameters (n, N_TERMS) of the inflow formula of this module: alpha, constant
    delta_v and delta_h [1/s], event kind (0 none/steady, 1 EOG, 2 EWS), event start [s] and
    duration T [s], EOG V_gust [m/s], EWS amplitudes on delta_v and delta_h [1/s] (signed).

    Turbulent cases (NTM, ETM) get the site exponent ``site_exponent`` and no other term."""
    out = np.zeros((len(cases), N_TERMS))
    for i, c in enumerate(cases):
        out[i, ALPHA] = site_exponent
        if c.model not in DETERMINISTIC_MODELS:
            continue
        out[i, KIND] = _KINDS[c.model]
        if c.model == "steady":
            out[i, ALPHA] = c.shear_exponent  # resolved to 0 by Case when not given
            out[i, DELTA_V], out[i, DELTA_H] = c.vertical_shear, c.horizontal_shear
            continue
        if c.shear_exponent is not None:
            out[i, ALPHA] = c.shear_exponent
        out[i, START] = c.event_start
        if c.model == "EOG":
            out[i, PERIOD] = EOG_PERIOD
            out[i, GUST] = eog_gust_amplitude(c.wind_speed, rotor_diameter, hub_height, c.turbulence_class,
                                              c.turbine_class)
        else:
            out[i, PERIOD] = EWS_PERIOD
            amp = ews_amplitude(c.wind_speed, rotor_diameter, hub_height, c.turbulence_class)
            sign = 1.0 if c.ews_shear.endswith("+") else -1.0
            out[i, EWS_V if c.ews_shear.startswith("vertical") else EWS_H] = sign * amp
    if not np.all(np.isfinite(out)):
        raise ConfigError("cases", "non-finite deterministic inflow", "finite case parameters")
    return out


def deterministic_terms(table: np.ndarray, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(g, delta_v, delta_h) arrays (n_cases, n_times) of ``table`` at ``times`` [s] (1-d)."""
    t = np.asarray(times, float)
    tau = t[None, :] - table[:, START, None]
    period = np.where(table[:, PERIOD] > 0, table[:, PERIOD], 1.0)[:, None]
    on = (table[:, KIND, None] > 0.5) & (tau >= 0.0) & (tau <= period)
    c = np.where(on, 1.0 - np.cos(2.0 * np.pi * tau / period), 0.0)
    g = -0.37 * table[:, GUST, None] * np.sin(3.0 * np.pi * tau / period) * c
    dv = table[:, DELTA_V, None] + table[:, EWS_V, None] * c
    dh = table[:, DELTA_H, None] + table[:, EWS_H, None] * c
    return g, dv, dh
