"""tlac core: wind, turbine, control, estimation, simulation, store and analysis (no app code).

numba is imported at the first call of a compiled kernel, not here (see tlac_core._jit)."""
