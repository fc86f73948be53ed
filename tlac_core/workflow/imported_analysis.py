"""The standard analyses on a set of imported runs: segment statistics, block-maxima exceedance,
damage-equivalent loads and energy (tlac_core.analysis, unchanged: this only loads and calls)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd

from tlac_core.analysis.energy import energy_table
from tlac_core.analysis.exceedance import EXTREME_CHANNELS, ExceedanceCurve, Extremes, exceedance, extremes
from tlac_core.analysis.fatigue import FATIGUE_CHANNELS, WOEHLER_EXPONENTS, damage_rates
from tlac_core.analysis.runs import RunData
from tlac_core.analysis.segments import segment_table

from .imports import load_imported

__all__ = ["ImportedAnalysis", "analyse_imported"]


@dataclass(frozen=True, eq=False)
class ImportedAnalysis:
    """``segments``: :func:`segment_table`; ``extremes`` / ``curves``: segment maxima and their
    exceedance curves (bootstrap over runs), None when no extreme channel was mapped; ``dels``: one
    row per run, 1 Hz DEL [N m] per fatigue channel present (blades: of one blade, mean damage);
    ``energy``: :func:`energy_table` (None without ``power_electrical``)."""

    runs: RunData
    segments: pd.DataFrame
    extremes: Extremes | None
    curves: dict[str, ExceedanceCurve] | None
    dels: pd.DataFrame
    energy: pd.DataFrame | None


def analyse_imported(store, keys: Sequence[str], segment_length: float = 100.0, *, n_boot: int = 200,
                     seed: int = 0) -> ImportedAnalysis:
    """Every analysis that needs only the mapped channels, on the imported runs ``keys`` (one time
    grid). ``segment_length`` [s]; ``seed`` drives the exceedance bootstrap."""
    runs = load_imported(store, keys)
    segs = segment_table(runs, segment_length)
    ext = curves = None
    if any(col in segs.columns for col in EXTREME_CHANNELS.values()):
        ext = extremes(segs)
        # the band resamples runs: none with a single run
        curves = exceedance(ext, n_boot=n_boot if runs.n_cases > 1 else 0, seed=seed)
    rates = damage_rates(runs)
    dels = rates[["label", "duration"]].copy()
    for name in FATIGUE_CHANNELS:
        if name in rates.columns:  # DEL at 1 Hz from the damage rate: (sum n S^m / T)^(1/m)
            dels[name] = rates[name] ** (1.0 / WOEHLER_EXPONENTS[name])
    energy = energy_table(runs) if runs.has("power_electrical") else None
    return ImportedAnalysis(runs, segs, ext, curves, dels, energy)
