"""Frozen, validated configuration of sites, turbulence boxes, cases and simulations.

Values are SI inside; TOML files use the edge units declared on each field (``*_deg``).
See :mod:`tlac_core.schema` for the machinery (validation, TOML, canonical JSON).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tlac_core.schema import ConfigError, Params, param

__all__ = [
    "ConfigError",
    "TURBULENCE_CLASSES",
    "TURBINE_CLASSES",
    "TURBULENCE_MODELS",
    "BoxConfig",
    "Case",
    "SimulationConfig",
    "SiteConfig",
    "MAX_BOX_BYTES",
]

#: IEC 61400-1 reference turbulence intensity I_ref at 15 m/s, by turbulence category.
TURBULENCE_CLASSES: dict[str, float] = {"A+": 0.18, "A": 0.16, "B": 0.14, "C": 0.12}
#: IEC 61400-1 reference wind speed V_ref [m/s], by turbine class.
TURBINE_CLASSES: dict[str, float] = {"I": 50.0, "II": 42.5, "III": 37.5}
#: Turbulence models: normal (DLC 1.2) and extreme (DLC 1.3).
TURBULENCE_MODELS: tuple[str, ...] = ("NTM", "ETM")
#: Largest turbulence box we agree to hold in memory (3 float32 components).
MAX_BOX_BYTES = 2 * 1024**3


@dataclass(frozen=True)
class BoxConfig(Params):
    """Geometry and spectral parameters of a Mann turbulence box (x along the mean wind).

    The box is generated on a lateral domain of ``ny_domain`` x ``nz_domain`` points (periodic,
    an FFT box) and only the centred window of ``ny`` x ``nz`` points is kept: with the default
    384 m domain and 192 m window no two points of the 178.3 m rotor of the DTU 10 MW see each
    other through a periodic image closer than 206 m. Odd ``ny``/``nz`` put the hub on a node.
    ``dx`` omitted: each case gets dx = U T / nx (U its wind speed, T its duration), so the box
    just covers the case and the time step of the box, T / nx, is the same at every wind speed.
    """

    nx: int = param(4096, help="points along the wind (x)", lo=16, hi=2**17)
    ny: int = param(33, help="points kept across the wind (y, positive left seen from upwind)", lo=4, hi=512)
    nz: int = param(33, help="points kept in the vertical (z, up)", lo=4, hi=512)
    ny_domain: int = param(64, help="points across the wind of the generation domain (>= ny)", lo=4, hi=1024)
    nz_domain: int = param(64, help="points in the vertical of the generation domain (>= nz)", lo=4, hi=1024)
    dx: float | None = param(
        None, unit="m", help="spacing along x; omitted: U T / nx for each case", lo=0.05, hi=50.0
    )
    dy: float = param(6.0, unit="m", help="spacing along y", lo=0.5, hi=50.0)
    dz: float = param(6.0, unit="m", help="spacing along z", lo=0.5, hi=50.0)
    gamma: float = param(3.9, help="Mann shear-distortion parameter Gamma (IEC: 3.9)", lo=0.0, hi=6.0)
    length_scale: float | None = param(
        None, unit="m", help="Mann length scale L; omitted: 0.8 Lambda_1 of the hub height", lo=1.0, hi=500.0
    )
    high_frequency_compensation: bool = param(
        True, help="restore the u, v, w variance the lateral grid cannot hold (Mann 1998 app. A)"
    )

    def _check(self) -> None:
        for name in ("nx", "ny_domain", "nz_domain"):
            if getattr(self, name) % 2:
                raise ConfigError(name, getattr(self, name), "an even number of points")
        nbytes = 3 * 4 * self.nx * self.ny_domain * self.nz_domain
        if nbytes > MAX_BOX_BYTES:
            raise ConfigError(
                "nx", self.nx,
                f"nx*ny_domain*nz_domain <= {MAX_BOX_BYTES // 12} points (box would hold {nbytes / 1e9:.1f} GB)",
            )
        for name, dom in (("ny", "ny_domain"), ("nz", "nz_domain")):
            if getattr(self, name) > getattr(self, dom):
                raise ConfigError(name, getattr(self, name), f"<= {dom} ({getattr(self, dom)})")

    @property
    def length_x(self) -> float:
        """Box length along x [m] (periodic); needs an explicit dx (see :meth:`for_case`)."""
        if self.dx is None:
            raise ConfigError("dx", None, "a spacing: resolve the box for a case first (BoxConfig.for_case)")
        return self.nx * self.dx

    @property
    def width_y(self) -> float:
        """Span of the kept grid nodes in y [m]."""
        return (self.ny - 1) * self.dy

    @property
    def height_z(self) -> float:
        """Span of the kept grid nodes in z [m]."""
        return (self.nz - 1) * self.dz

    def spacing_x(self, wind_speed: float, duration: float) -> float:
        """dx [m] of a case at ``wind_speed`` [m/s] lasting ``duration`` [s]: the explicit dx, else
        U T / nx."""
        return self.dx if self.dx is not None else wind_speed * duration / self.nx

    def for_case(self, wind_speed: float, duration: float) -> BoxConfig:
        """This box with dx resolved for a case (see :meth:`spacing_x`)."""
        return self if self.dx is not None else self.replace(dx=self.spacing_x(wind_speed, duration))

    def check_covers(self, wind_speed: float, duration: float, rotor_diameter: float) -> None:
        """Raise :class:`ConfigError` unless the box covers ``duration`` [s] at ``wind_speed`` [m/s]
        (Taylor, x = U t), a rotor of ``rotor_diameter`` [m] in y and z, and no two points of the
        rotor see each other through a periodic image of the generation domain."""
        need = wind_speed * duration
        if self.dx is not None and need > self.length_x + 1e-9:
            raise ConfigError(
                "duration",
                duration,
                f"<= {self.length_x / wind_speed:.1f} s at {wind_speed:g} m/s for this box "
                f"(nx*dx = {self.length_x:.0f} m); make the box longer (box.nx)",
            )
        for name, span in (("ny", self.width_y), ("nz", self.height_z)):
            if span < rotor_diameter:
                raise ConfigError(name, getattr(self, name), f"a grid spanning >= {rotor_diameter:.1f} m")
        for name, n, d in (("ny_domain", self.ny_domain, self.dy), ("nz_domain", self.nz_domain, self.dz)):
            if n * d < 2.0 * rotor_diameter:
                raise ConfigError(name, n, f"a domain of >= {2.0 * rotor_diameter:.1f} m (twice the rotor) "
                                  f"at {d:g} m spacing: >= {math.ceil(2.0 * rotor_diameter / d)} points")

    @classmethod
    def covering(cls, max_wind_speed: float, duration: float, **overrides) -> BoxConfig:
        """With an explicit ``dx`` override: the shortest power-of-two nx covering ``duration`` [s]
        at ``max_wind_speed`` [m/s]; without one the default box, whose dx follows each case."""
        dx = overrides.pop("dx", None)
        if dx is None:
            return cls(**overrides)
        nx = 2 ** max(4, math.ceil(math.log2(max_wind_speed * duration / dx - 1e-9)))
        return cls(nx=nx, dx=dx, **overrides)


@dataclass(frozen=True)
class Case(Params):
    """One turbulent load case: IEC turbulence model, class, mean hub wind, seed, direction."""

    model: str = param("NTM", help="IEC turbulence model (NTM: DLC 1.2, ETM: DLC 1.3)", choices=TURBULENCE_MODELS)
    wind_speed: float = param(12.0, unit="m/s", help="10-min mean wind speed at hub height", lo=3.0, hi=25.0)
    seed: int = param(1, help="turbulence seed number (with the rest of the case it seeds the box)", lo=0, hi=2**31 - 1)
    direction: float = param(
        0.0,
        unit="rad",
        edge="deg",
        help="wind direction relative to the rotor axis (yaw misalignment), positive towards +y",
        lo=-math.radians(30.0),
        hi=math.radians(30.0),
    )
    turbulence_class: str = param("A", help="IEC turbulence category", choices=tuple(TURBULENCE_CLASSES))
    turbine_class: str = param("I", help="IEC turbine class (sets V_ref and V_ave)", choices=tuple(TURBINE_CLASSES))
    duration: float = param(700.0, unit="s", help="simulated time including the transient", lo=10.0, hi=3600.0)
    transient: float = param(100.0, unit="s", help="initial time discarded from statistics", lo=0.0, hi=600.0)

    def _check(self) -> None:
        if self.transient >= self.duration:
            raise ConfigError("transient", self.transient, f"< duration ({self.duration:g} s)")

    @property
    def dlc(self) -> str:
        """IEC design load case: 1.2 for NTM, 1.3 for ETM."""
        return "1.2" if self.model == "NTM" else "1.3"

    @property
    def label(self) -> str:
        """Short human label, e.g. ``ETM 14 m/s s3 +8deg``."""
        return (
            f"{self.model} {self.wind_speed:g} m/s s{self.seed} "
            f"{math.degrees(self.direction):+.0f}deg"
        )


@dataclass(frozen=True)
class SiteConfig(Params):
    """Site conditions shared by all cases of a set (besides the per-case turbulence)."""

    air_density: float = param(1.225, unit="kg/m^3", help="air density", lo=0.9, hi=1.4)
    shear_exponent: float = param(0.2, help="normal wind profile power-law exponent (IEC NWP: 0.2)", lo=0.0, hi=0.6)


@dataclass(frozen=True)
class SimulationConfig(Params):
    """Time integration and recording settings shared by all cases of a set."""

    dt: float = param(0.05, unit="s", help="fixed integration and controller step", lo=0.005, hi=0.1)
    output_dt: float = param(0.1, unit="s", help="stored sample interval (anti-aliased)", lo=0.005, hi=1.0)

    def _check(self) -> None:
        ratio = self.output_dt / self.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError("output_dt", self.output_dt, f"an integer multiple of dt ({self.dt:g} s)")

    @property
    def decimation(self) -> int:
        """Integration steps per stored sample."""
        return round(self.output_dt / self.dt)
