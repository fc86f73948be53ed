"""The turbine definition: a validated, frozen description read from a TOML file.

The packaged DTU 10 MW file (``tlac_core/turbines/dtu10mw.toml``) was written by us from the
public reference figures; any file of the same format can be used instead
(:func:`load_turbine`). Values are SI; the file uses degrees where the field says ``_deg``.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from tlac_core.schema import ConfigError, Params, dump_toml, load_toml, param

__all__ = [
    "Airfoil",
    "Blade",
    "Rotor",
    "Drivetrain",
    "Generator",
    "Tower",
    "PitchServo",
    "BladeStructure",
    "TowerStructure",
    "TurbineDefinition",
    "load_turbine",
    "default_turbine_path",
]

_POS = 1e-300  # "strictly positive" bound for open intervals


@dataclass(frozen=True)
class Airfoil(Params):
    """Lift and drag polar of one airfoil over the full circle of angles of attack."""

    name: str = param(help="airfoil name")
    relative_thickness: float = param(help="thickness / chord", lo=0.05, hi=1.0)
    aoa: tuple[float, ...] = param(
        unit="rad", edge="deg", help="angles of attack, increasing, covering -180..180 deg",
        lo=-math.pi - 1e-9, hi=math.pi + 1e-9,
    )
    cl: tuple[float, ...] = param(help="lift coefficient at each angle", lo=-3.0, hi=3.0)
    cd: tuple[float, ...] = param(help="drag coefficient at each angle", lo=0.0, hi=3.0)

    def _check(self) -> None:
        n = len(self.aoa)
        for name in ("cl", "cd"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per aoa)")
        a = np.asarray(self.aoa)
        if n < 8 or np.any(np.diff(a) <= 0):
            raise ConfigError("aoa_deg", "not increasing", "at least 8 strictly increasing angles")
        if a[0] > -math.pi + 1e-6 or a[-1] < math.pi - 1e-6:
            raise ConfigError("aoa_deg", [round(math.degrees(a[0]), 3), round(math.degrees(a[-1]), 3)],
                              "a range covering -180..180 deg")


@dataclass(frozen=True)
class Blade(Params):
    """Blade planform, structure and first flap mode at stations along the (coned) blade axis."""

    radius: tuple[float, ...] = param(unit="m", help="station distance from the rotor centre", lo=0.0, hi=500.0)
    chord: tuple[float, ...] = param(unit="m", help="chord length", lo=_POS, hi=50.0, lo_open=True)
    twist: tuple[float, ...] = param(
        unit="rad", edge="deg", help="aerodynamic twist, positive nose towards the wind (adds to the angle of attack)",
        lo=-math.pi / 2, hi=math.pi / 2,
    )
    relative_thickness: tuple[float, ...] = param(help="thickness / chord", lo=0.05, hi=1.0)
    prebend: tuple[float, ...] = param(unit="m", help="out-of-plane offset, positive upwind (not used)", lo=-50, hi=50)
    mass_per_length: tuple[float, ...] = param(unit="kg/m", help="structural mass per length", lo=0.0, hi=1e5)
    flap_mode_shape: tuple[float, ...] = param(
        help="first flap mode shape, out-of-plane (downwind) displacement, 0 at the root, 1 at the tip", lo=-2, hi=2
    )
    flap_frequency: float = param(unit="Hz", help="first flap natural frequency at standstill", lo=0.05, hi=10.0)
    flap_damping_ratio: float = param(help="structural damping ratio of the flap mode", lo=0.0, hi=0.5)
    flap_centrifugal_stiffness: float = param(
        unit="kg", help="centrifugal stiffening of the flap mode per rotor speed squared (N/m per (rad/s)^2)",
        lo=0.0, hi=1e8,
    )

    def _check(self) -> None:
        n = len(self.radius)
        for name in ("chord", "twist", "relative_thickness", "prebend", "mass_per_length", "flap_mode_shape"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per station)")
        if n < 4 or np.any(np.diff(self.radius) <= 0):
            raise ConfigError("radius", "not increasing", "at least 4 strictly increasing stations")
        if abs(self.flap_mode_shape[0]) > 1e-6 or abs(self.flap_mode_shape[-1] - 1.0) > 1e-6:
            raise ConfigError("flap_mode_shape", (self.flap_mode_shape[0], self.flap_mode_shape[-1]),
                              "0 at the first station and 1 at the last")


@dataclass(frozen=True)
class Rotor(Params):
    """Rotor and nacelle geometry."""

    number_of_blades: int = param(help="blades (the model is three-bladed)", lo=3, hi=3)
    hub_radius: float = param(unit="m", help="blade root distance from the rotor centre", lo=0.0, hi=50.0)
    cone: float = param(unit="rad", edge="deg", help="cone angle, blades tilted upwind", lo=-0.3, hi=0.3)
    tilt: float = param(unit="rad", edge="deg", help="shaft tilt, rotor end up", lo=-0.3, hi=0.3)
    overhang: float = param(unit="m", help="rotor centre upwind of the tower axis, along the shaft", lo=0.0, hi=50.0)
    main_bearing_distance: float = param(unit="m", help="main bearing downwind of the rotor centre, along the shaft",
                                         lo=0.0, hi=50.0)
    hub_height: float = param(unit="m", help="rotor centre height above ground", lo=10.0, hi=500.0)
    tower_top_height: float = param(unit="m", help="tower top flange height above ground", lo=10.0, hi=500.0)
    rotor_mass: float = param(unit="kg", help="blades and hub", lo=_POS, hi=1e8, lo_open=True)
    nacelle_mass: float = param(unit="kg", help="nacelle", lo=0.0, hi=1e8)
    nacelle_cog_downwind: float = param(unit="m", help="nacelle centre of mass downwind of the tower axis",
                                        lo=-50.0, hi=50.0)

    def _check(self) -> None:
        if self.tower_top_height > self.hub_height:
            raise ConfigError("tower_top_height", self.tower_top_height, f"<= hub_height ({self.hub_height} m)")


@dataclass(frozen=True)
class Drivetrain(Params):
    """Rigid drivetrain, referred to the low-speed shaft."""

    rotor_inertia: float = param(unit="kg m^2", help="rotor inertia about the shaft", lo=_POS, hi=1e12, lo_open=True)
    generator_inertia: float = param(unit="kg m^2", help="generator inertia referred to the low-speed shaft",
                                     lo=0.0, hi=1e12)
    gearbox_ratio: float = param(help="generator speed / rotor speed", lo=1.0, hi=500.0)


@dataclass(frozen=True)
class Generator(Params):
    """Generator and converter."""

    rated_power: float = param(unit="W", edge="kW", help="rated electrical power", lo=_POS, hi=1e9, lo_open=True)
    efficiency: float = param(help="electrical / mechanical power", lo=0.5, hi=1.0)
    max_torque: float = param(unit="N m", help="maximum generator torque referred to the low-speed shaft",
                              lo=_POS, hi=1e9, lo_open=True)
    time_constant: float = param(unit="s", help="first-order lag of the torque response", lo=0.0, hi=2.0)


@dataclass(frozen=True)
class Tower(Params):
    """First fore-aft tower mode with the rotor-nacelle assembly as a rigid body on top.

    The generalised coordinate is the tower-top fore-aft displacement (positive downwind).
    """

    frequency: float = param(unit="Hz", help="first fore-aft natural frequency", lo=0.05, hi=5.0)
    damping_ratio: float = param(help="structural damping ratio", lo=0.0, hi=0.5)
    modal_mass: float = param(unit="kg", help="generalised mass (tower, rotor and nacelle)", lo=_POS, hi=1e9,
                              lo_open=True)
    top_slope: float = param(unit="1/m", help="mode-shape slope at the tower top per metre of top displacement",
                             lo=0.0, hi=1.0)
    base_moment_inertia: float = param(
        unit="kg m", help="tower-bottom moment of the modal inertia forces per unit top acceleration", lo=0.0, hi=1e12
    )


@dataclass(frozen=True)
class PitchServo(Params):
    """Second-order collective pitch actuator with rate, acceleration and angle limits."""

    frequency: float = param(unit="Hz", help="natural frequency", lo=0.05, hi=20.0)
    damping_ratio: float = param(help="damping ratio", lo=0.05, hi=2.0)
    max_rate: float = param(unit="rad/s", edge="deg", help="maximum pitch rate (TOML: deg/s)", lo=_POS, hi=1.0,
                            lo_open=True)
    max_acceleration: float = param(unit="rad/s^2", edge="deg", help="maximum pitch acceleration (TOML: deg/s^2)",
                                    lo=_POS, hi=10.0, lo_open=True)
    min_angle: float = param(unit="rad", edge="deg", help="lowest pitch angle", lo=-0.5, hi=0.5)
    max_angle: float = param(unit="rad", edge="deg", help="highest pitch angle", lo=0.0, hi=1.6)


@dataclass(frozen=True)
class BladeStructure(Params):
    """Blade structural distributions, input of the flap-mode finite-element computation
    (:mod:`tlac_core.turbine.beam_modes`) that the blade's modal fields must match."""

    radius: tuple[float, ...] = param(unit="m", help="station distance from the rotor centre", lo=0.0, hi=500.0)
    mass_per_length: tuple[float, ...] = param(unit="kg/m", help="structural mass per length", lo=0.0, hi=1e5)
    flap_stiffness: tuple[float, ...] = param(unit="N m^2", help="flapwise bending stiffness EI", lo=_POS, hi=1e14,
                                              lo_open=True)

    def _check(self) -> None:
        n = len(self.radius)
        for name in ("mass_per_length", "flap_stiffness"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per station)")
        if n < 4 or np.any(np.diff(self.radius) <= 0):
            raise ConfigError("radius", "not increasing", "at least 4 strictly increasing stations")


