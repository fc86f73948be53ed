"""The real DTUWEC stage (extra ``dtuwec``): its files, the generator-servo convention read from DTU's
own ``generator_servo.so``, private library copies, and the warm-up.

Skipped when the extra is not installed, unless ``TLAC_REQUIRE_DTUWEC=1`` (set by test.sh), which
turns the skip into a failure.
"""

import ctypes
import math

import numpy as np
import pytest

from tests.support import dtuwec_files
from tlac_core.control import dtuwec
from tlac_core.control.baseline import load_controller, ramp


def _files():
    return dtuwec_files()


@pytest.fixture(scope="module")
def files():
    return _files()


def _servo_run(files, q_ref, omega, n_steps, dt=0.01):
    """Drive a private copy of generator_servo.so with the HAWC2 htc constants (array 1: time,
    torque reference, LSS speed, shaft moment) and return its last output array."""
    servo = files.servo_constants()
    lib = dtuwec.private_copy(files.servo, files, "init_generator_servo",
                              [servo.get(i + 1, 0.0) for i in range(7)])
    update = dtuwec._update_routine(lib, "update_generator_servo")
    inp, out = np.zeros(100), np.zeros(100)
    for k in range(1, n_steps + 1):
        inp[:4] = k * dt, q_ref, omega, 0.0
        update(inp.ctypes.data, out.ctypes.data)
    return out


def test_htc_constants_are_the_published_dtuwec_tuning(files):
    """The shipped htc holds the DTU 10 MW tuning the baseline TOML quotes (v9 constants)."""
    c, s = files.constants(), files.servo_constants()
    assert (c[1], c[2], c[3], c[4]) == (10000.0, 0.628, 1.005, 15.6e6)
    assert (c[11], c[12], c[13], c[16], c[17]) == (13013100.0, 0.683456e8, 0.153367e8, 1.06713, 0.242445)
    assert (s[3], s[4]) == (15.6e6, 0.94)


def test_generator_servo_puts_reference_over_efficiency_on_the_shaft(files):
    """DTU's generator_servo.so (20 Hz, 0.9 damping, settled after 10 s): a 5 MN m reference at
    0.9 rad/s gives 5e6 / 0.94 N m on the low-speed shaft and 5e6 x 0.9 W electrical, so the
    DTUWEC's torque reference is the electrical-side torque."""
    out = _servo_run(files, 5.0e6, 0.9, 1000)
    assert -out[0] == pytest.approx(5.0e6 / 0.94, rel=1e-9)  # output 1: LSS torque (negative)
    assert out[1] == pytest.approx(5.0e6 * 0.9, rel=1e-9)  # output 2: electrical power
    assert out[6] == pytest.approx(0.94)  # output 7: efficiency
    # above the pull-out torque the shaft torque is capped at 15.6e6 N m before the efficiency
    out = _servo_run(files, 15.0e6, 1.0, 1000)
    assert -out[0] == pytest.approx(15.6e6, rel=1e-9)
    assert out[1] == pytest.approx(15.6e6 * 0.94, rel=1e-9)


def test_baseline_toml_holds_the_dtuwec_constants_at_the_shaft(files):
    """The baseline's torque reference is the shaft torque, so its K and torque PI gains are the
    DTUWEC's divided by the servo's efficiency; the shaft torque cap is the servo's pull-out torque."""
    p, c, s = load_controller(), files.constants(), files.servo_constants()
    eta = s[4]
    assert p.optimal_gain * eta == pytest.approx(c[11], rel=1e-6)
    assert p.torque_kp * eta == pytest.approx(c[12], rel=1e-5)
    assert p.torque_ki * eta == pytest.approx(c[13], rel=1e-5)
    assert p.max_torque_rate * eta == pytest.approx(c[4] / (c[33] + 0.01), rel=1e-4)
    assert p.max_generator_torque == s[3]
    assert (p.rated_speed, p.min_speed) == (pytest.approx(c[3], rel=1e-5), pytest.approx(c[2], rel=1e-5))
    assert p.torque_limit_speed_ratio == pytest.approx(c[35] * 0.01)  # constant 35 in %
    assert p.full_load_pitch_band == pytest.approx(math.radians(c[34]))  # constant 34 in deg


