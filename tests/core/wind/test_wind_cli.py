"""``tlac wind``: one-line errors with exit code 2 for bad input, and the JSON report checked
against figures recomputed from the cached box with plain numpy."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tlac_core.cli import main

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--class", "D"], "--class: got 'D'; allowed: one of 'A+', 'A', 'B', 'C'"),
        (["--model", "XTM"], "--model: got 'XTM'; allowed: one of 'NTM', 'ETM'"),
        (["--wind-speed", "0"], "--wind-speed: got 0.0; allowed: a number >= 3 m/s and <= 25 m/s"),
        (["--wind-speed", "-4"], "--wind-speed"),
        (["--wind-speed", "fast"], "--wind-speed: got 'fast'"),
        (["--seed", "1.5"], "--seed: got '1.5'; allowed: an integer >= 0"),
        (["--seed", "-2"], "--seed: got -2"),
        (["--direction", "45"], "--direction: got 45.0; allowed: a number >= -30 deg and <= 30 deg"),
        (["--turbine-class", "IV"], "--turbine-class: got 'IV'; allowed: one of 'I', 'II', 'III'"),
        (["--nx", "2047"], "--nx: got 2047; allowed: an even number of points"),
        (["--nx", "1000.5"], "--nx"),
        (["--probe", "0,0"], "--probe: got '0,0'; allowed: together with --csv FILE"),
        (["--csv", "out.csv"], "--csv: got 'out.csv'; allowed: together with at least one --probe Y,Z"),
        (["--probe", "3", "--csv", "p.csv"], "--probe: got '3'; allowed: Y,Z: two finite numbers"),
        (["--probe", "1,2,3", "--csv", "p.csv"], "--probe: got '1,2,3'"),
        (["--probe", "a,b", "--csv", "p.csv"], "--probe: got 'a,b'"),
        (["--probe", "0,nan", "--csv", "p.csv"], "--probe: got '0,nan'"),
        (["--probe", "0,0", "--probe", "0,97", "--csv", "p.csv"],
         "--probe: got '0,97'; allowed: a point inside the box: |Y| <= 96 m and |Z| <= 96 m"),
        (["--probe=-96.5,0", "--csv", "p.csv"], "--probe: got '-96.5,0'"),
        (["--probe", "0,0", "--csv", "/nonexistent-dir/p.csv"], "--csv: got '/nonexistent-dir/p.csv'"),
    ],
)
def test_bad_input_is_one_line_exit_2(args, fragment, capsys, tmp_path):
    """Unknown class/model, wind speed <= 0, non-integer seed, box too short: exit code 2 and a
    single stderr line naming the option and what is allowed (no box is generated)."""
    assert main(["wind", "--cache-dir", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tlac wind: error: ")
    assert fragment in err
    assert not (tmp_path / "wind").exists()


def test_subprocess_error_has_no_traceback(tmp_path):
    """The same through a real process: exit code 2, no traceback; argparse errors also exit 2."""
    cmd = [sys.executable, "-c", "import sys; from tlac_core.cli import main; sys.exit(main(sys.argv[1:]))"]
    bad = (["wind", "--seed", "x"], ["wind", "--model", "ETM", "--wind-speed", "0"], ["wind", "--seed"])
    for args in bad:
        p = subprocess.run(cmd + args + ["--cache-dir", str(tmp_path)], cwd=ROOT, capture_output=True,
                           text=True, timeout=60)
        assert p.returncode == 2, p.stderr
        assert "Traceback" not in p.stderr and p.stderr.strip()


def test_json_report_matches_the_box(tmp_path, capsys):
    """--json on a short box (1500 x 33 x 33, 150 s at 12 m/s: dx = U T / nx = 1.2 m, so each 0.1 s
    sample is one box plane): sigma_1 is the IEC value; the hub sigmas equal those of sigma_1 times
    the hub node (on the grid: 33 nodes); U_eff, delta mean/std and I_eff equal the plain disk-node fit
    (mean, sum y u / sum y^2, sum z u / sum z^2) of the mean profile plus scaled box after 50 s.
    A second run reads the cache."""
    args = ["wind", "--model", "NTM", "--wind-speed", "12", "--seed", "3", "--nx", "1500",
            "--duration", "150", "--transient", "50", "--cache-dir", str(tmp_path), "--json"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    for key in ("sigma_1_mps", "sigma_u_mps", "sigma_v_mps", "sigma_w_mps", "box_shape", "box_spacing_m",
                "generation_s", "u_eff_mean_mps", "i_eff", "delta_mean_per_s", "delta_std_per_s"):
        assert key in r
    assert r["sigma_1_mps"] == pytest.approx(0.16 * (0.75 * 12 + 5.6))
    assert r["box_shape"] == [1500, 33, 33] and r["box_spacing_m"] == pytest.approx([1.2, 6.0, 6.0])
    assert r["from_cache"] is False and r["generation_s"] > 0
    unit = np.moveaxis(np.load(r["cache_file"]), -1, 0).astype(float)  # the file is node-major
    unit = unit[:, np.arange(1501) % 1500]  # t = 150 s is plane 1500, i.e. plane 0 (periodic)
    s1 = r["sigma_1_mps"]
    hub = s1 * unit[:, :, 16, 16]
    assert r["sigma_u_mps"] == pytest.approx(hub[0].std(), rel=1e-5)
    assert r["sigma_v_mps"] == pytest.approx(hub[1].std(), rel=1e-5)
    assert r["sigma_w_mps"] == pytest.approx(hub[2].std(), rel=1e-5)
    c = (np.arange(33) - 16.0) * 6.0
    yy, zz = np.meshgrid(c, c, indexing="ij")
    inside = yy**2 + zz**2 <= (178.3 / 2) ** 2
    u = 12.0 * ((119.0 + zz) / 119.0) ** 0.2 + s1 * unit[0, 500:]
    u_eff = u[:, inside].mean(axis=1)
    dh = (u[:, inside] * yy[inside]).sum(1) / (yy[inside] ** 2).sum()
    dv = (u[:, inside] * zz[inside]).sum(1) / (zz[inside] ** 2).sum()
    delta = np.hypot(dh, dv)
    assert r["u_eff_mean_mps"] == pytest.approx(u_eff.mean(), rel=1e-6)
    assert r["i_eff"] == pytest.approx(u_eff.std() / u_eff.mean(), rel=1e-4)
    assert r["delta_mean_per_s"] == pytest.approx(delta.mean(), rel=1e-4)
    assert r["delta_std_per_s"] == pytest.approx(delta.std(), rel=1e-3)
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["from_cache"] is True and again["sigma_u_mps"] == r["sigma_u_mps"]


def test_text_report(tmp_path, capsys):
    """Without --json the report is readable text with sigma_1 and the rotor-average line."""
    assert main(["wind", "--model", "ETM", "--wind-speed", "10", "--nx", "1024", "--duration", "100",
                 "--transient", "20", "--cache-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "sigma_1        3.3843 m/s (IEC ETM)" in out and "rotor average" in out


def test_probe_csv_holds_the_box_at_the_probe_nodes(tmp_path, capsys):
    """--probe 0,0 --probe 12,-6 --csv on a 1500-point box at 12 m/s for 150 s (dx = 1.2 m: every
    0.1 s row is one box plane; both probes on nodes): the header is time_s then u/v/w_mps_K per
    probe in the order given, and each value is the plain box node (y = 12 m is node 16 + 2, y to
    the left; z = -6 m node 16 - 1) times sigma_1, u plus the power-law mean wind at its height."""
    csv = tmp_path / "probes.csv"
    args = ["wind", "--wind-speed", "12", "--seed", "2", "--nx", "1500", "--duration", "150", "--transient", "50",
            "--cache-dir", str(tmp_path), "--json", "--probe", "0,0", "--probe", "12,-6", "--csv", str(csv)]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    header = csv.read_text().splitlines()[0].split(",")
    assert header == ["time_s", "u_mps_1", "v_mps_1", "w_mps_1", "u_mps_2", "v_mps_2", "w_mps_2"]
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert table.shape == (1501, 7)
    assert np.allclose(table[:, 0], np.arange(1501) * 0.1, atol=1e-4)
    unit = np.moveaxis(np.load(r["cache_file"]), -1, 0).astype(float)[:, np.arange(1501) % 1500]
    s1 = r["sigma_1_mps"]
    for k, (iy, iz, z) in enumerate([(16, 16, 0.0), (18, 15, -6.0)]):
        mean = 12.0 * ((119.0 + z) / 119.0) ** 0.2
        expect = np.stack([mean + s1 * unit[0, :, iy, iz], s1 * unit[1, :, iy, iz], s1 * unit[2, :, iy, iz]], 1)
        assert np.allclose(table[:, 1 + 3 * k:4 + 3 * k], expect, atol=2e-6), k
