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
from tlac_core.estimation.estimator import ESTIMATE_CHANNELS, estimate_offline
from tlac_core.schema import ConfigError
from tlac_core.simulation.setup import Setup, default_setup

from .imports import load_imported

__all__ = ["ImportedAnalysis", "analyse_imported", "with_estimates", "estimate_imported", "KNOWN_TURBINES",
           "ESTIMATOR_INPUTS"]

#: ``--turbine`` names of the turbines tlac models (their estimator can run on imported runs).
KNOWN_TURBINES = ("dtu10mw",)
#: Channels the estimator reads (a channel map must provide them, in SI units and tlac signs).
ESTIMATOR_INPUTS = ("blade_root_moop_1", "blade_root_moop_2", "blade_root_moop_3", "pitch", "rotor_speed",
                    "azimuth", "generator_torque", "hub_wind_speed")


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


def with_estimates(runs: RunData, setup: Setup, cache_dir=None) -> RunData:
    """``runs`` plus the estimator's channels (``est_u_eff``, ``est_delta_v``, ``est_delta_h``...),
    computed offline at the stored rate with ``setup``'s estimator; then the detector statistics,
    thresholds, separation and replay of tlac_core.analysis apply as to tlac's own runs."""
    missing = [c for c in ESTIMATOR_INPUTS if not runs.has(c)]
    if missing:
        raise ConfigError("channel", missing[0], "every estimator input in every run: " + ", ".join(ESTIMATOR_INPUTS)
                          + " (import with a channel map that provides them)")
    tables = setup.estimator_tables(setup.model(), cache_dir)
    est = estimate_offline(tables, setup.estimator, dict(runs.channels), runs.dt)
    units = dict(runs.units) | {k: tuple(v) for k, v in ESTIMATE_CHANNELS.items()}
    return RunData(runs.time, {**runs.channels, **est}, runs.cases, units)


def estimate_imported(store, keys: Sequence[str], setup: Setup | None = None, cache_dir=None) -> RunData:
    """Imported runs of a turbine tlac knows (imported with ``--turbine dtu10mw``) with the
    estimator's channels added (:func:`with_estimates`; ``setup`` defaults to tlac's default)."""
    for k in keys:
        e = store.get(k)
        turbine = None if e is None else e.meta.get("turbine")
        if turbine not in KNOWN_TURBINES:
            raise ConfigError("turbine", turbine, f"one of {', '.join(KNOWN_TURBINES)} (import with --turbine)")
    return with_estimates(load_imported(store, keys), setup or default_setup(), cache_dir)