@dataclass(frozen=True)
class TowerStructure(Params):
    """Tower structural distributions and the nacelle's mass properties, input of the fore-aft
    finite-element computation (:mod:`tlac_core.turbine.beam_modes`) that the Tower's modal
    fields must match. A repeated height is a step between two tower sections."""

    height: tuple[float, ...] = param(unit="m", help="station height above the tower base", lo=0.0, hi=500.0)
    mass_per_length: tuple[float, ...] = param(unit="kg/m", help="structural mass per length", lo=0.0, hi=1e6)
    bending_stiffness: tuple[float, ...] = param(unit="N m^2", help="fore-aft bending stiffness EI", lo=_POS,
                                                 hi=1e15, lo_open=True)
    nacelle_cog_height: float = param(unit="m", help="nacelle centre of mass above the tower top", lo=-20.0, hi=50.0)
    nacelle_pitch_inertia: float = param(
        unit="kg m^2", help="nacelle inertia about the lateral axis through its centre of mass", lo=0.0, hi=1e10)

    def _check(self) -> None:
        n = len(self.height)
        for name in ("mass_per_length", "bending_stiffness"):
            if len(getattr(self, name)) != n:
                raise ConfigError(name, len(getattr(self, name)), f"{n} values (one per station)")
        if n < 2 or np.any(np.diff(self.height) < 0) or self.height[-1] <= self.height[0]:
            raise ConfigError("height", "not increasing", "at least 2 non-decreasing stations spanning the tower")


