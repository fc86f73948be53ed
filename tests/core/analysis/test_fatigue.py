"""DELs by rainflow: a hand count, analytic sines, the library on a long signal, lifetime weighting."""

import math

import numpy as np
import pytest
import rainflow
from analysis_synthetic import TIME, make_runs

from tlac_core.analysis.energy import rayleigh_bin_probability
from tlac_core.analysis.fatigue import (
    damage_equivalent_load,
    damage_rates,
    damage_sum,
    del_change,
    lifetime_del,
    rainflow_cycles,
    reversals,
)
from tlac_core.schema import ConfigError

# ASTM E1049-85 fig. 6 / table 4: the rainflow count of this history, by hand: ranges 3 (half),
# 4 (one and a half), 6 (half), 8 (one), 9 (half).
ASTM = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0]
ASTM_COUNT = {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


def _counted(x) -> dict[float, float]:
    s, n = rainflow_cycles(x)
    out: dict[float, float] = {}
    for si, ni in zip(s, n, strict=True):
        out[round(float(si), 9)] = out.get(round(float(si), 9), 0.0) + float(ni)
    return out


def test_hand_counted_rainflow_on_a_short_signal():
    assert _counted(ASTM) == ASTM_COUNT
    # the same history sampled densely, with a plateau: same reversals, same count
    dense = np.concatenate([np.linspace(a, b, 7)[:-1] for a, b in zip(ASTM[:-1], ASTM[1:], strict=True)]
                           + [[ASTM[-1], ASTM[-1]]])
    dense = np.insert(dense, 10, dense[10])  # a repeated sample inside a rising leg
    np.testing.assert_array_equal(reversals(dense), ASTM)
    assert _counted(dense) == ASTM_COUNT
    # sum n S^m by hand: m = 1: 1.5 + 6 + 3 + 8 + 4.5 = 23; m = 2: 4.5 + 24 + 18 + 64 + 40.5 = 151
    assert damage_sum(ASTM, 1.0) == pytest.approx(23.0)
    assert damage_sum(ASTM, 2.0) == pytest.approx(151.0)
    assert damage_equivalent_load(ASTM, 2.0, duration=8.0) == pytest.approx(math.sqrt(151.0 / 8.0))


def test_del_of_a_sine_is_its_range_times_the_cycle_rate():
    # k full periods of A cos(2 pi f t) starting and ending at a crest: k cycles of range 2A
    a, f, m = 3.0e7, 0.2, 4.0
    t = np.arange(0, 600.0 + 1e-9, 0.1)
    x = a * np.cos(2 * np.pi * f * t)
    assert damage_equivalent_load(x, m, duration=600.0) == pytest.approx(2 * a * f ** (1 / m), rel=1e-6)
    # with a phase, the residue adds two half cycles of up to the full range: within 1 %
    y = a * np.sin(2 * np.pi * f * t + 0.4)
    assert damage_equivalent_load(y, m, duration=600.0) == pytest.approx(2 * a * f ** (1 / m), rel=0.01)


def test_the_library_on_a_long_signal_and_narrow_band_theory():
    rng = np.random.default_rng(7)
    t = np.arange(0, 3600.0, 0.1)
    freqs = np.linspace(0.24, 0.26, 40)  # narrow band around 0.25 Hz
    amp = np.full(freqs.size, 1.0)
    x = (amp[:, None] * np.cos(2 * np.pi * freqs[:, None] * t + rng.uniform(0, 2 * np.pi, freqs.size)[:, None])
         ).sum(axis=0)
    # our reversal pre-pass changes nothing in the library's count on the raw signal
    s, n = rainflow_cycles(x)
    ref = rainflow.count_cycles(x.tolist())
    for m in (4.0, 10.0):
        assert np.sum(n * s ** m) == pytest.approx(sum(c * r ** m for r, c in ref), rel=1e-12)
    # narrow-band Gaussian: ranges 2 x Rayleigh(sigma) at the zero up-crossing rate nu0, so
    # E[S^m] = (2 sqrt(2) sigma)^m Gamma(1 + m/2): DEL = (nu0 E[S^m])^(1/m) at 1 Hz
    sigma = math.sqrt(0.5 * np.sum(amp ** 2))
    nu0 = math.sqrt(np.sum(amp ** 2 * freqs ** 2) / np.sum(amp ** 2))
    m = 4.0
    theory = (nu0 * (2 * math.sqrt(2) * sigma) ** m * math.gamma(1 + m / 2)) ** (1 / m)
    assert damage_equivalent_load(x, m, duration=3600.0) == pytest.approx(theory, rel=0.05)


def _fatigue_runs(amp_by_speed, blades=(1.0, 1.0, 1.0), shaft=None):
    specs, tower, moop, tilt, yaw, phi = [], [], [], [], [], []
    f = 0.2  # crests at t = 100 s and t = 700 s: 120 periods after the transient
    omega = 2 * np.pi * 0.15
    for k, (v, a) in enumerate(amp_by_speed):
        specs.append(("NTM", v, k + 1, 0.0))
        tower.append(a * np.cos(2 * np.pi * f * TIME))
        moop.append([b * a * np.cos(2 * np.pi * f * TIME) for b in blades])
        tilt.append(np.full(TIME.size, shaft if shaft else 0.0))
        yaw.append(np.zeros(TIME.size))
        phi.append(np.mod(omega * TIME, 2 * np.pi))
    moop = np.array(moop)
    ch = {"tower_base_fa": np.array(tower), "blade_root_moop_1": moop[:, 0], "blade_root_moop_2": moop[:, 1],
          "blade_root_moop_3": moop[:, 2], "shaft_tilt": np.array(tilt), "shaft_yaw": np.array(yaw),
          "azimuth": np.array(phi), "power_electrical": np.full((len(specs), TIME.size), 5e6)}
    return make_runs(ch, specs)


def test_lifetime_weighting_by_hand_on_two_bins():
    a10, a12 = 2.0e7, 3.0e7
    runs = _fatigue_runs([(10.0, a10), (12.0, a12)], blades=(1.0, 2.0, 0.5))
    rates = damage_rates(runs)
    # 120 cycles of range 2A in 600 s
    d10, d12 = 120 * (2 * a10) ** 4 / 600.0, 120 * (2 * a12) ** 4 / 600.0
    np.testing.assert_allclose(rates["tower_fa"], [d10, d12], rtol=1e-9)
    # blades: mean damage rate over the three blades
    blade = np.mean([b ** 10 for b in (1.0, 2.0, 0.5)]) * 120 * (2 * np.array([a10, a12])) ** 10 / 600.0
    np.testing.assert_allclose(rates["blade_flap"], blade, rtol=1e-9)
    # bins 9-11 and 11-13 m/s, Rayleigh with V_ave = 0.2 x 50 m/s (class I), by hand
    F = [1 - math.exp(-math.pi / 4 * (v / 10.0) ** 2) for v in (9.0, 11.0, 13.0)]
    p10, p12 = F[1] - F[0], F[2] - F[1]
    np.testing.assert_allclose(rayleigh_bin_probability([9, 11, 13], 10.0), [p10, p12], rtol=1e-12)
    expected = ((p10 * d10 + p12 * d12) / (p10 + p12)) ** 0.25
    assert lifetime_del(rates, "tower_fa", "I") == pytest.approx(expected, rel=1e-9)
    # class III (V_ave 7.5 m/s) puts more weight on 10 m/s: a lower lifetime DEL
    assert lifetime_del(rates, "tower_fa", "III") < expected


def test_shaft_del_is_the_rotating_bending_of_the_stationary_moment():
    # a constant tilt moment M seen by a fibre turning at 0.15 Hz: a full reversal each turn
    m_tilt = 4.0e6
    runs = _fatigue_runs([(10.0, 1e7)], shaft=m_tilt)
    rate = damage_rates(runs)["shaft"].iloc[0]
    assert rate ** 0.25 == pytest.approx(2 * m_tilt * 0.15 ** 0.25, rel=0.01)


def test_del_change_and_its_interval():
    base = _fatigue_runs([(10.0, 2.0e7), (12.0, 3.0e7)] * 3)
    lower = _fatigue_runs([(10.0, 0.9 * 2.0e7), (12.0, 0.9 * 3.0e7)] * 3)
    ch = del_change(base, lower, n_boot=50, seed=1)
    for name in ("tower_fa", "blade_flap"):
        assert ch.change_pct[name] == pytest.approx(-10.0, abs=1e-6)  # DEL is linear in the amplitude
        assert ch.ci[name][0] == pytest.approx(-10.0, abs=1e-6) and ch.ci[name][1] == pytest.approx(-10.0, abs=1e-6)
    with pytest.raises(ConfigError, match="m"):
        damage_sum(ASTM, 0.0)


def test_del_interval_is_the_seed_bootstrap_of_the_lifetime_del():
    # 3 seeds x 2 speeds with different amplitudes; the interval by brute force over the same draws
    amps_b = [(10.0, 2.0e7), (12.0, 3.0e7), (10.0, 2.4e7), (12.0, 2.6e7), (10.0, 1.8e7), (12.0, 3.3e7)]
    amps_t = [(v, a * f) for (v, a), f in zip(amps_b, (0.95, 0.9, 1.0, 0.97, 0.92, 0.99), strict=True)]
    base, tlac = _fatigue_runs(amps_b), _fatigue_runs(amps_t)
    seeds = np.array([1, 1, 2, 2, 3, 3])  # _fatigue_runs numbers cases 1..6: pair them into 3 seeds
    for r in (base, tlac):
        r.cases["seed"] = seeds
    ch = del_change(base, tlac, n_boot=40, seed=5)
    rb, rt = damage_rates(base), damage_rates(tlac)
    draws = np.random.default_rng(5).integers(0, 3, (40, 3))
    vals = []
    for d in draws:
        rows = np.concatenate([np.flatnonzero(seeds == s + 1) for s in d])
        if len(set(rb["wind_speed"].iloc[rows])) < 2:
            continue
        vals.append(100 * (lifetime_del(rt.iloc[rows], "tower_fa") / lifetime_del(rb.iloc[rows], "tower_fa") - 1))
    np.testing.assert_allclose(ch.ci["tower_fa"], np.quantile(vals, [0.05, 0.95]), rtol=1e-9)
    assert ch.ci["tower_fa"][0] < ch.change_pct["tower_fa"] < ch.ci["tower_fa"][1]
