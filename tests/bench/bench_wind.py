"""Wind benchmark: generation of the 6 seed boxes of the reference geometry, memory, and the
cost of WindField.sample for the reference batch (36 cases x 3 blades x 16 elements).

Targets on the 2-core machine: 6 boxes in <= 15 s, peak memory <= 2 GB (generation),
sample well under 150 us per call.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np
from _util import peak_rss_mb

from tlac_core.config import BoxConfig
from tlac_core.wind import WindField, iec, rotor_average, unit_boxes
from tlac_core.wind.mann import MannTensor, length_scale_for

HUB_HEIGHT = 119.0
RADIUS = 178.3 / 2
SEEDS = (1, 2, 3, 4, 5, 6)


def _reference_batch():
    """The 36 reference cases: NTM/ETM x 10/12/14 m/s x 6 seeds, directions -8/0/+8 two seeds each."""
    rows = [(m, v, s, d) for m in ("NTM", "ETM") for v in (10.0, 12.0, 14.0)
            for s, d in zip(SEEDS, (-8, -8, 0, 0, 8, 8), strict=True)]
    box_index = np.array([SEEDS.index(s) for _, _, s, _ in rows])
    speed = np.array([v for _, v, _, _ in rows])
    sigma = np.array([iec.sigma_1(m, v) for m, v, _, _ in rows])
    theta = np.radians([d for *_, d in rows])
    return box_index, speed, sigma, theta


def _blade_points(n_cases: int, phi: float):
    """(n, 3, 16) rotor-frame points of 3 coned blades at azimuth phi (DESIGN.md 3)."""
    r = np.linspace(4.0, 89.0, 16)
    psi = phi + 2 * np.pi * np.arange(3) / 3
    cone = math.radians(2.5)
    y = -r[None, :] * np.sin(psi)[:, None] * math.cos(cone)
    z = r[None, :] * np.cos(psi)[:, None] * math.cos(cone)
    x = -r[None, :] * math.sin(cone) * np.ones((3, 1))
    return tuple(np.broadcast_to(a, (n_cases, 3, 16)).copy() for a in (x, y, z))


def main() -> dict:
    res: dict = {}
    box = BoxConfig()
    print(f"reference box {box.nx} x {box.ny} x {box.nz}, spacing {box.dx} x {box.dy} x {box.dz} m")
    with tempfile.TemporaryDirectory(prefix="tlac-bench-wind-") as tmp:
        cache = Path(tmp)
        t0 = time.perf_counter()
        stack = unit_boxes(box, SEEDS, HUB_HEIGHT, cache)
        res["generate_6_boxes_s"] = time.perf_counter() - t0
        res["boxes_per_s"] = len(SEEDS) / res["generate_6_boxes_s"]
        res["peak_rss_generation_mb"] = peak_rss_mb()
        print(f"6 boxes generated and cached: {res['generate_6_boxes_s']:.2f} s "
              f"({res['boxes_per_s']:.2f} boxes/s; target <= 15 s), "
              f"peak RSS {res['peak_rss_generation_mb']:.0f} MiB (target <= 2048)")
        t0 = time.perf_counter()
        again = unit_boxes(box, SEEDS, HUB_HEIGHT, cache, out=stack)
        res["read_6_boxes_s"] = time.perf_counter() - t0
        print(f"6 boxes read back from the cache: {res['read_6_boxes_s']:.2f} s")
        del again

    # where the generation time goes (tensor once, then per seed)
    t0 = time.perf_counter()
    tensor = MannTensor(box, length_scale_for(box, HUB_HEIGHT))
    res["tensor_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    for s in (11, 12):
        tensor.generate(s)
    res["per_seed_s"] = (time.perf_counter() - t0) / 2
    print(f"  tensor (incl. low-k correction) {res['tensor_s']:.2f} s, {tensor.nbytes / 2**20:.0f} MiB; "
          f"per seed {res['per_seed_s']:.2f} s")
    del tensor

    box_index, speed, sigma, theta = _reference_batch()
    t0 = time.perf_counter()
    field = WindField(stack, box, box_index, speed, sigma, theta, HUB_HEIGHT, 0.2)
    res["field_build_s"] = time.perf_counter() - t0
    del stack
    n = field.n_cases
    omega, dt = 9.6 * 2 * math.pi / 60, 0.05
    pts = [_blade_points(n, omega * dt * k) for k in range(64)]
    for k in range(200):  # warm up caches and the work buffers
        field.sample(k * dt, *pts[k % 64])
    best = []
    for _rep in range(5):
        calls = 2000
        t0 = time.perf_counter()
        for k in range(calls):
            field.sample(100.0 + k * dt, *pts[k % 64])
        best.append((time.perf_counter() - t0) / calls)
    res["sample_us_per_call"] = min(best) * 1e6
    res["sample_us_per_call_median"] = float(np.median(best)) * 1e6
    res["sample_points"] = n * 3 * 16
    print(f"WindField.sample, {res['sample_points']} points x 3 components: "
          f"{res['sample_us_per_call']:.1f} us/call best, {res['sample_us_per_call_median']:.1f} median "
          f"(target well under 150); field build {res['field_build_s']:.2f} s")
    times = np.arange(100.0, 700.0, 0.1)
    t0 = time.perf_counter()
    rotor_average(field, times, RADIUS)
    res["rotor_average_first_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    rotor_average(field, times, RADIUS)
    res["rotor_average_cached_s"] = time.perf_counter() - t0
    print(f"rotor_average 36 cases x {times.size} times: {res['rotor_average_first_s']:.2f} s first "
          f"(plane fits), {res['rotor_average_cached_s']:.3f} s after")
    res["peak_rss_total_mb"] = peak_rss_mb()
    print(f"peak RSS with the field of 36 cases: {res['peak_rss_total_mb']:.0f} MiB")
    return res
