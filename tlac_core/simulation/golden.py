"""The golden run: a short deterministic case whose stored channels fingerprint the physics.

A change to the plant, the wind, the controller or the estimator's raw path changes the
fingerprint; ``GOLDEN_RUN`` in tlac_core/simulation/setup.py records it with the MODEL_VERSION
it belongs to, and tests/core/simulation/test_golden_run.py fails when the two disagree, so that
the store does not serve runs of the old physics under the old version. It detects a change; it
does not prove anything correct.

Re-record after a deliberate change (and a MODEL_VERSION bump)::

    python -m tlac_core.simulation.golden      # prints the digest to put in GOLDEN_RUN

The run uses the raw (uncalibrated) estimator, so refitting the calibration does not move it.
Channels are quantised to 6 significant digits of each channel's largest magnitude before
hashing, so last-bit differences between machines' floating point do not flag a change.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math

import numpy as np

from tlac_core.config import Case
from tlac_core.simulation.runner import run_batch
from tlac_core.simulation.setup import Setup, default_setup

__all__ = ["GOLDEN_CASES", "golden_setup", "channels_digest", "golden_digest"]

#: steady shear below rated with yaw, and an EOG above rated: both regions of the controller
GOLDEN_CASES = (
    Case(model="steady", wind_speed=9.0, vertical_shear=0.03, horizontal_shear=-0.02, direction=math.radians(6.0),
         duration=20.0, transient=5.0),
    Case(model="EOG", wind_speed=15.0, duration=20.0, transient=5.0, event_start=5.0),
)


def golden_setup() -> Setup:
    """The default setup with the raw estimator."""
    s = default_setup()
    return dataclasses.replace(s, estimator=s.estimator.replace(calibrate=False, setup_digest=None))


def channels_digest(channels: dict[str, np.ndarray]) -> str:
    """SHA-256 (16 hex digits) of every channel (sorted by name), each quantised to 1e-6 of its
    largest magnitude."""
    h = hashlib.sha256()
    for name in sorted(channels):
        a = np.asarray(channels[name], float)
        scale = float(np.max(np.abs(a))) or 1.0
        h.update(name.encode())
        h.update(np.round(a / scale * 1e6).astype(np.int64).tobytes())
    return h.hexdigest()[:16]


def golden_digest(cache_dir=None) -> str:
    """Run the golden cases and return the digest of their channels."""
    res = run_batch(golden_setup(), list(GOLDEN_CASES), cache_dir)
    return channels_digest({"time": res.time, **res.channels})


if __name__ == "__main__":
    print(golden_digest())
