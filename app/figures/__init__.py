"""Figure builders of the dashboard: tlac_core results in, :class:`FigureData` out.

Pure functions without Dash imports, file I/O or numerical analysis (every number comes from the
tlac_core result passed in; the builders only convert SI values to the units on the axes). One
template and colour scheme for all (:mod:`app.figures.theme`).
"""

from app.figures.closed_loop import closed_loop_timeseries
from app.figures.common import FigureData, export_name, graph_config
from app.figures.energy import energy_tables
from app.figures.estimation import coherence_figure, error_histograms, estimation_timeseries
from app.figures.exceedance import exceedance_figure, load_change_table
from app.figures.history import compare_runs, tradeoff_figure
from app.figures.replay import replay_summary, replay_timeseries
from app.figures.separation import separability_figure, separation_scatter

__all__ = [
    "FigureData",
    "closed_loop_timeseries",
    "coherence_figure",
    "compare_runs",
    "energy_tables",
    "error_histograms",
    "estimation_timeseries",
    "exceedance_figure",
    "export_name",
    "graph_config",
    "load_change_table",
    "replay_summary",
    "replay_timeseries",
    "separability_figure",
    "separation_scatter",
    "tradeoff_figure",
]
