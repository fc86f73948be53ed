"""Case matrices: the reference DLC 1.2/1.3 set and any matrix a user writes in TOML.

The reference set (DESIGN.md section 5): NTM and ETM, class A, 10/12/14 m/s, seeds 1-6 with the
wind directions -8, 0, +8 deg two seeds each, 700 s with the first 100 s discarded: 36 cases.
Every case gets its own turbulence field, seeded from the whole case (model, classes, wind
speed, seed number, direction: tlac_core.wind.boxes.case_seed), as in IEC DLC practice.

Deterministic models (steady, EOG, EWS; tlac_core.wind.deterministic) have no turbulence: they
take no seed (it is 0) and run once per wind speed and distinct direction; steady cases run at
every combination of ``vertical_shear_per_s`` x ``horizontal_shear_per_s``, EWS cases at every
``ews_shears`` entry.
Named sets besides it: ``study`` (12 seeds, resolves p = 0.01 per DLC) and ``threshold`` (the
held-out set TLAC thresholds are fitted on: seeds 101-106, wind speeds including 8 and 16 m/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from tlac_core.config import EWS_SHEARS, TURBINE_CLASSES, TURBULENCE_CLASSES, WIND_MODELS, Case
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
    models: tuple[str, ...] = param(("NTM", "ETM"), help="inflow models (turbulent NTM, ETM; deterministic "
                                    "steady, EOG, EWS)", choices=WIND_MODELS)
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
    vertical_shear_per_s: tuple[float, ...] = param((0.0,), unit="1/s", help="steady cases: linear vertical "
                                                    "shears delta_v", lo=-0.2, hi=0.2)
    horizontal_shear_per_s: tuple[float, ...] = param((0.0,), unit="1/s", help="steady cases: linear horizontal "
                                                      "shears delta_h (y to the left seen from upwind)",
                                                      lo=-0.2, hi=0.2)
    shear_exponent: float | None = param(None, help="deterministic cases: power-law exponent of the mean profile "
                                         "(default: steady 0, EOG/EWS the site's)", lo=0.0, hi=0.6)
    event_start: float | None = param(None, unit="s", help="EOG/EWS cases: time the event starts (default: the "
                                      "end of the transient)", lo=0.0, hi=3600.0)
    ews_shears: tuple[str, ...] = param(("vertical+",), help="EWS cases: plane and sign of the transient shear",
                                        choices=EWS_SHEARS)

    def _check(self) -> None:
        for name in ("models", "turbulence_classes", "wind_speeds", "seeds", "directions", "vertical_shear_per_s",
                     "horizontal_shear_per_s", "ews_shears"):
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
        for m in self.models:  # one case per model, so that e.g. a bad event_start fails here
            Case(model=m, wind_speed=self.wind_speeds[0], duration=self.duration, transient=self.transient,
                 **self._variants(m)[0])

    @property
    def size(self) -> int:
        per_seed = len(self.directions) if self.direction_pairing == "all" else 1
        per_class = len(self.turbulence_classes) * len(self.wind_speeds)
        n = 0
        for m in self.models:
            if m == "steady":
                shears = len(self.vertical_shear_per_s) * len(self.horizontal_shear_per_s)
                n += per_class * len(self.directions) * shears
            elif m == "EOG":
                n += per_class * len(self.directions)
            elif m == "EWS":
                n += per_class * len(self.directions) * len(self.ews_shears)
            else:
                n += per_class * len(self.seeds) * per_seed
        return n

    def _seed_directions(self) -> list[tuple[int, float]]:
        if self.direction_pairing == "all":
            return [(s, d) for s in self.seeds for d in self.directions]
        block = len(self.seeds) // len(self.directions)
        return [(s, self.directions[i // block]) for i, s in enumerate(self.seeds)]

    def _variants(self, model: str) -> list[dict]:
        """Per (wind speed, class) the seed/direction and deterministic fields of ``model``."""
        if model in ("NTM", "ETM"):
            return [dict(seed=s, direction=d) for s, d in self._seed_directions()]
        base = [dict(seed=0, direction=d, event_start=self.event_start, shear_exponent=self.shear_exponent)
                for d in self.directions]
        if model == "steady":
            return [dict(b, event_start=None, vertical_shear=v, horizontal_shear=h) for b in base
                    for v in self.vertical_shear_per_s for h in self.horizontal_shear_per_s]
        if model == "EWS":
            return [dict(b, ews_shear=e) for b in base for e in self.ews_shears]
        return base

    def cases_of(self, model: str) -> list[Case]:
        """The cases of one model, ordered by class, wind speed, then seed (or shear variant)."""
        return [Case(model=model, wind_speed=u, turbulence_class=tc, turbine_class=self.turbine_class,
                     duration=self.duration, transient=self.transient, **v)
                for tc in self.turbulence_classes for u in self.wind_speeds for v in self._variants(model)]

    def cases(self) -> list[Case]:
        """The cases, ordered by model, class, wind speed, seed (or shear variant)."""
        return [c for m in self.models for c in self.cases_of(m)]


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
