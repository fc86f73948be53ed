"""tlac core: wind, turbine, control, estimation, simulation, store and analysis (no app code)."""

from tlac_core import _numba_cache

_numba_cache.configure()
