"""``tlac wind``: generate (or load from the cache) the turbulence box of a case and report its statistics.

Reports sigma_1 (IEC), the realised sigma of u, v, w at the hub point (rotor frame, over the
whole case duration), the box geometry, the time to obtain the box, and the actual rotor-average
statistics (mean U_eff, I_eff, mean and std of delta) after the transient. With ``--probe Y,Z``
(repeatable) and ``--csv FILE`` it also writes the inflow at those rotor-plane points.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from tlac_core.cli._common import number
from tlac_core.cli._output import print_json
from tlac_core.config import BoxConfig, Case, SiteConfig
from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError, field_specs, from_dict

if TYPE_CHECKING:
    from tlac_core.wind import WindField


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
    "dt": "--dt",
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
    p.add_argument("--nx", default=None,
                   help="box points along the wind (default: the reference box, 4096; dx = U T / nx)")
    p.add_argument("--probe", action="append", default=None, metavar="Y,Z",
                   help="rotor-plane point [m] from the hub centre, y left seen from upwind, z up "
                        "(repeatable; needs --csv)")
    p.add_argument("--csv", default=None, metavar="FILE",
                   help="write time_s, then u_mps_K, v_mps_K, w_mps_K of the K-th probe (rotor frame, mean "
                        "wind and shear included) per time step")
    p.add_argument("--dt", default=str(SAMPLE_DT_S), help="time step of the probe series [s]")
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


def wind_report(case: Case, box: BoxConfig, cache_dir, field_out: list | None = None) -> dict:
    """The figures ``tlac wind`` prints, as a dict (SI units; the keys carry them). The box is the
    case's own (seed rule :func:`~tlac_core.wind.boxes.case_seed`); ``field_out``, a list, gets
    the case's :class:`WindField` appended."""
    # imported here: every `tlac` command builds this module's parser, and these pull in scipy.fft
    from tlac_core.wind import WindField, box_path, case_sigma, length_scale_for, rotor_average, summarize, unit_box
    from tlac_core.wind.boxes import case_seed, load_cached

    hub_height, diameter = _rotor()
    try:
        box.check_covers(case.wind_speed, case.duration, diameter)
    except ConfigError as err:
        allowed = err.allowed.replace("box.nx", "--nx")
        raise ConfigError(_FLAGS.get(err.field, err.field), err.value, allowed) from None
    cache_dir = resolve_cache_dir(cache_dir)
    box = box.for_case(case.wind_speed, case.duration)
    seed = case_seed(case)
    path = box_path(box, seed, hub_height, cache_dir)
    was_cached = load_cached(path, box) is not None  # (a damaged file is dropped and regenerated)
    t0 = time.perf_counter()
    unit = unit_box(box, seed, hub_height, cache_dir)
    generation_s = time.perf_counter() - t0
    sigma_1 = case_sigma(case)
    field = WindField(unit[None], box, np.array([0]), [case.wind_speed], [sigma_1], [case.direction],
                      hub_height, SiteConfig().shear_exponent)
    if field_out is not None:
        field_out.append(field)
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
        "box_domain": [box.nx, box.ny_domain, box.nz_domain],
        "high_frequency_compensation": box.high_frequency_compensation,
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


def parse_probes(texts) -> np.ndarray:
    """``--probe`` values 'Y,Z' [m] -> array (K, 2); a malformed one raises ConfigError."""
    out = []
    for text in texts:
        parts = str(text).split(",")
        try:
            y, z = (float(p) for p in parts) if len(parts) == 2 else (math.nan, math.nan)
        except ValueError:
            y = z = math.nan
        if not (math.isfinite(y) and math.isfinite(z)):
            raise ConfigError("--probe", text, "Y,Z: two finite numbers [m] separated by a comma, e.g. 0,-60")
        out.append((y, z))
    return np.array(out, dtype=float).reshape(-1, 2)


