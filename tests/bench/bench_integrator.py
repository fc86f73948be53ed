"""The time loop with Heun's second order (the default) against Kutta's third order (the default
before) and the classical RK4, side by side.

One batch of the 18 first reference cases over their full 700 s, baseline, run once per scheme
in one process (in threads that take turns): the loops advance in alternation, a chunk of 200 steps
(the engine's progress interval) each, and each chunk's CPU time (``time.thread_time``) is its
own loop's. On a shared machine whose speed drifts within seconds, whole runs of the two,
even alternated, differ by more than the gain; chunks a tenth of a second apart see the same
machine. Printed: each loop's CPU seconds, its ratio to the first's, and the median ratio of
their chunk pairs.
The batch's set-up (kernel loads, the initial conditions) and its rotor average are not timed.
Boxes come from ``$TLAC_CACHE_DIR`` (built on first use).
"""

from __future__ import annotations

import statistics
import threading
import time

from tlac_core.config import SimulationConfig
from tlac_core.paths import resolve_cache_dir
from tlac_core.simulation.cases import reference_set
from tlac_core.simulation.runner import run_batch
from tlac_core.simulation.setup import default_setup

N_CASES = 18
KINDS = ("heun", "rk3", "rk4")


def alternated(setups: list, cases, cache) -> list[list[float]]:
    """CPU seconds of each chunk of each setup's run, the runs taking turns chunk by chunk."""
    cond = threading.Condition()
    n = len(setups)
    state = {"turn": 0, "done": [False] * n}

    def next_turn(i: int) -> int:  # the next loop still running after loop i (i itself if none)
        return next((k % n for k in range(i + 1, i + n + 1) if not state["done"][k % n]), i)
    chunks: list[list[float]] = [[] for _ in setups]
    errors: list[BaseException] = []

    def run(i: int) -> None:
        start = [None]

        def progress(k: int, n: int) -> None:  # a chunk ended: pass the turn, wait for it back
            if start[0] is not None:
                chunks[i].append(time.thread_time() - start[0])
            with cond:
                state["turn"] = next_turn(i)
                cond.notify_all()
                cond.wait_for(lambda: state["turn"] == i)
            start[0] = time.thread_time()

        try:
            with cond:
                cond.wait_for(lambda: state["turn"] == i)
            run_batch(setups[i], cases, cache, progress=progress)
        except BaseException as exc:  # reported by the caller
            errors.append(exc)
        finally:
            with cond:
                state["done"][i] = True
                state["turn"] = next_turn(i)
                cond.notify_all()

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(setups))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return chunks


def main() -> dict:
    cache = resolve_cache_dir(None)
    cases = reference_set().cases()[:N_CASES]
    raw = default_setup().estimator.replace(calibrate=False)  # the calibration is the default integrator's
    setups = [default_setup(sim=SimulationConfig(integrator=k), estimator=raw) for k in KINDS]
    for s in setups:  # kernels compiled and loaded, boxes built (not timed)
        run_batch(s, cases[:1], cache)
    chunks = alternated(setups, cases, cache)
    total = [sum(c) for c in chunks]
    n_pairs = min(len(c) for c in chunks)
    print(f"{N_CASES} cases x {cases[0].duration:g} s, the compiled loop's CPU time in {n_pairs} alternated chunks:")
    out = {"cpu_s": dict(zip(KINDS, total, strict=True))}
    for k, t in zip(KINDS, total, strict=True):
        print(f"  {k}: {t:.2f} CPU-s")
    for j in range(1, len(KINDS)):
        pairs = [a / b for a, b in zip(chunks[0][:n_pairs], chunks[j][:n_pairs], strict=True)]
        ratio, median = total[0] / total[j], statistics.median(pairs)
        print(f"  {KINDS[0]} / {KINDS[j]}: {ratio:.3f} (chunk pairs: median {median:.3f}, "
              f"{min(pairs):.3f}-{max(pairs):.3f})")
        out[f"{KINDS[0]}/{KINDS[j]}"] = {"ratio": ratio, "chunk_ratio_median": median}
    return out