@dataclass(frozen=True)
class TurbineDefinition(Params):
    """A complete turbine: aerodynamics, structure, actuators (controller constants live apart)."""

    name: str = param(help="turbine name")
    rotor: Rotor
    blade: Blade
    airfoils: tuple[Airfoil, ...] = param(help="airfoil polars, blended by relative thickness")
    drivetrain: Drivetrain
    generator: Generator
    tower: Tower
    pitch_servo: PitchServo
    blade_structure: BladeStructure | None = None
    tower_structure: TowerStructure | None = None

    def _check(self) -> None:
        if len(self.airfoils) < 1:
            raise ConfigError("airfoils", len(self.airfoils), "at least one airfoil")
        t = sorted(a.relative_thickness for a in self.airfoils)
        if len(set(t)) != len(t):
            raise ConfigError("airfoils", t, "distinct relative thicknesses")
        lo, hi = min(self.blade.relative_thickness), max(self.blade.relative_thickness)
        if lo < t[0] - 1e-9 or hi > t[-1] + 1e-9:
            raise ConfigError("blade.relative_thickness_range", (lo, hi),
                              f"within the airfoils' thicknesses {t[0]:.3f}..{t[-1]:.3f}")
        if self.blade.radius[0] < self.rotor.hub_radius - 1e-9:
            raise ConfigError("blade.radius", self.blade.radius[0], f">= rotor.hub_radius ({self.rotor.hub_radius} m)")
        bs, ts = self.blade_structure, self.tower_structure
        if bs is not None and (abs(bs.radius[0] - self.blade.radius[0]) > 1e-3
                               or abs(bs.radius[-1] - self.blade.radius[-1]) > 1e-3):
            raise ConfigError("blade_structure.radius", (bs.radius[0], bs.radius[-1]),
                              f"the blade's span {self.blade.radius[0]}..{self.blade.radius[-1]} m")
        if ts is not None and abs(ts.height[-1] - self.rotor.tower_top_height) > 1e-3:
            raise ConfigError("tower_structure.height", ts.height[-1],
                              f"ending at rotor.tower_top_height ({self.rotor.tower_top_height} m)")

    @property
    def tip_radius(self) -> float:
        """Blade tip distance from the rotor centre along the blade [m]."""
        return self.blade.radius[-1]

    @property
    def rotor_diameter(self) -> float:
        """2 x tip radius [m]."""
        return 2.0 * self.tip_radius

    @functools.cached_property
    def digest(self) -> str:
        """sha256 of the canonical TOML text: identifies the turbine in cache and store keys
        (computed once per object: the definition is frozen)."""
        return hashlib.sha256(dump_toml(self).encode()).hexdigest()


def default_turbine_path() -> Path:
    """The packaged DTU 10 MW definition."""
    return Path(str(resources.files("tlac_core.turbines").joinpath("dtu10mw.toml")))


def load_turbine(path: str | Path | None = None) -> TurbineDefinition:
    """Read and validate a turbine definition (default: the packaged DTU 10 MW)."""
    path = Path(path) if path is not None else default_turbine_path()
    if not path.is_file():
        raise ConfigError("turbine", str(path), "an existing turbine TOML file")
    return load_toml(TurbineDefinition, path)
