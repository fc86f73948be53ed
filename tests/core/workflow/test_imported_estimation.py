"""The estimator on an imported run of the DTU 10 MW: a tlac run exported to gtsdf and imported
again (as a HAWC2 user would bring it) gives the estimates that the estimator gives on the stored
run itself (slow: one 160 s closed-loop case)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tlac_core.analysis.detector import detector_statistics
from tlac_core.cli import main
from tlac_core.config import Case
from tlac_core.estimation.estimator import estimate_offline
from tlac_core.schema import ConfigError
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.imported_analysis import estimate_imported
from tlac_core.workflow.runs import ensure_runs

pytestmark = pytest.mark.slow


def test_estimates_on_an_imported_run_match_the_stored_run(tmp_path, capsys):
    setup = default_setup()
    case = Case(model="NTM", wind_speed=12.0, seed=1, duration=160.0, transient=60.0)
    store_dir, cache = tmp_path / "s", tmp_path / "c"
    store = Store(store_dir)
    runs, _ = ensure_runs(store, setup, [case], cache_dir=cache)
    key = store.key_for(setup.key_spec(case))
    assert main(["runs", "export", "--key", key, "--format", "hdf5", "--output", str(tmp_path / "x"),
                 "--cache-dir", str(store_dir), "--json"]) == 0
    exported = json.loads(capsys.readouterr().out)[0]["file"]
    assert main(["runs", "import", exported, "--cache-dir", str(store_dir), "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)[0]["key"]
    with pytest.raises(ConfigError, match="turbine"):  # a run of an unnamed turbine is not estimated
        estimate_imported(Store(store_dir), [plain], setup, cache)
    assert main(["runs", "import", exported, "--turbine", "dtu10mw", "--cache-dir", str(store_dir), "--json"]) == 0
    imported = json.loads(capsys.readouterr().out)[0]["key"]
    est = estimate_imported(Store(store_dir), [imported], setup, cache)
    want = estimate_offline(setup.estimator_tables(setup.model(), cache), setup.estimator, dict(runs.channels),
                            runs.dt)
    after = runs.time >= 60.0
    for name, tol in (("est_u_eff", 0.01), ("est_delta_v", 2e-4), ("est_delta_h", 2e-4)):
        diff = est[name][:, after] - want[name][:, after]
        assert np.sqrt(np.mean(diff**2)) < tol, name  # uint16 packing of the exported channels only
    # and the estimates follow the actual rotor average, as on tlac's own runs
    assert abs(est["est_u_eff"][0, after].mean() - runs["u_eff"][0, after].mean()) < 0.3
    st = detector_statistics(est, 0.08, 60.0, 600.0)
    assert np.all(np.isfinite(st.u_f))
