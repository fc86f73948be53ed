"""Case matrices: the reference DLC 1.2/1.3 set and any matrix a user writes in TOML.

The reference set (DESIGN.md section 5): NTM and ETM, class A, 10/12/14 m/s, seeds 1-6 with the
wind directions -8, 0, +8 deg two seeds each, 700 s with the first 100 s discarded: 36 cases.
Every case gets its own turbulence field, seeded from the whole case (model, classes, wind
speed, seed number, direction: tlac_core.wind.boxes.case_seed), as in IEC DLC practice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from tlac_core.config import TURBINE_CLASSES, TURBULENCE_CLASSES, TURBULENCE_MODELS, Case
from tlac_core.schema import ConfigError, Params, load_toml, param

__all__ = ["CaseSet", "reference_set", "load_case_set", "MAX_CASES", "resolve_case_set"]

#: Largest case matrix accepted (about 30 min of 2-core compute per 1,000 cases).
MAX_CASES = 2000


@dataclass(frozen=True)
class CaseSet(Params):
    """A full-factorial case matrix.

    Directions pair with seeds in blocks by default: the seeds are split, in order, into as many
    equal blocks as there are directions (6 seeds, 3 directions: two seeds each); with
    ``direction_pairing = "all"`` every seed runs at every direction.
    """

    name: str = param("reference", help="name of the set")
    models: tuple[str, ...] = param(("NTM", "ETM"), help="turbulence models", choices=TURBULENCE_MODELS)
    turbulence_classes: tuple[str, ...] = param(("A",), help="IEC turbulence categories",
                                                choices=tuple(TURBULENCE_CLASSES))
    turbine_class: str = param("I", help="IEC turbine class (V_ave of the ETM)", choices=tuple(TURBINE_CLASSES))
    wind_speeds: tuple[float, ...] = param((10.0, 12.0, 14.0), unit="m/s", help="mean hub wind speeds",
                                           lo=3.0, hi=25.0)
    seeds: tuple[int, ...] = param((1, 2, 3, 4, 5, 6), help="turbulence seeds", lo=0, hi=2**31 - 1)
    directions: tuple[float, ...] = param(
        tuple(math.radians(d) for d in (-8.0, 0.0, 8.0)), unit="rad", edge="deg",
        help="wind directions (yaw misalignment)", lo=-math.radians(30.0), hi=math.radians(30.0),
    )
    direction_pairing: str = param("blocks", help="how directions pair with seeds", choices=("blocks", "all"))
    duration: float = param(700.0, unit="s", help="simulated time per case", lo=10.0, hi=3600.0)
    transient: float = param(100.0, unit="s", help="initial time discarded from statistics", lo=0.0, hi=600.0)

    def _check(self) -> None:
        for name in ("models", "turbulence_classes", "wind_speeds", "seeds", "directions"):
            values = getattr(self, name)
            if len(values) == 0:
                raise ConfigError(name, values, "at least one value")
            if len(set(values)) != len(values):
                raise ConfigError(name, values, "distinct values")
        if self.direction_pairing == "blocks" and len(self.seeds) % len(self.directions):
            raise ConfigError("seeds", len(self.seeds),
                              f"a multiple of the {len(self.directions)} directions (or direction_pairing = 'all')")
        if self.transient >= self.duration:
            raise ConfigError("transient", self.transient, f"< duration ({self.duration:g} s)")
        n = self.size
        if n > MAX_CASES:
            raise ConfigError("cases", n, f"at most {MAX_CASES} cases in one set (this matrix holds {n})")

    @property
    def size(self) -> int:
        per_seed = len(self.directions) if self.direction_pairing == "all" else 1
        return len(self.models) * len(self.turbulence_classes) * len(self.wind_speeds) * len(self.seeds) * per_seed

    def _seed_directions(self) -> list[tuple[int, float]]:
        if self.direction_pairing == "all":
            return [(s, d) for s in self.seeds for d in self.directions]
        block = len(self.seeds) // len(self.directions)
        return [(s, self.directions[i // block]) for i, s in enumerate(self.seeds)]

    def cases(self) -> list[Case]:
        """The cases, ordered by model, class, wind speed, seed."""
        return [
            Case(model=m, wind_speed=u, seed=s, direction=d, turbulence_class=tc, turbine_class=self.turbine_class,
                 duration=self.duration, transient=self.transient)
            for m in self.models for tc in self.turbulence_classes for u in self.wind_speeds
            for s, d in self._seed_directions()
        ]


def reference_set() -> CaseSet:
    """The 36-case reference set of DESIGN.md section 5."""
    return CaseSet()


def load_case_set(path: str | Path) -> CaseSet:
    """Read a case matrix from TOML: keys of :class:`CaseSet` at the top level or in a
    ``[cases]`` table."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("set", str(path), "'reference' or an existing TOML file")
    text = path.read_text(encoding="utf-8")
    import tomllib

    try:
        has_table = "cases" in tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("set", str(path), f"valid TOML ({err})") from None
    return load_toml(CaseSet, text, section="cases" if has_table else None)


def resolve_case_set(name_or_path: str) -> CaseSet:
    """``reference`` or a TOML file path."""
    return reference_set() if name_or_path == "reference" else load_case_set(name_or_path)
