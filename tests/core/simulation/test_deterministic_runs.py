"""IEC EOG and EWS cases through the runner (closed loop, 40 s): the stored actual rotor average
follows the hand-computed event (tests/core/wind/test_deterministic.py: V_gust = 5.41149 m/s,
A = 0.0380930 1/s at 12 m/s for the DTU 10 MW, class IA), and the calibrated estimator sees the
transient shear in the right plane with the right sign and size. (The packaged rotor is
178.33 m across, so its V_gust and A differ from the 178.3 m hand values in the 5th digit.)"""

import numpy as np
import pytest

from tlac_core.config import Case
from tlac_core.simulation.runner import run_batch
from tlac_core.simulation.setup import default_setup
from tlac_core.wind import deterministic as det

T0 = 15.0


@pytest.mark.slow
def test_eog_and_ews_closed_loop(tmp_path):
    cases = [Case(model="EOG", wind_speed=12.0, duration=40.0, transient=10.0, event_start=T0),
             Case(model="EWS", wind_speed=12.0, duration=40.0, transient=10.0, event_start=T0),
             Case(model="EWS", wind_speed=12.0, duration=40.0, transient=10.0, event_start=T0,
                  ews_shear="horizontal-")]
    setup = default_setup()
    d, zh = setup.turbine.rotor_diameter, setup.turbine.rotor.hub_height
    V_GUST, A = det.eog_gust_amplitude(12.0, d, zh), det.ews_amplitude(12.0, d, zh)  # noqa: N806
    assert (V_GUST, A) == pytest.approx((5.41149, 0.0380930), rel=2e-4)
    res = run_batch(setup, cases, tmp_path)
    t, ch = res.time, res.channels
    np.testing.assert_allclose(ch["u_eff"][0] - ch["u_eff"][0][0], det.eog_offset(t - T0, V_GUST), atol=2e-4)
    base_v = ch["delta_v"][1][0]  # the normal profile's own shear, before the event
    np.testing.assert_allclose(ch["delta_v"][1] - base_v, det.ews_shear(t - T0, A), atol=1e-6)
    np.testing.assert_allclose(ch["delta_h"][2], -det.ews_shear(t - T0, A), atol=1e-6)
    before = (t > 8.0) & (t < T0)
    for i, (q, other, sign) in enumerate((("delta_v", "delta_h", 1.0), ("delta_h", "delta_v", -1.0)), start=1):
        est = ch[f"est_{q}"][i] - np.mean(ch[f"est_{q}"][i][before])
        k = np.argmax(sign * est)
        assert sign * est[k] == pytest.approx(2 * A, rel=0.15), q  # 2 A at the event's middle, T0 + 6 s
        assert T0 + 6.0 <= t[k] <= T0 + 8.0, q  # the estimate lags the shear by the blade response
        cross = ch[f"est_{other}"][i] - np.mean(ch[f"est_{other}"][i][before])
        assert np.max(np.abs(cross[t > T0])) < 0.15 * 2 * A, q
    est_u = ch["est_u_eff"][0] - np.mean(ch["est_u_eff"][0][before])
    assert np.max(est_u) == pytest.approx(0.74 * V_GUST, rel=0.1)
