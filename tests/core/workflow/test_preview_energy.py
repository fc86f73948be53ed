"""The replay preview's energy estimate against the closed loop (slow: short physics runs).

A cut-down reference set (NTM + ETM at 12 and 14 m/s, seeds 1-2, 300 s) and three parameter
sets; the full grid on the reference set is ``tests/bench/bench_preview_energy.py``. The
estimate must stay within the error the README states for it, and be exactly 0 with p_lim = 1.
"""

import pytest

from tlac_core.config import Case
from tlac_core.control.tlac import TlacParams, preset
from tlac_core.simulation.setup import default_setup
from tlac_core.store import Store
from tlac_core.workflow.reports import tlac_report
from tlac_core.workflow.tlac import run_tlac

pytestmark = pytest.mark.slow

#: the preview's stated error on these 300 s runs [percentage points of the DLC's energy] (README,
#: "Energy": measured up to 1.03 pp, paper preset in ETM; on the 700 s reference set within 0.15 pp)
STATED_ERROR_PP = 1.5


def test_preview_energy_estimate_holds_its_stated_error(tmp_path):
    setup = default_setup()
    cases = [Case(model=m, wind_speed=u, seed=s, duration=300.0, transient=100.0)
             for m in ("NTM", "ETM") for u in (12.0, 14.0) for s in (1, 2)]
    store = Store(tmp_path / "s")
    grid = {"paper": preset("paper"), "default": TlacParams(t_bl=200.0), "no derating": TlacParams(p_lim=1.0,
                                                                                                  long_buffer=False)}
    for name, params in grid.items():
        # in-sample: the point here is replay vs closed loop, not where the thresholds come from
        run = run_tlac(store, params, cases, setup, cache_dir=tmp_path / "c", thresholds="in-sample")
        closed = tlac_report(run.baseline, run.tlac, n_boot=0)["energy_loss_pct"]
        for dlc in ("ntm", "etm"):
            est = run.replay.by_dlc[dlc]["energy_cost_pct"]
            print(f"{name} {dlc}: preview {est:.3f} %, closed loop {closed[dlc]:.3f} %")
            assert abs(est - closed[dlc]) <= STATED_ERROR_PP, (name, dlc, est, closed[dlc])
            if name == "no derating":
                assert est == 0.0 and abs(closed[dlc]) < 1e-9
