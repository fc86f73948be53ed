"""Output channels of the turbine model: name, unit and sign convention of each.

Coordinates as in DESIGN.md section 3: x downwind, y to the left seen from upwind, z up; the
shaft frame is tilted with the rotor (its y axis is the ground y). Moments follow the right-hand
rule about the named axis unless the description says otherwise.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["Channel", "CHANNELS", "BLADE_CHANNELS", "WRAPPED_CHANNELS", "channel_names"]


class Channel(NamedTuple):
    unit: str
    description: str


#: Per-blade channels are stored as ``<name>_1``, ``<name>_2``, ``<name>_3``.
BLADE_CHANNELS: dict[str, Channel] = {
    "blade_root_moop": Channel(
        "N m", "blade-root out-of-plane bending moment; positive bends the blade downwind (thrust-wise)"
    ),
    "blade_root_mip": Channel(
        "N m", "blade-root in-plane bending moment; positive in the direction of rotation (driving)"
    ),
    "flap_deflection": Channel("m", "first-mode tip deflection; positive downwind"),
}

CHANNELS: dict[str, Channel] = {
    "azimuth": Channel("rad", "rotor azimuth, 0 with blade 1 up, increasing clockwise seen from upwind (stored "
                       "wrapped to [0, 2 pi))"),
    "rotor_speed": Channel("rad/s", "rotor (low-speed shaft) speed, positive clockwise seen from upwind"),
    "generator_speed": Channel("rad/s", "generator (high-speed shaft) speed"),
    "pitch": Channel("rad", "collective blade pitch, positive towards feather"),
    "pitch_reference": Channel("rad", "pitch angle demanded by the controller"),
    "generator_torque": Channel("N m", "generator torque at the high-speed shaft, positive braking"),
    "power_aero": Channel("W", "aerodynamic power (rotor torque x rotor speed)"),
    "power_electrical": Channel("W", "electrical power (generator torque x speed x efficiency)"),
    "aero_torque": Channel("N m", "aerodynamic rotor torque about the shaft, positive driving"),
    "thrust": Channel("N", "rotor thrust along the shaft, positive downwind"),
    "tower_top_displacement": Channel("m", "tower-top fore-aft displacement, positive downwind"),
    "tower_top_velocity": Channel("m/s", "tower-top fore-aft velocity, positive downwind"),
    "tower_base_fa": Channel(
        "N m", "tower-bottom fore-aft bending moment M_x,t; positive bends the tower downwind"
    ),
    "shaft_tilt": Channel(
        "N m", "non-rotating shaft moment at the main bearing about the shaft-frame y axis (to the left); "
        "positive when the upper half of the rotor is pushed downwind (nose up)",
    ),
    "shaft_yaw": Channel(
        "N m", "non-rotating shaft moment at the main bearing about the shaft-frame z axis (up, "
        "right-hand); a rotor pushed downwind more on its left (+y) half gives a negative value",
    ),
    "shaft_resultant": Channel("N m", "resultant of shaft_tilt and shaft_yaw (>= 0)"),
}


#: Angle channels: the model gives them unwrapped, the recorder wraps them after decimation.
WRAPPED_CHANNELS = ("azimuth",)


def channel_names(n_blades: int = 3) -> list[str]:
    """All channel names in storage order."""
    names = list(CHANNELS)
    for base in BLADE_CHANNELS:
        names += [f"{base}_{i + 1}" for i in range(n_blades)]
    return names

