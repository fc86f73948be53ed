"""The recorded output of a batch simulation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tlac_core.turbine.sensors import Channel

__all__ = ["SimulationResult", "ACTUAL_WIND_CHANNELS"]

#: The field's actual rotor-averaged wind, recorded beside the turbine channels.
ACTUAL_WIND_CHANNELS = {
    "u_eff": Channel("m/s", "actual rotor-averaged wind speed (least-squares fit over the rotor disk)"),
    "delta_v": Channel("1/s", "actual rotor-averaged vertical shear, positive when the wind grows upwards"),
    "delta_h": Channel("1/s", "actual rotor-averaged horizontal shear, positive when the wind grows to +y (left)"),
    "hub_wind_speed": Channel("m/s", "free wind speed at the hub along the rotor axis"),
}


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Channels of ``n`` cases sampled at ``time``; ``channels[name]`` has shape (n, n_t)."""

    time: np.ndarray  #: (n_t,) [s], from 0
    channels: dict[str, np.ndarray]
    units: dict[str, Channel]  #: unit and sign convention of every channel
    wall_time: float = 0.0  #: seconds the batch took
    #: per case, the checkpoints a baseline run kept for warm starts (tlac_core/simulation/warm_start.py)
    checkpoints: list | None = None
    resumed_steps: int = 0  #: case-steps a warm start took from baseline runs instead of running them

    @property
    def n_cases(self) -> int:
        return next(iter(self.channels.values())).shape[0]

    def case(self, i: int) -> dict[str, np.ndarray]:
        """The channels of case ``i`` as 1-D arrays, with ``time``."""
        out = {"time": self.time}
        out.update({k: v[i] for k, v in self.channels.items()})
        return out
