"""TLAC in the loop: replay vs closed loop, and the outcome on ETM at 14 m/s (slow: short runs)."""

import numpy as np
import pytest

from tlac_core.config import BoxConfig, Case
from tlac_core.control.tlac import TlacParams
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.reports import derated_fractions, tlac_report
from tlac_core.workflow.tlac import run_tlac

pytestmark = pytest.mark.slow


def test_replay_and_closed_loop_agree_on_the_first_trigger(tmp_path):
    """Before the first trigger the closed loop is the baseline (P_sp = 1), so the detector sees
    the same estimates; the replay runs on the stored 10 Hz signals, the loop at 20 Hz."""
    setup = default_setup(box=BoxConfig(nx=2048))
    cases = [Case(model=m, wind_speed=14.0, seed=s, duration=170.0, transient=40.0)
             for m in ("NTM", "ETM") for s in (1, 2)]
    params = TlacParams(t_bs=30.0, t_bl=120.0, quantile=0.6, long_buffer=False)
    run = run_tlac(Store(tmp_path / "s"), params, cases, setup, cache_dir=tmp_path / "c", thresholds="in-sample")
    replay_first = run.replay.first_trigger
    loop = run.tlac
    after = loop.time >= 40.0
    derated = (loop["power_setpoint"] < 1 - 1e-9) & after
    loop_first = np.where(derated.any(1), loop.time[np.argmax(derated, 1)], np.nan)
    triggered = np.isfinite(replay_first) & np.isfinite(loop_first)
    assert triggered.sum() >= 2, (replay_first, loop_first)
    np.testing.assert_allclose(loop_first[triggered], replay_first[triggered], atol=1.0)
    np.testing.assert_array_equal(np.isfinite(replay_first), np.isfinite(loop_first))


def test_default_tlac_lowers_the_etm_14_tower_extreme(tmp_path):
    """Outcome check on ETM 14 m/s with default parameters (thresholds over NTM + ETM at 14 m/s,
    2 seeds each, 700 s): the largest tower-bottom fore-aft moment of the ETM cases drops; the
    NTM derated time fraction is printed (reported, not forced)."""
    setup = default_setup()
    cases = [Case(model=m, wind_speed=14.0, seed=s) for m in ("NTM", "ETM") for s in (1, 2)]
    # in-sample: the held-out threshold set (3 speeds x 6 seeds x 2 models) would triple the runs here
    run = run_tlac(Store(tmp_path / "s"), TlacParams(), cases, setup, cache_dir=tmp_path / "c", thresholds="in-sample")
    assert run.threshold_mode == "in-sample" and run.threshold_seeds == run.evaluation_seeds == (1, 2)
    etm = (run.baseline.cases["model"] == "ETM").to_numpy()
    after = run.baseline.time >= 100.0
    base_max = run.baseline["tower_base_fa"][etm][:, after].max()
    tlac_max = run.tlac["tower_base_fa"][etm][:, after].max()
    fractions = derated_fractions(run.tlac)
    print(f"ETM 14 m/s max tower-bottom FA: baseline {base_max / 1e6:.1f} MN m, TLAC {tlac_max / 1e6:.1f} MN m; "
          f"derated NTM {fractions['ntm']:.3f}, ETM {fractions['etm']:.3f}")
    assert tlac_max < base_max
    assert fractions["etm"] > fractions["ntm"]
    rep = tlac_report(run.baseline, run.tlac, replay_s=run.replay.elapsed_s, n_boot=20)  # `tlac report --json`
    assert {"load_change_pct", "energy_loss_pct", "derated_fraction", "replay_s"} <= set(rep)
    assert set(rep["load_change_pct"]) == {"tower_fa", "blade_flap", "shaft"}
    assert all(set(v) == {"p0.1", "p0.01"} for v in rep["load_change_pct"].values())
    assert set(rep["energy_loss_pct"]) == {"ntm", "etm", "aep"} and rep["energy_loss_pct"]["etm"] > 0
    assert rep["replay_s"] < 0.3


def test_a_run_without_the_replay_stores_what_a_full_run_reads(tmp_path):
    """`tlac simulate --controller tlac` leaves out the replay and, with held-out thresholds, the
    evaluated set's baseline runs: the same thresholds, the same closed-loop runs stored."""
    setup = default_setup(box=BoxConfig(nx=2048))
    cases = [Case(model=m, wind_speed=14.0, seed=s, duration=170.0, transient=40.0)
             for m in ("NTM", "ETM") for s in (1, 2)]
    held_out = [Case(model=c.model, wind_speed=14.0, seed=c.seed + 2, duration=170.0, transient=40.0) for c in cases]
    params = TlacParams(t_bs=30.0, t_bl=120.0, quantile=0.6, long_buffer=False)
    store, cache = Store(tmp_path / "s"), tmp_path / "c"
    quick = run_tlac(store, params, cases, setup, cache_dir=cache, threshold_cases=held_out, replay=False,
                     load_closed_loop=False)
    assert quick.replay is None and quick.baseline is None and quick.tlac is None
    assert quick.baseline_summary.computed == quick.tlac_summary.computed == 4
    full = run_tlac(store, params, cases, setup, cache_dir=cache, threshold_cases=held_out)
    assert full.tlac_summary.computed == 0 and full.prepared.setup.digest == quick.prepared.setup.digest
    assert full.replay is not None and full.baseline.n_cases == full.tlac.n_cases == 4
