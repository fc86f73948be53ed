"""Estimation error statistics against numpy on the segment samples."""

import numpy as np
import pytest
from analysis_synthetic import TIME, make_runs

from tlac_core.analysis import error_stats, estimation_errors
from tlac_core.schema import ConfigError

SPECS = [("NTM", 10.0, 1, 0.0), ("ETM", 14.0, 2, -8.0)]


def _runs():
    rng = np.random.default_rng(2)
    shape = (2, TIME.size)
    dv, dh, u = rng.normal(0.03, 0.02, shape), rng.normal(0, 0.02, shape), rng.normal(12, 1, shape)
    offset = np.array([[0.004], [-0.002]])  # constant estimation error per case [1/s]
    return make_runs({"delta_v": dv, "est_delta_v": dv + offset, "delta_h": dh,
                      "est_delta_h": dh + rng.normal(0.001, 0.005, shape), "u_eff": u,
                      "est_u_eff": u + 0.1}, SPECS)


def test_per_sample_and_per_segment_errors():
    runs = _runs()
    res = estimation_errors(runs)
    assert set(res) == {"delta_v", "delta_h", "u_eff"}
    post = (TIME >= 100 - 1e-9) & (TIME < 700 - 1e-9)  # the 6000 samples of the six segments
    e = (runs["est_delta_h"] - runs["delta_h"])[:, post]
    r = res["delta_h"]
    assert r.unit == "1/s" and r.samples.n == 12000 and r.segments.n == 12
    assert r.samples.bias == pytest.approx(e.mean(), rel=1e-10)
    assert r.samples.std == pytest.approx(e.std(), rel=1e-10)
    assert r.samples.rms == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-10)
    assert r.samples.rms**2 == pytest.approx(r.samples.bias**2 + r.samples.std**2, rel=1e-9)
    np.testing.assert_allclose(r.segment_mean_error, e.reshape(12, 1000).mean(axis=1), rtol=1e-10)
    assert r.samples.counts.sum() == 12000 and r.samples.counts.size == 51 and r.samples.n_outside == 0
    m = np.abs(e).max()
    np.testing.assert_allclose(r.samples.edges[[0, -1]], [-m, m])
    # a constant offset per case is the error of every segment of that case
    np.testing.assert_allclose(res["delta_v"].segment_mean_error, [0.004] * 6 + [-0.002] * 6, atol=1e-12)
    assert res["u_eff"].samples.bias == pytest.approx(0.1) and res["u_eff"].samples.std < 1e-9


def test_explicit_edges_and_bad_input():
    s = error_stats([-2.0, -0.5, 0.1, 0.2, 3.0], bins=[-1.0, 0.0, 1.0])
    assert s.counts.tolist() == [1, 2] and s.n_outside == 2
    with pytest.raises(ConfigError, match="bins"):
        error_stats([1.0, 2.0], bins=[1.0, 0.0])
    with pytest.raises(ConfigError, match="error"):
        error_stats([])
    runs = _runs()
    with pytest.raises(ConfigError, match="channels"):
        estimation_errors(runs, channels=("tower_base_fa",))
