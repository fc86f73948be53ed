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
    "DETERMINISTIC_MODELS",
    "WIND_MODELS",
    "EWS_SHEARS",
    "INTEGRATOR_ORDERS",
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
#: Deterministic inflows (tlac_core.wind.deterministic): steady wind with linear shears, the IEC
#: extreme operating gust (DLC 2.3 / 3.2 / 4.2 checks) and the extreme wind shear (DLC 1.5).
DETERMINISTIC_MODELS: tuple[str, ...] = ("steady", "EOG", "EWS")
#: Every inflow model a case may use.
WIND_MODELS: tuple[str, ...] = TURBULENCE_MODELS + DETERMINISTIC_MODELS
#: EWS variants: the shear's plane and sign (IEC 61400-1 ed. 3 eq. 25, 26).
EWS_SHEARS: tuple[str, ...] = ("vertical+", "vertical-", "horizontal+", "horizontal-")
#: Durations T [s] of the IEC extreme operating gust and extreme wind shear (61400-1 ed. 3, 6.3.2.2, 6.3.2.6).
EOG_PERIOD = 10.5
EWS_PERIOD = 12.0
#: IEC design load case of each model.
_DLC = {"NTM": "1.2", "ETM": "1.3", "steady": "steady", "EOG": "2.3", "EWS": "1.5"}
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
    """One load case: inflow model, class, mean hub wind, seed, direction.

    Turbulent models (NTM, ETM) use the seed; deterministic ones (steady, EOG, EWS: see
    tlac_core.wind.deterministic) have no turbulence and take their own optional fields, which
    are resolved to explicit values on construction (so equal runs have equal store keys) and
    rejected for turbulent models. Optional fields left out of a turbulent case keep its store
    key what it was before they existed.
    """

    model: str = param("NTM", help="inflow model (NTM: DLC 1.2, ETM: DLC 1.3; deterministic: steady, EOG, EWS)",
                       choices=WIND_MODELS)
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
    vertical_shear: float | None = param(None, unit="1/s", help="steady: linear vertical shear delta_v = du/dz "
                                         "(default 0)", lo=-0.2, hi=0.2)
    horizontal_shear: float | None = param(None, unit="1/s", help="steady: linear horizontal shear delta_h = du/dy, "
                                           "y to the left seen from upwind (default 0)", lo=-0.2, hi=0.2)
    shear_exponent: float | None = param(None, help="deterministic models: power-law exponent of the mean profile "
                                         "(default: steady 0, uniform; EOG/EWS the site's)", lo=0.0, hi=0.6)
    event_start: float | None = param(None, unit="s", help="EOG/EWS: time the event starts (default: the end of "
                                      "the transient)", lo=0.0, hi=3600.0)
    ews_shear: str | None = param(None, help="EWS: plane and sign of the transient shear (default vertical+)",
                                  choices=EWS_SHEARS)

    def _check(self) -> None:
        if self.transient >= self.duration:
            raise ConfigError("transient", self.transient, f"< duration ({self.duration:g} s)")
        own = {"steady": ("vertical_shear", "horizontal_shear", "shear_exponent"),
               "EOG": ("shear_exponent", "event_start"), "EWS": ("shear_exponent", "event_start", "ews_shear")}
        allowed = own.get(self.model, ())
        for name in ("vertical_shear", "horizontal_shear", "shear_exponent", "event_start", "ews_shear"):
            if getattr(self, name) is not None and name not in allowed:
                users = [m for m, names in own.items() if name in names]
                raise ConfigError(name, getattr(self, name), f"omitted for model {self.model!r} (used by "
                                  f"{', '.join(users)})")
        fill = {}
        if self.model == "steady":
            fill = dict(vertical_shear=0.0, horizontal_shear=0.0, shear_exponent=0.0)
        elif self.model in ("EOG", "EWS"):
            fill = dict(event_start=self.transient, ews_shear="vertical+" if self.model == "EWS" else None)
        for name, value in fill.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, value)
        if self.event_start is not None:
            period = EOG_PERIOD if self.model == "EOG" else EWS_PERIOD
            if self.event_start + period > self.duration:
                raise ConfigError("event_start", self.event_start,
                                  f"<= duration - {period:g} s = {self.duration - period:g} s (the whole event)")

    @property
    def deterministic(self) -> bool:
        """True for the inflows without turbulence (steady, EOG, EWS)."""
        return self.model in DETERMINISTIC_MODELS

    @property
    def dlc(self) -> str:
        """IEC design load case: 1.2 NTM, 1.3 ETM, 2.3 EOG, 1.5 EWS ('steady' for steady wind)."""
        return _DLC[self.model]

    @property
    def label(self) -> str:
        """Short human label, e.g. ``ETM 14 m/s s3 +8deg`` or ``steady 12 m/s dv+0.03 dh+0 +0deg``."""
        deg = f"{math.degrees(self.direction):+.0f}deg"
        if self.model == "steady":
            alpha = f" a{self.shear_exponent:g}" if self.shear_exponent else ""
            return (f"steady {self.wind_speed:g} m/s dv{self.vertical_shear:+g} dh{self.horizontal_shear:+g}"
                    f"{alpha} {deg}")
        if self.model == "EOG":
            return f"EOG {self.wind_speed:g} m/s t{self.event_start:g} {deg}"
        if self.model == "EWS":
            return f"EWS {self.wind_speed:g} m/s {self.ews_shear} t{self.event_start:g} {deg}"
        return f"{self.model} {self.wind_speed:g} m/s s{self.seed} {deg}"


@dataclass(frozen=True)
class SiteConfig(Params):
    """Site conditions shared by all cases of a set (besides the per-case turbulence)."""

    air_density: float = param(1.225, unit="kg/m^3", help="air density", lo=0.9, hi=1.4)
    shear_exponent: float = param(0.2, help="normal wind profile power-law exponent (IEC NWP: 0.2)", lo=0.0, hi=0.6)


#: the plant's Runge-Kutta schemes (SimulationConfig.integrator) and their orders
INTEGRATOR_ORDERS = {"heun": 2, "rk3": 3, "rk4": 4}


@dataclass(frozen=True)
class SimulationConfig(Params):
    """Time integration and recording settings shared by all cases of a set."""

    dt: float = param(0.05, unit="s", help="fixed integration and controller step", lo=0.005, hi=0.1)
    output_dt: float = param(0.1, unit="s", help="stored sample interval (anti-aliased)", lo=0.005, hi=1.0)
    integrator: str = param("heun", help="the plant's Runge-Kutta scheme: Heun's second order (heun, the trapezoidal "
                                         "rule: two derivative evaluations a step, the step start's measurement one "
                                         "of them, and one wind sample), Kutta's third order (rk3: three, two "
                                         "samples) or the classical fourth order (rk4: four, two samples)",
                            choices=tuple(INTEGRATOR_ORDERS))

    def _check(self) -> None:
        ratio = self.output_dt / self.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ConfigError("output_dt", self.output_dt, f"an integer multiple of dt ({self.dt:g} s)")

    @property
    def order(self) -> int:
        """The integrator's order (2, 3 or 4): the plant paths' switch."""
        return INTEGRATOR_ORDERS[self.integrator]

    @property
    def decimation(self) -> int:
        """Integration steps per stored sample."""
        return round(self.output_dt / self.dt)
