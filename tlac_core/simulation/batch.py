"""One batch of cases through the time loop: :func:`run_batch` (the runner's task runs it).

It builds the model, the batch's wind field, initial conditions and stages from a setup and runs
:func:`tlac_core.simulation.engine.simulate`; a TLAC batch with its baseline runs' checkpoints
resumes from them (tlac_core/simulation/warm_start.py), each group of cases that resume at one
step in a loop of its own.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import numpy as np

from tlac_core.config import Case
from tlac_core.paths import resolve_cache_dir
from tlac_core.schema import ConfigError
from tlac_core.simulation import warm_start
from tlac_core.simulation.engine import simulate
from tlac_core.simulation.initial import initial_conditions
from tlac_core.simulation.result import SimulationResult
from tlac_core.simulation.setup import Setup
from tlac_core.wind.field import WindField

__all__ = ["run_batch"]


def run_batch(setup: Setup, cases: Sequence[Case], cache_dir: str | os.PathLike | None = None,
              progress: Callable[[int, int], None] | None = None,
              setups: Sequence[Setup] | None = None, capture: bool = False,
              warm: tuple[list[dict], Callable[[int], dict | None]] | None = None) -> SimulationResult:
    """Simulate ``cases`` together (one batch, one time loop). All must share a duration. With
    ``setups`` (one per case, all of ``setup``'s batch key) case ``i`` runs with ``setups[i]``.
    Warm starts (tlac_core/simulation/warm_start.py): ``capture`` keeps a baseline batch's
    checkpoints; ``warm`` (each case's checkpoints, a function giving case ``i``'s stored baseline
    channels or None) resumes a TLAC batch from them, each group of cases that resume at one step
    in a loop of its own."""
    cases = list(cases)
    durations = {c.duration for c in cases}
    if len(durations) != 1:
        raise ConfigError("duration", sorted(durations), "one duration per batch")
    cache = resolve_cache_dir(cache_dir)
    model = setup.model()
    x0, q0 = initial_conditions(model, setup.controller, [c.wind_speed for c in cases], setup.strategy,
                                cache_dir=cache)

    def run(idx, resume=None, step_progress=progress):
        sub = [cases[i] for i in idx]
        field_ = WindField.for_cases(sub, setup.box, setup.site, setup.turbine.rotor.hub_height, cache,
                                     setup.turbine.rotor_diameter)
        stages = setup.stages(model, sub, cache) if setups is None else setup.batch_stages(
            model, sub, [setups[i] for i in idx], cache)
        return simulate(model, field_, stages, setup.sim, cases[0].duration, x0[idx], q0[idx], step_progress,
                        compiled=setup.compiled_stages, capture=capture, warm=resume)

    everyone = np.arange(len(cases))
    if warm is None:
        return run(everyone)
    checkpoints, baseline_of = warm
    supervisor = setup.supervisor_stage(None if setups is None else list(setups))
    n_steps = int(round(cases[0].duration / setup.sim.dt))
    starts = warm_start.resume_steps(supervisor, checkpoints, setup.sim.dt)
    baseline = [baseline_of(i) if k else None for i, k in enumerate(starts)]
    starts[[b is None for b in baseline]] = 0  # a case whose baseline run is not at hand runs from the start
    starts = warm_start.grouped_starts(starts, n_steps)
    if not starts.any():
        return run(everyone)
    return warm_start.run_groups(run, starts, checkpoints, baseline, n_steps, progress)
