"""What an honest TLAC evaluation needs besides the TLAC runs: held-out threshold cases and the
actuator ceiling.

Held-out thresholds: the thresholds are quantiles of the detector statistics over baseline runs;
taken over the very cases TLAC is then evaluated on, every reduction is optimistic by
construction. By default they come from the threshold set of
:func:`tlac_core.simulation.cases.threshold_set` (same models, classes, directions and durations,
wind speeds including 8 and 16 m/s, seeds disjoint from the evaluation's). ``in-sample`` keeps
the old behaviour as a labelled option.

The actuator ceiling: the same controller with P_sp = p_lim whenever the filtered estimated wind
speed is inside [U_LB, U_UB] (zero thresholds: every shear derates fully), at the set's p_lim,
band, strategy, rate limit and cut-off. It is the most this derating can remove on the case set;
a TLAC load change divided by the ceiling's says how much of it the detector reaches. Its setup
does not depend on q, delta_UB, T_BS, T_BL or the long buffer, so one ceiling run serves every
parameter set that shares p_lim, band, strategy, rate limit and cut-off.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from tlac_core.config import Case
from tlac_core.control.tlac import ThresholdTable, TlacParams
from tlac_core.schema import ConfigError
from tlac_core.simulation.cases import CaseSet, threshold_set
from tlac_core.simulation.setup import Setup
from tlac_core.simulation.tlac_setup import TlacSetup

__all__ = ["THRESHOLD_MODES", "case_set_of", "held_out_cases", "seeds_of", "check_disjoint", "ceiling_params",
           "ceiling_setup", "setup_covering"]

THRESHOLD_MODES = ("held-out", "in-sample")


def _one(values, name: str):
    distinct = sorted(set(values))
    if len(distinct) != 1:
        raise ConfigError(name, distinct, f"one {name} for all cases of the evaluation set")
    return distinct[0]


def case_set_of(cases: Sequence[Case]) -> CaseSet:
    """The case matrix spanned by ``cases`` (models, classes, speeds, seeds, directions; one
    turbine class, duration and transient). Block pairing when each seed has one direction."""
    if not cases:
        raise ConfigError("cases", 0, "at least one case")
    seeds = sorted({c.seed for c in cases})
    dirs = sorted({c.direction for c in cases})
    per_seed = {s: {c.direction for c in cases if c.seed == s} for s in seeds}
    base = dict(models=tuple(dict.fromkeys(c.model for c in cases)),
                turbulence_classes=tuple(dict.fromkeys(c.turbulence_class for c in cases)),
                turbine_class=_one([c.turbine_class for c in cases], "turbine_class"),
                wind_speeds=tuple(sorted({c.wind_speed for c in cases})), seeds=tuple(seeds), directions=tuple(dirs),
                duration=_one([c.duration for c in cases], "duration"),
                transient=_one([c.transient for c in cases], "transient"))
    blocks = all(len(d) == 1 for d in per_seed.values()) and len(seeds) % len(dirs) == 0
    return CaseSet(name="evaluation", direction_pairing="blocks" if blocks else "all", **base)


def held_out_cases(cases: Sequence[Case], n_seeds: int = 6) -> list[Case]:
    """The threshold set's cases for the evaluation ``cases`` (seeds disjoint from theirs)."""
    return threshold_set(case_set_of(cases), n_seeds).cases()


def setup_covering(setup: Setup, cases: Sequence[Case]) -> Setup:
    """``setup``, with a turbulence box long enough for every case of ``cases``. The default box
    resolves dx = U T / nx per case, so it covers any case as it is; a box with an explicit dx
    gets the shortest power-of-two ``nx`` at that spacing (e.g. the threshold set's 16 m/s bin
    needs 11.2 km for 700 s). The threshold runs then differ from the evaluated ones only in the
    box length."""
    box = setup.box
    need = max(c.wind_speed * c.duration for c in cases)
    if box.dx is None or need <= box.length_x + 1e-9:
        return setup
    nx = 2 ** max(4, math.ceil(math.log2(need / box.dx - 1e-9)))
    return dataclasses.replace(setup, box=box.replace(nx=nx))


def seeds_of(cases: Sequence[Case]) -> list[int]:
    return sorted({int(c.seed) for c in cases})


def check_disjoint(threshold_cases: Sequence[Case], cases: Sequence[Case]) -> None:
    """Held-out thresholds need seeds the evaluation set does not use."""
    shared = sorted(set(seeds_of(threshold_cases)) & set(seeds_of(cases)))
    if shared:
        raise ConfigError("threshold_cases", f"seeds {shared} also in the evaluation set",
                          "seeds disjoint from the evaluation set's (or thresholds='in-sample')")


def ceiling_params(params: TlacParams, cutoff: float) -> TlacParams:
    """The ceiling's supervisor parameters: ``params``' p_lim, band, strategy and rate limit at the
    resolved ``cutoff`` [Hz]; the mean statistic with a zero threshold (ub factor x 0 = 0: any
    shear gives P_sp = p_lim), no long buffer; everything else at its default."""
    if not (cutoff and math.isfinite(cutoff) and cutoff > 0):
        raise ConfigError("cutoff", cutoff, "a resolved cut-off frequency > 0 Hz")
    return TlacParams(p_lim=params.p_lim, u_lb=params.u_lb, u_ub=params.u_ub, strategy=params.strategy,
                      rate_limit=params.rate_limit, cutoff=float(cutoff), statistics="mean", long_buffer=False)


ZERO_THRESHOLDS = ThresholdTable(wind_speeds=(0.0,), mean=(0.0,), std=(0.0,), long_mean=(0.0,), long_std=(0.0,))


def ceiling_setup(params: TlacParams, baseline_setup: Setup, cutoff: float) -> TlacSetup:
    """The TLAC setup of the actuator ceiling for ``params`` on ``baseline_setup``."""
    p = ceiling_params(params, cutoff)
    base = {f.name: getattr(baseline_setup, f.name) for f in dataclasses.fields(Setup)}
    base["strategy"] = p.strategy
    return TlacSetup(**base, tlac=p, thresholds=ZERO_THRESHOLDS, cutoff=p.cutoff)
