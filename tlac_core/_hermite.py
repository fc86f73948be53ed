"""The cubic Hermite interpolant of the project's compiled function tables (Prandtl's factor,
tlac_core.turbine.aero; the mean wind profile, tlac_core.wind.field)."""

from __future__ import annotations

from tlac_core._jit import njit


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def hermite(f0, s0, f1, s1, t):
    """The cubic through ``f0`` at t = 0 and ``f1`` at t = 1 with slopes ``s0``, ``s1`` (per grid
    step), at ``t`` in [0, 1]. Inlined where it is called (the callers' loops vectorise)."""
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * f0 + (t3 - 2.0 * t2 + t) * s0
            + (3.0 * t2 - 2.0 * t3) * f1 + (t3 - t2) * s1)
