"""``tlac wind``: generate (or load from the cache) a turbulence box and report its statistics.

Reports sigma_1 (IEC), the realised sigma of u, v, w at the hub point (rotor frame, over the
whole case duration), the box geometry, the time to obtain the box, and the actual rotor-average
statistics (mean U_eff, I_eff, mean and std of delta) after the transient.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from tlac_core.cli._common import number
from tlac_core.cli._output import print_json
from tlac_core.config import BoxConfig, Case, SiteConfig
from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError, field_specs, from_dict
from tlac_core.wind import (
    WindField,
    box_path,
    case_sigma,
    length_scale_for,
    rotor_average,
    summarize,
    unit_box,
)
from tlac_core.wind.boxes import load_cached


def _rotor() -> tuple[float, float]:
    """Hub height and rotor diameter [m] of the packaged turbine definition."""
    from tlac_core.turbine.definition import load_turbine

    t = load_turbine()
    return t.rotor.hub_height, t.rotor_diameter

#: Sample interval of the hub and rotor-average time series [s].
SAMPLE_DT_S = 0.1

_FLAGS = {
    "model": "--model",
    "turbulence_class": "--class",
    "turbine_class": "--turbine-class",
    "wind_speed": "--wind-speed",
    "seed": "--seed",
    "direction_deg": "--direction",
    "duration": "--duration",
    "transient": "--transient",
    "nx": "--nx",
}


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "wind",
        help="generate (or load) a turbulence box and report its statistics",
        description=__doc__.splitlines()[0],
    )
    # values are parsed here, not by argparse, so that errors name the allowed range
    p.add_argument("--class", dest="turbulence_class", default="A",
                   help="IEC turbulence category (A+, A, B, C)")
    p.add_argument("--model", default="NTM", help="IEC turbulence model: NTM (DLC 1.2) or ETM (DLC 1.3)")
    p.add_argument("--wind-speed", default="12", help="mean hub wind speed [m/s]")
    p.add_argument("--seed", default="1", help="turbulence seed (integer)")
    p.add_argument("--direction", default="0",
                   help="wind direction relative to the rotor axis [deg], positive towards +y (left)")
    p.add_argument("--turbine-class", default="I", help="IEC turbine class (I, II, III): V_ref and V_ave")
    p.add_argument("--duration", default="700", help="case duration [s] (the box must cover it)")
    p.add_argument("--transient", default="100",
                   help="initial time left out of the rotor-average statistics [s]")
    p.add_argument("--nx", default=None, help="box points along the wind (default: the reference box, 8192)")
    p.add_argument("--cache-dir", default=None,
                   help="cache directory (default: $TLAC_CACHE_DIR or cached_runs/)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _case(args) -> Case:
    specs = field_specs(Case)
    data = {
        "model": args.model,
        "turbulence_class": args.turbulence_class,
        "turbine_class": args.turbine_class,
        "wind_speed": number("--wind-speed", args.wind_speed, float, allowed=specs["wind_speed"].allowed()),
        "seed": number("--seed", args.seed, int, allowed=specs["seed"].allowed()),
        "direction_deg": number("--direction", args.direction, float, allowed=specs["direction"].allowed(edge=True)),
        "duration": number("--duration", args.duration, float, allowed=specs["duration"].allowed()),
        "transient": number("--transient", args.transient, float, allowed=specs["transient"].allowed()),
    }
    try:
        return from_dict(Case, data)
    except ConfigError as err:
        raise ConfigError(_FLAGS.get(err.field, err.field), err.value, err.allowed) from None


def _box(args) -> BoxConfig:
    if args.nx is None:
        return BoxConfig()
    nx = number("--nx", args.nx, int, allowed=field_specs(BoxConfig)["nx"].allowed())
    try:
        return BoxConfig(nx=nx)
    except ConfigError as err:
        raise ConfigError(_FLAGS.get(err.field, err.field), err.value, err.allowed) from None


def wind_report(case: Case, box: BoxConfig, cache_dir) -> dict:
    """The figures ``tlac wind`` prints, as a dict (SI units; the keys carry them)."""
    hub_height, diameter = _rotor()
    try:
        box.check_covers(case.wind_speed, case.duration, diameter)
    except ConfigError as err:
        allowed = err.allowed.replace("box.nx", "--nx")
        raise ConfigError(_FLAGS.get(err.field, err.field), err.value, allowed) from None
    cache_dir = resolve_cache_dir(cache_dir)
    path = box_path(box, case.seed, hub_height, cache_dir)
    was_cached = load_cached(path, box) is not None  # (a damaged file is dropped and regenerated)
    t0 = time.perf_counter()
    unit = unit_box(box, case.seed, hub_height, cache_dir)
    generation_s = time.perf_counter() - t0
    sigma_1 = case_sigma(case)
    field = WindField(unit[None], box, np.array([0]), [case.wind_speed], [sigma_1], [case.direction],
                      hub_height, SiteConfig().shear_exponent)
    # hub time series: under Taylor's hypothesis the hub at time t sees what the point U t
    # upwind (along the wind) sees at t = 0, so one vectorised call gives the whole series
    times = np.arange(0.0, case.duration + 1e-9, SAMPLE_DT_S)
    back = -case.wind_speed * times
    x, y = back * math.cos(case.direction), back * math.sin(case.direction)
    u, v, w = field.sample(0.0, x[None], y[None], np.zeros((1, times.size)))
    stats = summarize(rotor_average(field, times[times >= case.transient], diameter / 2.0))
    return {
        "model": case.model,
        "turbulence_class": case.turbulence_class,
        "turbine_class": case.turbine_class,
        "wind_speed_mps": case.wind_speed,
        "seed": case.seed,
        "direction_deg": math.degrees(case.direction),
        "duration_s": case.duration,
        "transient_s": case.transient,
        "hub_height_m": hub_height,
        "rotor_diameter_m": diameter,
        "sigma_1_mps": sigma_1,
        "sigma_u_mps": float(u.std()),
        "sigma_v_mps": float(v.std()),
        "sigma_w_mps": float(w.std()),
        "box_shape": [box.nx, box.ny, box.nz],
        "box_spacing_m": [box.dx, box.dy, box.dz],
        "length_scale_m": length_scale_for(box, hub_height),
        "gamma": box.gamma,
        "generation_s": generation_s,
        "from_cache": was_cached,
        "cache_file": str(path),
        "u_eff_mean_mps": float(stats.u_eff_mean[0]),
        "i_eff": float(stats.i_eff[0]),
        "delta_mean_per_s": float(stats.delta_mean[0]),
        "delta_std_per_s": float(stats.delta_std[0]),
    }


def run(args: argparse.Namespace) -> int:
    case, box = _case(args), _box(args)
    r = wind_report(case, box, args.cache_dir)
    if args.json:
        print_json(r)
        return 0
    src = "read from cache" if r["from_cache"] else "generated"
    print(f"{case.label}  class {case.turbulence_class}, turbine class {case.turbine_class}, "
          f"DLC {case.dlc}, hub {r['hub_height_m']:g} m, D {r['rotor_diameter_m']:g} m")
    print(f"box            {box.nx} x {box.ny} x {box.nz} points, "
          f"spacing {box.dx:g} x {box.dy:g} x {box.dz:g} m, L {r['length_scale_m']:g} m, Gamma {box.gamma:g}")
    print(f"               {src} in {r['generation_s']:.2f} s ({r['cache_file']})")
    print(f"sigma_1        {r['sigma_1_mps']:.4f} m/s (IEC {case.model})")
    print(f"hub point      sigma_u {r['sigma_u_mps']:.4f}  sigma_v {r['sigma_v_mps']:.4f}  "
          f"sigma_w {r['sigma_w_mps']:.4f} m/s over {case.duration:g} s")
    print(f"rotor average  U_eff mean {r['u_eff_mean_mps']:.3f} m/s  I_eff {r['i_eff']:.4f}  "
          f"delta mean {r['delta_mean_per_s']:.5f} 1/s  std {r['delta_std_per_s']:.5f} 1/s "
          f"(after {case.transient:g} s)")
    return 0
