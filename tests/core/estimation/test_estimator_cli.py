"""``tlac check estimator`` and ``tlac calibrate`` through the command line (steady shear cases).

The check's numbers are measured against the exactly imposed shear of steady deterministic cases
(no turbulence), an independent reference: the raw estimator's gain there is 0.82-3.6 and its
cross-coupling 14-106 % over 6-24 m/s (README), so the limits fail without the calibration."""

import json
from pathlib import Path

import pytest

from tlac_core.cli import main


@pytest.mark.slow
def test_check_estimator_meets_the_issue_limits(tmp_path, capsys):
    """Issue 16: gain 0.95-1.05 on delta_v and delta_h, cross-coupling below 5 % at every wind
    speed 6-24 m/s, resultant with no shear below 0.002 1/s, with the packaged calibration."""
    rc = main(["check", "estimator", "--wind-speeds", "6:24:2", "--json", "--cache-dir", str(tmp_path)])
    out = json.loads(capsys.readouterr().out)
    rows = {r["wind_speed"]: r for r in out["rows"]}
    assert sorted(rows) == [6.0 + 2 * i for i in range(10)]
    for u, r in rows.items():
        assert 0.95 <= r["gain_delta_v"] <= 1.05, (u, r)
        assert 0.95 <= r["gain_delta_h"] <= 1.05, (u, r)
        assert r["cross_coupling"] < 0.05, (u, r)
        assert r["no_shear_resultant"] < 0.002, (u, r)
    assert out["ok"] and rc == 0


@pytest.mark.slow
def test_check_estimator_fails_without_the_gain_and_phase(tmp_path, capsys):
    """The packaged offsets without the gain and phase miss the limits (exit code 1)."""
    from tlac_core.estimation.calibration import load_estimator_config, write_estimator_config

    cfg = load_estimator_config()
    path = tmp_path / "offsets_only.toml"
    write_estimator_config(cfg.replace(shear_gain=(), shear_phase=()), path)
    rc = main(["check", "estimator", "--wind-speeds", "8,20", "--json", "--estimator", str(path), "--cache-dir",
               str(tmp_path)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 1 and not out["ok"]
    assert [r["ok"] for r in out["rows"]] == [False, False]


@pytest.mark.slow
def test_calibrate_is_reproducible_and_records_the_setup(tmp_path, capsys):
    """Two runs of `tlac calibrate` (each in a fresh store) write the same table, which records
    the default setup's calibration digest and reads (in the shipped format) back."""
    from tlac_core.estimation.calibration import load_estimator_config
    from tlac_core.simulation.setup import default_setup

    texts = []
    for i in range(2):
        out = tmp_path / f"est{i}.toml"
        assert main(["calibrate", "--wind-speeds", "8,12", "--duration", "60", "--output", str(out), "--cache-dir",
                     str(tmp_path / f"store{i}"), "--json"]) == 0
        texts.append(out.read_text())
    capsys.readouterr()
    assert texts[0] == texts[1]
    cfg = load_estimator_config(tmp_path / "est0.toml")
    assert cfg.setup_digest == default_setup().calibration_digest
    assert len(cfg.wind_speeds) == 2 and all(0.5 < g < 1.5 for g in cfg.shear_gain)


def test_bad_input_names_the_option(tmp_path, capsys):
    assert main(["check", "estimator", "--wind-speeds", "2:5:1", "--cache-dir", str(tmp_path)]) == 2
    assert "--wind-speeds" in capsys.readouterr().err
    assert main(["calibrate", "--shear", "0.5", "--cache-dir", str(tmp_path), "--output",
                 str(Path(tmp_path) / "x.toml")]) == 2
    assert "--shear" in capsys.readouterr().err
