"""The interface of a batched controller stage, run by the simulation engine once per step.

A stage reads the signals it needs from a shared mapping of per-case arrays (plant
measurements such as ``rotor_speed`` or ``blade_root_moop_1``, the outputs of earlier stages)
and writes its own outputs into it. The engine records every output a stage declares, so new
stages (estimators, supervisors) plug in without touching the time loop.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from tlac_core.turbine.sensors import Channel

__all__ = ["Stage", "Signals"]

Signals = dict[str, np.ndarray]


class Stage(Protocol):
    """A discrete-time block over a batch of cases."""

    #: recorded outputs: name -> (unit, description)
    outputs: dict[str, Channel]

    def reset(self, signals: Signals, dt: float) -> None:
        """Initialise the internal states for the first step from ``signals`` (the initial
        operating point) and the step ``dt`` [s]; write initial outputs into ``signals``."""

    def step(self, signals: Signals) -> None:
        """Advance one step: read inputs from ``signals`` and write the outputs into it."""