def test_build_switch_spline_is_the_linear_ramp_of_the_baseline(files):
    """The build's own switch_spline (exported by the library), which blends its torque limits, is
    linear between its end points: 0.25 at a quarter (the public source's cubic gives 0.156)."""
    c = files.constants()
    lib = dtuwec.private_copy(files.controller, files, "init_regulation_advanced",
                              [c.get(i + 1, 0.0) for i in range(100)])
    fn = lib.dtu_we_controller_fcns_mp_switch_spline_
    fn.restype = ctypes.c_double

    def spline(x, a, b):
        return fn(*(ctypes.byref(ctypes.c_double(v)) for v in (x, a, b)))

    for a, b in ((0.0, 1.0), (0.628, 0.628 / 0.95), (0.9045, 0.95475)):
        xs = a + (b - a) * np.array([-0.5, 0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 1.5])
        np.testing.assert_allclose([spline(x, a, b) for x in xs], [ramp(x, a, b) for x in xs], atol=1e-12)
    assert spline(0.25, 0.0, 1.0) == pytest.approx(0.25)


def _signals(omega, pitch, wind, power):
    n = len(omega)
    return {"rotor_speed": np.asarray(omega, float), "pitch": np.asarray(pitch, float),
            "hub_wind_speed": np.asarray(wind, float), "power_electrical": np.asarray(power, float),
            "tower_top_velocity": np.zeros(n), "generator_torque_reference": np.zeros(n)}


def _drive(stage, signals, n_steps):
    torque = []
    for _ in range(n_steps):
        stage.step(signals)
        torque.append(signals["generator_torque_reference"].copy())
    return np.array(torque)


def test_each_case_has_its_own_library_state(files):
    """Two cases in one batch give, bit for bit, what each gives alone (a shared Fortran state
    would mix their filters and integrators)."""
    a = _signals([0.70], [0.0], [8.0], [3.0e6])
    b = _signals([0.95], [0.05], [11.0], [9.0e6])
    both = _signals([0.70, 0.95], [0.0, 0.05], [8.0, 11.0], [3.0e6, 9.0e6])
    out = []
    for sig in (a, b, both):
        stage = dtuwec.DtuwecController(files, warmup=5.0)
        stage.reset(sig, 0.05)
        out.append(_drive(stage, sig, 100))
    assert not np.allclose(out[0][:, 0], out[1][:, 0])
    np.testing.assert_array_equal(out[2][:, 0], out[0][:, 0])
    np.testing.assert_array_equal(out[2][:, 1], out[1][:, 0])


def test_warm_up_hands_over_at_the_initial_operating_point(files):
    """Below rated (0.75 rad/s, K Omega^2 region) the shaft torque demand is K Omega^2 / eta; above
    rated (16 m/s, 12.43 deg, rated speed) the pitch demand is the initial pitch and the shaft torque
    P_rated / (eta Omega_rated): the DTUWEC starts where our initial state is."""
    k, eta, rated = 13013100.0, 0.94, 1.005
    sig = _signals([0.75, rated], [0.0, math.radians(12.43)], [9.0, 16.0], [k * 0.75**3, 10e6])
    stage = dtuwec.DtuwecController(files)
    stage.reset(sig, 0.05)
    assert sig["dtuwec_status"].tolist() == [0.0, 0.0]
    assert sig["generator_torque_reference"][0] == pytest.approx(k * 0.75**2 / eta, rel=1e-3)
    assert sig["generator_torque_reference"][1] == pytest.approx(10e6 / (eta * rated), rel=1e-3)
    assert math.degrees(sig["pitch_reference"][1]) == pytest.approx(12.43, abs=0.02)
    assert math.degrees(sig["pitch_reference"][0]) == pytest.approx(0.0, abs=0.01)


