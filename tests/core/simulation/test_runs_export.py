"""``tlac simulate`` + ``tlac runs export`` on a steady shear set (issue 16): one CSV per case
named by its label, time_s and every stored channel, and the estimate of an imposed shear."""

import csv

import numpy as np
import pytest

from tlac_core.cli import main
from tlac_core.cli.runs import file_stem

SET = """
[cases]
name = "steady-shear-export"
models = ["steady"]
wind_speeds = [8.0, 12.0, 16.0, 20.0]
seeds = [0]
directions_deg = [0.0]
vertical_shear_per_s = [0.03]
duration = 120.0
transient = 60.0
"""


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], float)


@pytest.mark.slow
def test_steady_shear_estimate_through_simulate_and_export(tmp_path, capsys):
    """Mean est_delta_v over the second half within 5 % of the imposed 0.03 1/s at 8, 12, 16 and
    20 m/s; the actual delta_v column is the imposed 0.03 and delta_h 0; time_s steps 0.1 s."""
    toml = tmp_path / "set.toml"
    toml.write_text(SET)
    store = str(tmp_path / "store")
    assert main(["simulate", "--set", str(toml), "--json", "--cache-dir", store]) == 0
    out = tmp_path / "csv"
    assert main(["runs", "export", "--set", str(toml), "--controller", "baseline", "--format", "csv", "--output",
                 str(out), "--cache-dir", store, "--json"]) == 0
    files = sorted(p.name for p in out.iterdir())
    from tlac_core.store import Store

    stored = sorted(k for e in Store(store).entries() for k in Store(store).get(e["key"]).arrays if k != "time")
    n_entries = len(list(Store(store).entries()))
    assert files == sorted(f"steady_{u}mps_dv+0.03_dh+0_+0deg.csv" for u in (8, 12, 16, 20))
    entries = {e["summary"]["wind_speed"]: Store(store).get(e["key"]) for e in Store(store).entries()}
    for u in (8, 12, 16, 20):
        header, data = read_csv(out / f"steady_{u}mps_dv+0.03_dh+0_+0deg.csv")
        for name in ("rotor_speed", "est_delta_v", "pitch"):  # the stored samples, in order
            np.testing.assert_allclose(data[:, header.index(name)], entries[float(u)][name], rtol=1e-8, atol=1e-12)
        assert header[0] == "time_s" and {"est_delta_v", "delta_v", "rotor_speed", "est_delta_h"} <= set(header)
        assert sorted(header[1:] * n_entries) == stored  # every stored channel, by its stored name
        col = {name: data[:, i] for i, name in enumerate(header)}
        np.testing.assert_allclose(np.diff(col["time_s"]), 0.1, atol=1e-6)
        np.testing.assert_allclose(col["delta_v"], 0.03, atol=1e-7)
        np.testing.assert_allclose(col["delta_h"], 0.0, atol=1e-7)
        half = col["time_s"] >= 60.0
        assert np.mean(col["est_delta_v"][half]) == pytest.approx(0.03, rel=0.05), u


def test_export_errors(tmp_path, capsys):
    toml = tmp_path / "set.toml"
    toml.write_text(SET)
    args = ["runs", "export", "--set", str(toml), "--output", str(tmp_path / "o"), "--cache-dir", str(tmp_path)]
    assert main([*args, "--format", "parquet"]) == 2
    assert "--format" in capsys.readouterr().err
    assert main(args) == 2  # nothing simulated yet
    err = capsys.readouterr().err
    assert "tlac simulate" in err and not (tmp_path / "o").exists()
    assert main([*args, "--controller", "tlac"]) == 2  # its thresholds need the stored baseline runs
    assert "tlac simulate" in capsys.readouterr().err and not (tmp_path / "o").exists()
    assert main([*args, "--params", "p.toml"]) == 2
    assert "--params" in capsys.readouterr().err


def test_file_stem():
    assert file_stem("NTM 12 m/s s1 +0deg") == "NTM_12mps_s1_+0deg"
    assert file_stem("EWS 12 m/s vertical+ t100 -8deg") == "EWS_12mps_vertical+_t100_-8deg"
