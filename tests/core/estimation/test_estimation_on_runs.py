"""The estimator in the loop follows the actual rotor average (slow: a shorter set than the
reference one — NTM and ETM at 12 and 14 m/s, one seed each, 400 s with 100 s discarded)."""

import numpy as np
import pytest

from tlac_core.analysis.coherence import estimation_coherence
from tlac_core.config import Case
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.reports import estimation_report
from tlac_core.workflow.runs import ensure_runs

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("est")
    cases = [Case(model=m, wind_speed=u, seed=s, duration=400.0, transient=100.0)
             for m in ("NTM", "ETM") for u, s in ((12.0, 1), (14.0, 2))]
    data, _ = ensure_runs(Store(tmp / "s"), default_setup(), cases, cache_dir=tmp / "c")
    return data


def test_u_eff_coherence_at_0_02_hz_above_0_8(runs):
    coh = estimation_coherence(runs)
    at = float(np.interp(0.02, coh.freq[1:], coh.coherence["u_eff"][1:]))
    assert at > 0.8
    for name in ("delta_v", "delta_h"):  # the shears are followed at low frequency too
        assert float(np.interp(0.02, coh.freq[1:], coh.coherence[name][1:])) > 0.6


def test_offline_estimator_reproduces_the_online_estimates(runs):
    """The estimator run offline over the stored 10 Hz channels follows the online (20 Hz) one."""
    from tlac_core.estimation.estimator import estimate_offline

    setup = default_setup()
    tables = setup.estimator_tables(setup.model())
    off = estimate_offline(tables, setup.estimator, dict(runs.channels), runs.dt)
    after = runs.time >= 100.0
    for name, tol in (("est_u_eff", 0.05), ("est_delta_v", 0.002), ("est_delta_h", 0.002)):
        diff = off[name][:, after] - runs[name][:, after]
        assert np.sqrt(np.mean(diff**2)) < tol, name


def test_estimation_report_shape(runs):
    rep = estimation_report(runs)
    assert set(rep) == {"coherence_crossing_hz", "error", "separation_auc"}
    assert set(rep["coherence_crossing_hz"]) == {"u_eff", "delta_v", "delta_h"}
    assert set(rep["separation_auc"]) == {"i_eff", "delta_mean", "delta_std"}
    assert set(rep["separation_auc"]["delta_std"]) == {"12", "14"}
    assert all(set(v) == {"bias", "std"} for v in rep["error"].values())
