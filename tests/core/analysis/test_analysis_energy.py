"""Energy per case, losses per DLC / wind speed, the AEP-weighted loss by hand, derating events."""

import math

import numpy as np
import pytest
from analysis_synthetic import TIME, make_runs

from tlac_core.analysis import aep_loss, derating_events, energy_loss, energy_table, match_cases
from tlac_core.schema import ConfigError

SPECS = [("NTM", 10.0, 1, 0.0), ("NTM", 12.0, 1, 0.0), ("NTM", 14.0, 1, 0.0), ("ETM", 12.0, 1, 0.0)]
P_BASE = np.array([6.0e6, 10.0e6, 10.0e6, 10.0e6])  # constant electrical power per case [W]
DERATE = np.array([1.0, 0.9, 1.0, 0.8])  # TLAC: NTM 12 m/s at 90 %, ETM 12 m/s at 80 %, whole run


def _pair(order=(0, 1, 2, 3)):
    ones = np.ones((4, TIME.size))
    base = make_runs({"power_electrical": P_BASE[:, None] * ones}, SPECS)
    idx = list(order)
    tlac = make_runs({"power_electrical": (P_BASE * DERATE)[idx, None] * ones,
                      "power_setpoint": DERATE[idx, None] * ones}, [SPECS[i] for i in idx])
    return base, tlac


def test_energy_per_case_is_power_times_600_s():
    e = energy_table(_pair()[0])
    np.testing.assert_allclose(e["energy"], P_BASE * 600.0, rtol=1e-12)
    np.testing.assert_allclose(e["duration"], 600.0)


def test_losses_per_dlc_and_wind_speed_with_cases_in_another_order():
    base, tlac = _pair(order=(3, 1, 0, 2))
    loss = energy_loss(base, tlac)
    np.testing.assert_allclose(loss.per_case["loss"], [0.0, 6.0e8, 0.0, 12.0e8], rtol=1e-12)
    by = loss.by_dlc.set_index("dlc")
    # NTM: 6e8 J of (6 + 10 + 10) MW x 600 s = 1.56e10 J -> 3.846 %; ETM: 20 %
    assert by.loc["1.2", "loss"] == pytest.approx(6.0e8) and by.loc["1.2", "n_cases"] == 3
    assert by.loc["1.2", "loss_percent"] == pytest.approx(100 * 6.0e8 / 1.56e10)
    assert by.loc["1.3", "loss_percent"] == pytest.approx(20.0)
    ws = loss.by_wind_speed.set_index(["dlc", "wind_speed"])
    assert ws.loc[("1.2", 12.0), "loss_percent"] == pytest.approx(10.0)
    assert ws.loc[("1.2", 14.0), "loss"] == 0.0


def test_aep_weighted_loss_by_hand():
    base, tlac = _pair()
    res = aep_loss(base, tlac, turbine_class="I")
    # Class I: V_ave = 0.2 x 50 = 10 m/s. Speeds 10, 12, 14 -> bins [9, 11], [11, 13], [13, 15].
    # F(v) = 1 - exp(-pi/4 (v/10)^2):
    #   p10 = exp(-pi/4 0.81) - exp(-pi/4 1.21) = 0.529 - 0.387 = 0.14270
    #   p12 = exp(-pi/4 1.21) - exp(-pi/4 1.69) = 0.387 - 0.265 = 0.12143
    #   p14 = exp(-pi/4 1.69) - exp(-pi/4 2.25) = 0.265 - 0.171 = 0.09437
    g = [math.exp(-math.pi / 4 * (v / 10.0) ** 2) for v in (9, 11, 13, 15)]
    p10, p12, p14 = g[0] - g[1], g[1] - g[2], g[2] - g[3]
    assert (p10, p12, p14) == pytest.approx((0.14270, 0.12143, 0.09437), abs=1e-5)
    # mean power: baseline 6, 10, 10 MW; TLAC 6, 9, 10 MW (only NTM counts)
    seconds = 8766 * 3600
    aep_b = seconds * (6e6 * p10 + 10e6 * p12 + 10e6 * p14)  # 3.0141e6 W x 3.156e7 s = 9.512e13 J
    aep_t = seconds * (6e6 * p10 + 9e6 * p12 + 10e6 * p14)
    assert res.aep_baseline == pytest.approx(aep_b, rel=1e-12)
    assert res.aep_tlac == pytest.approx(aep_t, rel=1e-12)
    # loss = 1e6 x p12 / (6e6 p10 + 10e6 p12 + 10e6 p14) = 0.12143 / 3.01414 = 4.029 %
    by_hand = 100 * 1e6 * p12 / (6e6 * p10 + 10e6 * p12 + 10e6 * p14)
    assert res.loss_percent == pytest.approx(by_hand, rel=1e-10)
    assert res.loss_percent == pytest.approx(4.0286, abs=1e-3)
    assert res.v_ave == 10.0
    np.testing.assert_allclose(res.table[["bin_lo", "bin_hi"]].to_numpy(), [[9, 11], [11, 13], [13, 15]])
    # the ETM loss is reported apart, unweighted
    assert res.etm_loss_percent == pytest.approx(20.0)
    assert res.etm.set_index("wind_speed").loc[12.0, "loss_percent"] == pytest.approx(20.0)
    # explicit edges and V_ave
    res2 = aep_loss(base, tlac, v_ave=8.5, bin_edges=(8, 11, 13, 16))
    g2 = [math.exp(-math.pi / 4 * (v / 8.5) ** 2) for v in (8, 11, 13, 16)]
    assert res2.table["probability"].tolist() == pytest.approx([g2[0] - g2[1], g2[1] - g2[2], g2[2] - g2[3]])


