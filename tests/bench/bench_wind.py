"""Wind benchmark: the budget of issue 11 for the 36 boxes of the reference set (one field per
case, 4096 x 33 x 33 kept of a 4096 x 64 x 64 domain, dx = U T / nx: one tensor per wind speed),
and the cost of WindField.sample for a runner batch (18 cases x 3 blades x 16 elements).

Budget (2-core machine): 36 boxes generated in <= 90 s, <= 4 GB on disk, peak memory <= 3 GB
during generation and during a closed-loop run of the reference set (in this process and with a
pool of two workers; the memory of the whole process tree is sampled). Sample well under 150 us.
"""

from __future__ import annotations

import math
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import psutil
from _util import peak_rss_mb, timed_run_cases

from tlac_core.config import BoxConfig
from tlac_core.paths import wind_dir
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.runner import DEFAULT_BATCH, run_cases
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.wind import WindField, rotor_average
from tlac_core.wind.boxes import case_boxes
from tlac_core.wind.mann import MannTensor, length_scale_for

HUB_HEIGHT = 119.0
RADIUS = 178.3 / 2


class TreeMemory:
    """Peak of the summed RSS of this process and all its children [MiB], sampled every 50 ms
    (an upper bound: pages shared between processes, e.g. mapped box files, count once each)."""

    def __init__(self):
        self.peak = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        me = psutil.Process()
        while not self._stop.is_set():
            total = 0
            for p in [me, *me.children(recursive=True)]:
                try:
                    total += p.memory_info().rss
                except psutil.Error:
                    pass
            self.peak = max(self.peak, total / 2**20)
            self._stop.wait(0.05)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def _blade_points(n_cases: int, phi: float):
    """(n, 3, 16) rotor-frame points of 3 coned blades at azimuth phi (DESIGN.md 3)."""
    r = np.linspace(4.0, 89.0, 16)
    psi = phi + 2 * np.pi * np.arange(3) / 3
    cone = math.radians(2.5)
    y = -r[None, :] * np.sin(psi)[:, None] * math.cos(cone)
    z = r[None, :] * np.cos(psi)[:, None] * math.cos(cone)
    x = -r[None, :] * math.sin(cone) * np.ones((3, 1))
    return tuple(np.broadcast_to(a, (n_cases, 3, 16)).copy() for a in (x, y, z))


def _closed_loop(cases, setup, cache: Path, label: str, workers: int | None) -> dict:
    store = Store(cache / f"store-{label}")
    with TreeMemory() as mem:
        s, wall = timed_run_cases(cases, setup, store, cache, workers)
    assert s.computed == len(cases)
    print(f"closed loop {label:9s}: {wall:6.1f} s wall for {len(cases)} x 700 s, peak memory of the process "
          f"tree {mem.peak:.0f} MiB (budget <= 3072)", flush=True)
    return {f"closed_loop_{label}_wall_s": wall, f"closed_loop_{label}_peak_tree_mb": mem.peak}


def main() -> dict:
    res: dict = {}
    box = BoxConfig()
    cases = reference_set().cases()
    setup = default_setup()
    print(f"reference box {box.nx} x {box.ny} x {box.nz} kept of {box.nx} x {box.ny_domain} x {box.nz_domain}, "
          f"dx = U T / nx, dy = dz = {box.dy} m; {len(cases)} cases, one field each", flush=True)
    with tempfile.TemporaryDirectory(prefix="tlac-bench-wind-") as tmp:
        cache = Path(tmp)
        with TreeMemory() as mem:
            t0, c0 = time.perf_counter(), time.process_time()
            n = sum(1 for _ in case_boxes(cases, box, HUB_HEIGHT, cache))
            res["generate_36_boxes_s"] = time.perf_counter() - t0
            res["generate_36_boxes_cpu_s"] = time.process_time() - c0
        res["load_average_1min"] = psutil.getloadavg()[0]
        res["peak_rss_generation_mb"] = max(peak_rss_mb(), mem.peak)
        files = list(wind_dir(cache).glob("*.npy"))
        res["disk_gb"] = sum(f.stat().st_size for f in files) / 1e9
        assert n == len(cases) == len(files)
        print(f"{n} boxes generated and cached: {res['generate_36_boxes_s']:.1f} s (budget <= 90 s; "
              f"{res['generate_36_boxes_cpu_s']:.0f} CPU-s over both cores, load average "
              f"{res['load_average_1min']:.1f} of 2 cores), "
              f"{res['disk_gb']:.2f} GB on disk (budget <= 4), peak RSS {res['peak_rss_generation_mb']:.0f} MiB "
              f"(budget <= 3072)", flush=True)
        t0 = time.perf_counter()
        for _ in case_boxes(cases, box, HUB_HEIGHT, cache):
            pass
        res["read_36_boxes_s"] = time.perf_counter() - t0
        print(f"36 boxes found in the cache again: {res['read_36_boxes_s']:.2f} s", flush=True)

        # where the generation time goes (tensor once per wind speed, then per case)
        resolved = box.for_case(12.0, 700.0)
        t0 = time.perf_counter()
        tensor = MannTensor(resolved, length_scale_for(resolved, HUB_HEIGHT))
        res["tensor_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        for s in (11, 12):
            tensor.generate(s)
        res["per_box_s"] = (time.perf_counter() - t0) / 2
        print(f"  tensor (incl. low-k correction and compensation) {res['tensor_s']:.2f} s, "
              f"{tensor.nbytes / 2**20:.0f} MiB; per box {res['per_box_s']:.2f} s", flush=True)
        del tensor

        run_cases(cases[:1], setup, Store(cache / "warm"), cache_dir=cache)  # numba and table caches warm
        res.update(_closed_loop(cases, setup, cache, "local", None))
        res.update(_closed_loop(cases, setup, cache, "process2", 2))

        batch = cases[:DEFAULT_BATCH]
        t0 = time.perf_counter()
        field = WindField.for_cases(batch, box, setup.site, HUB_HEIGHT, cache, 2 * RADIUS)
        res["field_build_s"] = time.perf_counter() - t0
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
          f"(target well under 150); field build of {n} cases from the cache {res['field_build_s']:.2f} s")
    times = np.arange(100.0, 700.0, 0.1)
    t0 = time.perf_counter()
    rotor_average(field, times, RADIUS)
    res["rotor_average_first_s"] = time.perf_counter() - t0
    print(f"rotor_average {n} cases x {times.size} times: {res['rotor_average_first_s']:.2f} s")
    return res