def test_missing_extra_names_the_install_command(monkeypatch):
    monkeypatch.setattr(dtuwec.importlib_util, "find_spec", lambda name: None)
    with pytest.raises(dtuwec.DtuwecUnavailable, match=r"tlac\[dtuwec\]"):
        dtuwec.find_dtuwec()


def test_type2_constants_reads_one_named_block():
    text = """begin type2_dll; name a ; begin init ;
      constant 1 2.5 ; x
    end init ;
    end type2_dll;
    begin type2_dll;
      name b ;
      begin init ;
        constant   1  -1e3  ; y
        constant 12 7 ;
      end init ;"""
    assert dtuwec.type2_constants(text, "b") == {1: -1000.0, 12: 7.0}
    with pytest.raises(ValueError, match="'c'"):
        dtuwec.type2_constants(text, "c")


def test_setup_hook_selects_the_dtuwec_and_keys_its_runs_apart(files, model, monkeypatch):
    from tlac_core.control.baseline import BaselineController
    from tlac_core.schema import ConfigError
    from tlac_core.simulation import setup as setup_mod
    monkeypatch.setattr(setup_mod, "WindEstimator", lambda tables, config: "estimator")  # no tables needed
    monkeypatch.setattr(setup_mod.Setup, "estimator_tables", lambda self, model, cache_dir=None: None)
    base, oracle = setup_mod.default_setup(), setup_mod.default_setup(controller_stage="dtuwec")
    assert oracle.controller_name == "dtuwec" and base.controller_name == "baseline"
    assert oracle.digest != base.digest
    assert isinstance(oracle.stages(model, [])[-1], dtuwec.DtuwecController)
    assert isinstance(base.stages(model, [])[-1], BaselineController)
    with pytest.raises(ConfigError, match="controller_stage"):
        setup_mod.default_setup(controller_stage="openfast")


def test_tlac_setup_refuses_the_dtuwec():
    from tlac_core.control.tlac import TlacParams
    from tlac_core.schema import ConfigError
    from tlac_core.simulation.setup import default_setup
    from tlac_core.simulation.tlac_setup import TlacSetup
    base = default_setup()
    with pytest.raises(ConfigError, match="controller_stage"):
        TlacSetup(turbine=base.turbine, controller=base.controller, controller_stage="dtuwec",
                  tlac=TlacParams(), thresholds=object(), cutoff=0.1)


def test_no_update_input_takes_a_power_reference(files):
    """Above rated (16 m/s), an extra input 13..60 set to 5 MW (a would-be power reference) for 10 s:
    13-15 add to the blade pitch demands (so the probe sees inputs), none changes the torque
    demand or the power reference output; input 12 is the last measurement the build reads."""
    extra = list(range(12, 60))  # 0-based indices of inputs 13..60
    n = 1 + len(extra)
    sig = _signals([1.005] * n, [math.radians(12.43)] * n, [16.0] * n, [10e6] * n)
    stage = dtuwec.DtuwecController(files, warmup=30.0)
    stage.reset(sig, 0.05)
    for _ in range(200):
        for case, idx in enumerate(extra, start=1):
            stage.inp[case, idx] = 5e6
        stage.step(sig)
    out = stage.out
    changed_pitch = [idx + 1 for case, idx in enumerate(extra, start=1) if out[case, 1] != out[0, 1]]
    assert changed_pitch == [13]  # blade 1; 14 and 15 act on blades 2 and 3
    assert out[1:4, 2:4].max() > out[0, 2]
    np.testing.assert_array_equal(out[1:, 0], out[0, 0])  # torque demand
    np.testing.assert_array_equal(out[1:, 4], out[0, 4])  # power reference output
