"""segment_table: the six 100 s segments per case, their statistics against numpy, the energy
against a hand computation."""

import numpy as np
import pytest
from analysis_synthetic import TIME, make_runs

from tlac_core.analysis import segment_bounds, segment_table
from tlac_core.schema import ConfigError

SPECS = [("NTM", 12.0, 1, 0.0), ("ETM", 12.0, 1, 8.0)]
P_CONST = (5.0e6, 8.0e6)  # constant electrical power of each case [W]


def _runs(with_tlac=True):
    rng = np.random.default_rng(7)
    n, nt = 2, TIME.size
    ch = {
        "u_eff": 12 + np.sin(2 * np.pi * 0.01 * TIME) + rng.normal(0, 1, (n, nt)),
        "est_u_eff": 12 + rng.normal(0, 0.8, (n, nt)),
        "delta_h": rng.normal(0, 0.02, (n, nt)), "delta_v": rng.normal(0.03, 0.02, (n, nt)),
        "est_delta_h": rng.normal(0, 0.015, (n, nt)), "est_delta_v": rng.normal(0.03, 0.015, (n, nt)),
        "tower_base_fa": rng.normal(1e8, 2e7, (n, nt)),
        "shaft_resultant": np.abs(rng.normal(0, 5e6, (n, nt))),
        **{f"blade_root_moop_{b}": rng.normal(2e7, 5e6, (n, nt)) for b in (1, 2, 3)},
        "generator_torque": rng.normal(1e5, 1e3, (n, nt)),
        "rotor_speed": np.ones((n, nt)),
        "power_electrical": np.array(P_CONST)[:, None] * np.ones((n, nt)),
    }
    if with_tlac:
        active = np.zeros((n, nt))
        active[1, (TIME >= 150) & (TIME < 175)] = 1.0  # 25 s of segment 0 of case 1
        ch["tlac_active"] = active
    return make_runs(ch, SPECS)


def test_two_cases_give_twelve_segments_with_their_start_times():
    table = segment_table(_runs())
    assert len(table) == 12
    assert table["case"].tolist() == [0] * 6 + [1] * 6
    assert table["segment"].tolist() == list(range(6)) * 2
    np.testing.assert_allclose(table["t_start"], [100, 200, 300, 400, 500, 600] * 2, atol=1e-9)
    assert table["model"].tolist() == ["NTM"] * 6 + ["ETM"] * 6
    assert (table["n_samples"] == 1000).all()


def test_statistics_equal_numpy_over_each_segment():
    runs = _runs()
    table = segment_table(runs)
    for _, row in table.iterrows():
        i, t0 = int(row["case"]), row["t_start"]
        sel = (TIME >= t0 - 1e-9) & (TIME < t0 + 100 - 1e-9)  # [t0, t0 + 100 s)
        assert sel.sum() == 1000
        for name in ("tower_base_fa", "shaft_resultant", "blade_root_moop_2", "generator_torque"):
            assert row[f"{name}_max"] == runs[name][i, sel].max()
            assert row[f"{name}_min"] == runs[name][i, sel].min()
        blades = np.stack([runs[f"blade_root_moop_{b}"][i, sel] for b in (1, 2, 3)])
        assert row["blade_root_moop_max"] == blades.max() and row["blade_root_moop_min"] == blades.min()
        u, est = runs["u_eff"][i, sel], runs["est_u_eff"][i, sel]
        assert row["u_eff_mean"] == pytest.approx(u.mean(), rel=1e-12)
        assert row["est_u_eff_mean"] == pytest.approx(est.mean(), rel=1e-12)
        assert row["I_eff"] == pytest.approx(u.std() / u.mean(), rel=1e-12)
        assert row["est_I_eff"] == pytest.approx(est.std() / est.mean(), rel=1e-12)
        d = np.sqrt(runs["delta_h"][i, sel] ** 2 + runs["delta_v"][i, sel] ** 2)
        e = np.sqrt(runs["est_delta_h"][i, sel] ** 2 + runs["est_delta_v"][i, sel] ** 2)
        assert row["delta_mean"] == pytest.approx(d.mean(), rel=1e-12)
        assert row["delta_std"] == pytest.approx(d.std(), rel=1e-12)
        assert row["est_delta_mean"] == pytest.approx(e.mean(), rel=1e-12)
        assert row["est_delta_std"] == pytest.approx(e.std(), rel=1e-12)
    assert "rotor_speed_max" not in table.columns  # rad/s is not a load


def test_energy_of_constant_power_and_tlac_fraction():
    table = segment_table(_runs())
    # constant P over 100 s: E = P * 100 s -> 5e8 J and 8e8 J per segment
    np.testing.assert_allclose(table["energy"], [5.0e8] * 6 + [8.0e8] * 6, rtol=1e-12)
    np.testing.assert_allclose(table["power_mean"], [5.0e6] * 6 + [8.0e6] * 6, rtol=1e-12)
    frac = table["tlac_active_fraction"].to_numpy()
    assert frac[6] == pytest.approx(0.25)  # 250 of 1000 samples
    assert np.all(frac[[0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11]] == 0)
    assert table.attrs["units"]["energy"] == "J" and table.attrs["units"]["tower_base_fa_max"] == "N m"


def test_missing_channels_give_nan_columns():
    runs = _runs(with_tlac=False)
    table = segment_table(runs)
    assert table["tlac_active_fraction"].isna().all()
    only_power = make_runs({"power_electrical": runs["power_electrical"]}, SPECS)
    t2 = segment_table(only_power)
    assert t2["I_eff"].isna().all() and t2["est_delta_std"].isna().all()
    assert not any(c.endswith("_max") for c in t2.columns)


def test_reference_set_size_gives_216_segments():
    specs = [(m, v, s, d) for m in ("NTM", "ETM") for v in (10, 12, 14) for s, d in
             zip(range(1, 7), (-8, -8, 0, 0, 8, 8), strict=True)]
    runs = make_runs({"power_electrical": np.ones((36, TIME.size))}, specs)
    assert len(segment_table(runs)) == 216


def test_bad_input_raises_config_error():
    runs = _runs()
    with pytest.raises(ConfigError, match="segment_length"):
        segment_bounds(runs, 100.05)
    with pytest.raises(ConfigError, match="segment_length"):
        segment_bounds(runs, 700.0)
    with pytest.raises(ConfigError, match="segment_length"):
        segment_bounds(runs, -1.0)
    bad = dict(runs.channels)
    bad["tower_base_fa"] = bad["tower_base_fa"].copy()
    bad["tower_base_fa"][0, 3000] = np.nan
    with pytest.raises(ConfigError, match="tower_base_fa"):
        segment_table(make_runs(bad, SPECS))
