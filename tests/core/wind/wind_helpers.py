"""Constants and helpers shared by the wind tests (fixtures live in conftest.py)."""

import numpy as np

from tlac_core.config import BoxConfig

#: 9830 m x 192 m x 192 m like the reference box, but dx = 4.8 m: the k1 < 0.65 rad/m modes
#: (f < 1.2 Hz at 12 m/s) are the reference box's own, at a quarter of the cost.
STAT_BOX = BoxConfig(nx=2048, dx=4.8)
STAT_SEEDS = tuple(range(8))
#: IEC Mann length scale for hub heights above 60 m [m].
L_IEC = 33.6
#: Mean wind speed of the reference-geometry tests [m/s].
REF_SPEED = 12.0
GAMMA = 3.9


def f11_quadrature(k1, length_scale, gamma, k2_max, k3_max, n_panels=28):
    """F11(k1) = integral of Phi_11 over |k2| < k2_max, |k3| < k3_max [m^3/s^2] by Gauss-Legendre
    on geometric panels (Phi_11 peaks near k2 = k3 = 0 on the scale 1/L)."""
    from tlac_core.wind.mann import sheared_amplitude

    def panels(hi):
        edges = np.concatenate([[0.0], np.geomspace(1e-5, hi, n_panels)])
        x, w = np.polynomial.legendre.leggauss(4)
        half = (edges[1:] - edges[:-1]) / 2
        nodes = ((edges[1:] + edges[:-1]) / 2)[:, None] + half[:, None] * x
        n, w = nodes.ravel(), (half[:, None] * w).ravel()
        return np.concatenate([-n, n]), np.concatenate([w, w])

    k2, w2 = panels(k2_max)
    k3, w3 = panels(k3_max)
    c = sheared_amplitude(k1, k2[:, None], k3[None, :], length_scale, gamma)
    return w2 @ (c[..., 0, :] ** 2).sum(-1) @ w3


def make_field_boxes(rng, n_boxes, box):
    """Random float32 'unit boxes' (n_boxes, 3, nx, ny, nz) for sampling tests."""
    return rng.standard_normal((n_boxes, 3, box.nx, box.ny, box.nz), dtype=np.float32)