def test_mismatched_cases_raise_config_error():
    base, tlac = _pair()
    other = make_runs(dict(tlac.channels), SPECS[:3] + [("ETM", 12.0, 2, 0.0)])  # seed 2 instead of 1
    with pytest.raises(ConfigError, match="unmatched"):
        energy_loss(base, other)
    with pytest.raises(ConfigError, match="tlac"):
        match_cases(base, tlac.select([True, True, True, False]))
    dup = make_runs(dict(tlac.channels), SPECS[:3] + [SPECS[0]])
    with pytest.raises(ConfigError, match="duplicate"):
        energy_loss(base, dup)
    with pytest.raises(ConfigError, match="turbine_class"):
        aep_loss(base, tlac, turbine_class="IV")
    with pytest.raises(ConfigError, match="bin_edges"):
        aep_loss(base, tlac, bin_edges=(9, 11, 13))
    with pytest.raises(ConfigError, match="v_ave"):
        aep_loss(base, tlac, v_ave=-1.0)


def test_derating_events_start_duration_and_energy():
    specs = SPECS[1:2]
    p = 10.0e6
    sp = np.ones((1, TIME.size))
    sp[0, (TIME >= 200 - 1e-9) & (TIME < 250 - 1e-9)] = 0.8  # 500 samples
    sp[0, (TIME >= 400 - 1e-9) & (TIME < 410.5 - 1e-9)] = 0.9  # 105 samples
    sp[0, (TIME >= 50 - 1e-9) & (TIME < 60 - 1e-9)] = 0.5  # in the transient: not counted
    active = (sp < 1).astype(float)
    base = make_runs({"power_electrical": np.full((1, TIME.size), p)}, specs)
    tlac = make_runs({"power_electrical": p * sp, "power_setpoint": sp, "tlac_active": active}, specs)
    ev = derating_events(tlac, base)
    assert len(ev) == 2
    np.testing.assert_allclose(ev["t_start"], [200.0, 400.0], atol=1e-9)
    np.testing.assert_allclose(ev["duration"], [50.0, 10.5], atol=1e-9)
    np.testing.assert_allclose(ev["t_end"], [250.0, 410.5], atol=1e-9)
    np.testing.assert_allclose(ev["setpoint_min"], [0.8, 0.9])
    # 0.2 x 10 MW x 50 s = 1e8 J; 0.1 x 10 MW x 10.5 s = 1.05e7 J
    np.testing.assert_allclose(ev["energy_lost"], [1.0e8, 1.05e7], rtol=1e-9)
    np.testing.assert_allclose(ev["energy_baseline"], [5.0e8, 1.05e8], rtol=1e-9)
    ev2 = derating_events(tlac, base, signal="tlac_active")
    np.testing.assert_allclose(ev2["energy_lost"], ev["energy_lost"])
    assert ev2["setpoint_min"].isna().all()
    none = derating_events(make_runs({"power_electrical": base["power_electrical"],
                                      "power_setpoint": np.ones((1, TIME.size))}, specs), base)
    assert none.empty and "energy_lost" in none.columns
    with pytest.raises(ConfigError, match="signal"):
        derating_events(base, base)
