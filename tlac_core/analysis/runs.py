"""The input of every analysis: the stored channels of a set of cases on one time grid.

Channel names (see tlac_core.turbine.sensors and the stages' outputs): the actual rotor average
``u_eff``, ``delta_v``, ``delta_h``; the estimator's ``est_u_eff``, ``est_delta_v``,
``est_delta_h`` (and ``est_u_eff_torque``); loads such as ``tower_base_fa``,
``blade_root_moop_1..3``, ``shaft_resultant``; ``power_electrical``; the supervisor's
``power_setpoint`` and ``tlac_active`` when it ran.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = ["RunData", "CASE_COLUMNS"]

#: Columns of :attr:`RunData.cases`.
CASE_COLUMNS = ("model", "dlc", "wind_speed", "seed", "direction_deg", "turbulence_class", "transient", "label")


@dataclass(frozen=True, eq=False)
class RunData:
    """``channels[name]`` has shape (n_cases, n_t) on ``time`` [s]; ``cases`` has one row per case
    with :data:`CASE_COLUMNS`; ``units[name]`` = (unit, description)."""

    time: np.ndarray
    channels: Mapping[str, np.ndarray]
    cases: pd.DataFrame
    units: Mapping[str, tuple[str, str]]

    def __post_init__(self) -> None:
        n = len(self.cases)
        for name, v in self.channels.items():
            if v.shape != (n, self.time.size):
                raise ValueError(f"channel {name}: shape {v.shape}, expected ({n}, {self.time.size})")

    @property
    def n_cases(self) -> int:
        return len(self.cases)

    @property
    def dt(self) -> float:
        """Sample interval [s]."""
        return float(self.time[1] - self.time[0])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.channels[name]

    def has(self, name: str) -> bool:
        return name in self.channels

    @classmethod
    def from_cases(cls, entries: Sequence[Mapping[str, np.ndarray]], case_rows: Sequence[Mapping],
                   units: Mapping[str, tuple[str, str]]) -> RunData:
        """Stack per-case channel mappings (each with ``time``) sharing one time grid."""
        if not entries:
            raise ValueError("no cases")
        time = np.asarray(entries[0]["time"], float)
        names = [k for k in entries[0] if k != "time" and all(k in e for e in entries)]
        for e in entries[1:]:
            if not np.array_equal(np.asarray(e["time"], float), time):
                raise ValueError("cases on different time grids")
        channels = {k: np.stack([np.asarray(e[k]) for e in entries]) for k in names}
        return cls(time, channels, pd.DataFrame(list(case_rows), columns=list(CASE_COLUMNS)), dict(units))

    def select(self, mask) -> RunData:
        """The cases where ``mask`` (boolean per case) holds."""
        mask = np.asarray(mask, bool)
        return RunData(self.time, {k: v[mask] for k, v in self.channels.items()},
                       self.cases[mask].reset_index(drop=True), self.units)
