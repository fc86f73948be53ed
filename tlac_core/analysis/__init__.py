"""Analysis of stored runs (DESIGN.md 4.6): segment statistics, estimation coherence and errors,
ETM/NTM separation, extreme-load exceedance, tail fits and paired load changes with bootstrap
intervals (tail, load_change), fatigue DELs (fatigue) and energy loss. Pure functions on
:class:`RunData` or arrays, returning named results.

segments, coherence, estimation_error, separation, exceedance and energy import only numpy, scipy,
pandas, the standard library and tlac_core.schema/config.
"""

from tlac_core.analysis.coherence import (
    DEFAULT_PAIRS,
    CoherenceResult,
    crossing_frequency,
    estimation_coherence,
)
from tlac_core.analysis.energy import (
    AEPLoss,
    EnergyLoss,
    aep_loss,
    derating_events,
    energy_loss,
    energy_table,
    match_cases,
    rayleigh_bin_probability,
    wind_speed_bins,
)
from tlac_core.analysis.estimation_error import ErrorStats, EstimationError, error_stats, estimation_errors
from tlac_core.analysis.exceedance import (
    EXTREME_CHANNELS,
    ExceedanceCurve,
    Extremes,
    compare,
    exceedance,
    exceedance_curve,
    extremes,
    fit_extremes,
    plotting_positions,
)
from tlac_core.analysis.fatigue import FatigueChange, damage_equivalent_load, del_change, lifetime_del
from tlac_core.analysis.load_change import LoadChange, LoadEvaluation, evaluate_loads, paired_change
from tlac_core.analysis.runs import CASE_COLUMNS, RunData
from tlac_core.analysis.segments import (
    LOAD_CHANNELS,
    SEGMENT_UNITS,
    load_channels,
    post_transient_start,
    segment_bounds,
    segment_table,
)
from tlac_core.analysis.separation import SEPARATION_STATISTICS, SeparationResult, roc_auc, separation
from tlac_core.analysis.tail import TailFit, better_fit, empirical_load_at, fit_tails, resolution_warning

__all__ = [
    "FatigueChange",
    "LoadChange",
    "LoadEvaluation",
    "TailFit",
    "better_fit",
    "damage_equivalent_load",
    "del_change",
    "empirical_load_at",
    "evaluate_loads",
    "fit_tails",
    "lifetime_del",
    "paired_change",
    "resolution_warning",
    "AEPLoss",
    "CASE_COLUMNS",
    "CoherenceResult",
    "DEFAULT_PAIRS",
    "EXTREME_CHANNELS",
    "EnergyLoss",
    "ErrorStats",
    "EstimationError",
    "ExceedanceCurve",
    "Extremes",
    "LOAD_CHANNELS",
    "RunData",
    "SEGMENT_UNITS",
    "SEPARATION_STATISTICS",
    "SeparationResult",
    "aep_loss",
    "compare",
    "crossing_frequency",
    "derating_events",
    "energy_loss",
    "energy_table",
    "error_stats",
    "estimation_coherence",
    "estimation_errors",
    "exceedance",
    "exceedance_curve",
    "extremes",
    "fit_extremes",
    "load_channels",
    "match_cases",
    "plotting_positions",
    "post_transient_start",
    "rayleigh_bin_probability",
    "roc_auc",
    "segment_bounds",
    "segment_table",
    "separation",
    "wind_speed_bins",
]
