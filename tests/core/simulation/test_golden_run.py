"""The golden-run guard: the physics may change only together with MODEL_VERSION.

Fails when the golden run (tlac_core.simulation.golden) no longer reproduces the digest that
GOLDEN_RUN in tlac_core/simulation/setup.py records for this MODEL_VERSION: then either the
change was unintended, or bump MODEL_VERSION (so the store stops serving the old runs as new)
and re-record with ``python -m tlac_core.simulation.golden``. Detects change; proves nothing.
"""

import pytest

from tlac_core.simulation import golden, setup


@pytest.mark.slow
def test_golden_run_matches_the_model_version(tmp_path):
    recorded_version, recorded = setup.GOLDEN_RUN
    assert recorded_version == setup.MODEL_VERSION, (
        f"MODEL_VERSION is {setup.MODEL_VERSION} but GOLDEN_RUN was recorded for {recorded_version}: re-record it "
        "with `python -m tlac_core.simulation.golden` and put (MODEL_VERSION, digest) in GOLDEN_RUN")
    now = golden.golden_digest(tmp_path)
    assert now == recorded, (
        f"the golden run's channels changed ({recorded} -> {now}) under MODEL_VERSION {setup.MODEL_VERSION}: "
        "if the physics change is intended, bump MODEL_VERSION in tlac_core/simulation/setup.py and re-record "
        "GOLDEN_RUN with `python -m tlac_core.simulation.golden`")


def test_channels_digest_sees_small_changes_and_not_last_bits():
    import numpy as np

    a = {"x": np.linspace(1.0, 2.0, 50), "y": np.sin(np.arange(50.0))}
    d = golden.channels_digest(a)
    assert golden.channels_digest({k: v * (1 + 1e-13) for k, v in a.items()}) == d
    b = dict(a, y=a["y"] + 1e-4)
    assert golden.channels_digest(b) != d
