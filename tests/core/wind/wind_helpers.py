"""Constants and helpers shared by the wind tests (fixtures live in conftest.py)."""

import numpy as np

from tlac_core.config import BoxConfig

#: 9830 m x 192 m x 192 m like the reference box, but dx = 4.8 m: the k1 < 0.65 rad/m modes
#: (f < 1.2 Hz at 12 m/s) are the reference box's own, at a quarter of the cost.
STAT_BOX = BoxConfig(nx=2048, dx=4.8)
STAT_SEEDS = tuple(range(8))
#: IEC Mann length scale for hub heights above 60 m [m].
L_IEC = 33.6


def make_field_boxes(rng, n_boxes, box):
    """Random float32 'unit boxes' (n_boxes, 3, nx, ny, nz) for sampling tests."""
    return rng.standard_normal((n_boxes, 3, box.nx, box.ny, box.nz), dtype=np.float32)
