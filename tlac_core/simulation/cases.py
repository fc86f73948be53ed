"""Case matrices: the reference DLC 1.2/1.3 set and any matrix a user writes in TOML.

The reference set (DESIGN.md section 5): NTM and ETM, class A, 10/12/14 m/s, seeds 1-6 with the
wind directions -8, 0, +8 deg two seeds each, 700 s with the first 100 s discarded: 36 cases.
The same seed numbers serve every wind speed and both models (one turbulence box per seed).
Named sets besides it: ``study`` (12 seeds, resolves p = 0.01 per DLC) and ``threshold`` (the
held-out set TLAC thresholds are fitted on: seeds 101-106, wind speeds including 8 and 16 m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from tlac_core.config import TURBINE_CLASSES, TURBULENCE_CLASSES, TURBULENCE_MODELS, Case
from tlac_core.schema import ConfigError, Params, load_toml, param

__all__ = ["CaseSet", "reference_set", "load_case_set", "MAX_CASES", "resolve_case_set", "study_set",
           "threshold_set", "NAMED_SETS", "THRESHOLD_SEED_START", "THRESHOLD_BAND"]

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


def study_set() -> CaseSet:
    """The reference set with 12 seeds per (model, wind speed), four per direction: 72 cases,
    216 segments of 100 s per DLC, so p = 0.01 per segment is resolved per DLC (2/n <= 0.01)."""
    return CaseSet(name="study", seeds=tuple(range(1, 13)))


#: The threshold set's seeds start here (above every seed of the reference and study sets).
THRESHOLD_SEED_START = 101
#: Wind speeds [m/s] every threshold set holds: the ends of the default active band [U_LB, U_UB].
THRESHOLD_BAND = (8.0, 16.0)


def threshold_set(evaluation: CaseSet | None = None, n_seeds: int = 6) -> CaseSet:
    """The set TLAC thresholds are fitted on for ``evaluation`` (default: the reference set):
    the same models, classes, directions, pairing and durations; the evaluation's wind speeds
    plus :data:`THRESHOLD_BAND` (so the band is covered without holding a threshold beyond the
    last bin); ``n_seeds`` seeds from :data:`THRESHOLD_SEED_START` up, skipping any seed of the
    evaluation set (so the two are disjoint). ``n_seeds`` is rounded up to a multiple of the
    number of directions with block pairing."""
    ev = evaluation or reference_set()
    k = len(ev.directions) if ev.direction_pairing == "blocks" else 1
    n = -(-n_seeds // k) * k
    seeds, s = [], THRESHOLD_SEED_START
    while len(seeds) < n:
        if s not in ev.seeds:
            seeds.append(s)
        s += 1
    speeds = tuple(sorted({round(float(u), 6) for u in (*ev.wind_speeds, *THRESHOLD_BAND)}))
    return CaseSet(name=f"threshold({ev.name})", models=ev.models, turbulence_classes=ev.turbulence_classes,
                   turbine_class=ev.turbine_class, wind_speeds=speeds, seeds=tuple(seeds), directions=ev.directions,
                   direction_pairing=ev.direction_pairing, duration=ev.duration, transient=ev.transient)


#: Sets known by name on the command line and in the app.
NAMED_SETS = {"reference": reference_set, "study": study_set, "threshold": threshold_set}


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
    """A name of :data:`NAMED_SETS` (``reference``, ``study``, ``threshold``) or a TOML file path."""
    named = NAMED_SETS.get(name_or_path)
    return named() if named is not None else load_case_set(name_or_path)