def check_probes(probes: np.ndarray, box: BoxConfig, direction: float, texts) -> None:
    """Probes must lie in the box window around the hub (the sampler would clamp outside it);
    ``direction`` [rad] of the wind turns the rotor plane in the box."""
    half_y, half_z = box.width_y / 2.0, box.height_z / 2.0
    lateral = np.abs(probes[:, 0] * math.cos(direction))  # wind-frame y at x = 0
    for (_, z), lat, text in zip(probes, lateral, texts, strict=True):
        if lat > half_y + 1e-9 or abs(z) > half_z + 1e-9:
            raise ConfigError("--probe", text, f"a point inside the box: |Y| <= {half_y:g} m and |Z| <= {half_z:g} m "
                                               "from the hub")


def probe_series(field: WindField, probes: np.ndarray, duration: float, dt: float) -> np.ndarray:
    """Columns time_s, then u, v, w [m/s] (rotor frame) of each probe: array (n_times, 1 + 3 K)."""
    times = np.arange(0.0, duration + 1e-9, dt)
    k = probes.shape[0]
    cols = [times]
    ys = np.broadcast_to(probes[:, 0], (1, k)).copy()
    zs = np.broadcast_to(probes[:, 1], (1, k)).copy()
    xs = np.zeros((1, k))
    series = np.empty((times.size, 3, k))
    for i, t in enumerate(times):
        u, v, w = field.sample(t, xs, ys, zs)
        series[i] = (u[0], v[0], w[0])
    cols.extend(series[:, c, j] for j in range(k) for c in range(3))
    return np.column_stack(cols)


def write_probe_csv(path: Path, table: np.ndarray) -> None:
    k = (table.shape[1] - 1) // 3
    header = ",".join(["time_s"] + [f"{c}_mps_{j + 1}" for j in range(k) for c in ("u", "v", "w")])
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt=["%.4f"] + ["%.6f"] * (3 * k))


def run(args: argparse.Namespace) -> int:
    case, box = _case(args), _box(args)
    probes = None
    if args.probe is not None or args.csv is not None:
        if args.probe is None:
            raise ConfigError("--csv", args.csv, "together with at least one --probe Y,Z")
        if args.csv is None:
            raise ConfigError("--probe", args.probe[0], "together with --csv FILE")
        probes = parse_probes(args.probe)
        dt = number("--dt", args.dt, float, lo=0.001, hi=10.0)
        if not Path(args.csv).resolve().parent.is_dir():
            raise ConfigError("--csv", args.csv, "a file in an existing directory")
        check_probes(probes, box, case.direction, args.probe)
    fields: list[WindField] = []
    r = wind_report(case, box, args.cache_dir, fields)
    if probes is not None:
        write_probe_csv(Path(args.csv), probe_series(fields[0], probes, case.duration, dt))
    if args.json:
        print_json(r)
        return 0
    src = "read from cache" if r["from_cache"] else "generated"
    nx, ny, nz = r["box_shape"]
    dx, dy, dz = r["box_spacing_m"]
    print(f"{case.label}  class {case.turbulence_class}, turbine class {case.turbine_class}, "
          f"DLC {case.dlc}, hub {r['hub_height_m']:g} m, D {r['rotor_diameter_m']:g} m")
    print(f"box            {nx} x {ny} x {nz} points (lateral domain {r['box_domain'][1]} x {r['box_domain'][2]}), "
          f"spacing {dx:.4g} x {dy:g} x {dz:g} m, L {r['length_scale_m']:g} m, Gamma {box.gamma:g}, "
          f"HFC {'on' if r['high_frequency_compensation'] else 'off'}")
    print(f"               {src} in {r['generation_s']:.2f} s ({r['cache_file']})")
    print(f"sigma_1        {r['sigma_1_mps']:.4f} m/s (IEC {case.model})")
    print(f"hub point      sigma_u {r['sigma_u_mps']:.4f}  sigma_v {r['sigma_v_mps']:.4f}  "
          f"sigma_w {r['sigma_w_mps']:.4f} m/s over {case.duration:g} s")
    print(f"rotor average  U_eff mean {r['u_eff_mean_mps']:.3f} m/s  I_eff {r['i_eff']:.4f}  "
          f"delta mean {r['delta_mean_per_s']:.5f} 1/s  std {r['delta_std_per_s']:.5f} 1/s "
          f"(after {case.transient:g} s)")
    if probes is not None:
        print(f"probes         {len(probes)} point(s) written to {args.csv}")
    return 0
