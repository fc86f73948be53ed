"""Fixtures of the wind tests (helpers and constants live in wind_helpers.py)."""

import numpy as np
import pytest
from wind_helpers import L_IEC, STAT_BOX, STAT_SEEDS

from tlac_core.wind.mann import MannTensor


@pytest.fixture(scope="session")
def stat_tensor():
    """The tensor of STAT_BOX (built once per session)."""
    return MannTensor(STAT_BOX, L_IEC)


@pytest.fixture(scope="session")
def raw_boxes(stat_tensor):
    """alpha*eps^(2/3) = 1 boxes of 8 seeds, float32 (8, 3, 2048, 32, 32)."""
    return np.stack([stat_tensor.generate_raw(s) for s in STAT_SEEDS])
