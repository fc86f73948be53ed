"""Fixtures of the wind tests (helpers and constants live in wind_helpers.py)."""

import numpy as np
import pytest
from wind_helpers import L_IEC, REF_SPEED, STAT_BOX, STAT_SEEDS

from tlac_core.config import BoxConfig, Case
from tlac_core.wind.boxes import case_seed
from tlac_core.wind.mann import MannTensor


@pytest.fixture(scope="session")
def stat_tensor():
    """The tensor of STAT_BOX (built once per session)."""
    return MannTensor(STAT_BOX, L_IEC)


@pytest.fixture(scope="session")
def raw_boxes(stat_tensor):
    """alpha*eps^(2/3) = 1 boxes of 8 seeds, float32 (8, 3, 2048, 32, 32)."""
    return np.stack([stat_tensor.generate_raw(s) for s in STAT_SEEDS])


@pytest.fixture(scope="session")
def reference_raw_boxes():
    """alpha*eps^(2/3) = 1 boxes of the reference geometry at 12 m/s, 700 s (dx = U T / nx), for
    the NTM cases of seeds 1-3: float32 (3, 3, 4096, 33, 33), and the resolved BoxConfig."""
    box = BoxConfig().for_case(REF_SPEED, 700.0)
    tensor = MannTensor(box, L_IEC)
    seeds = [case_seed(Case(wind_speed=REF_SPEED, seed=s)) for s in (1, 2, 3)]
    return np.stack([tensor.generate_raw(s) for s in seeds]), box
