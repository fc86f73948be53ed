"""The baseline's torque limits (DTU's DTUWEC build, shaft side) against hand computations.

Numbers from the DTU 10 MW tuning: K = 13013100 / 0.94 N m s^2, Omega_min = 0.628 rad/s, Omega_rated
= 1.005 rad/s, P_rated = 10 MW, eta = 0.94, r = 0.95 (constant 35), band 2 deg (constant 34). The
band edges: Omega_min / r = 0.66105 rad/s, (2r - 1) Omega_rated = 0.9045 rad/s, r Omega_rated =
0.95475 rad/s.
"""

import dataclasses
import math

import numpy as np
import pytest

from tlac_core.control.baseline import BaselineController, load_controller, torque_limits
from tlac_core.schema import ConfigError

K = 13013100 / 0.94
ETA = 0.94
W_MIN, W_RATED = 5.99696 * math.pi / 30, 9.59704 * math.pi / 30  # the TOML's rpm: 0.628 and 1.005 rad/s
W_OPEN, W_CLOSE, W_FULL = W_MIN / 0.95, 0.9 * W_RATED, 0.95 * W_RATED
BAND = math.radians(2.0)


@pytest.fixture(scope="module")
def p():
    return load_controller()


def _limits(p, omega, pitch=0.0, min_pitch=0.0, full_load=False, **kw):
    n = np.size(omega)
    return torque_limits(p, ETA, np.atleast_1d(np.asarray(omega, float)), np.full(n, pitch), np.full(n, min_pitch),
                         np.full(n, full_load), **kw)


def test_partial_load_limits_at_hand_computed_speeds(p):
    """At the minimum speed the torque may go from 0 to K (Omega_min / r)^2 = 6.0496e6 N m; halfway
    through the lower band the lower limit is half of K Omega^2; on the optimal curve both limits
    are K Omega^2; in the upper band the lower limit holds K (0.9 Omega_rated)^2 = 11.326e6 N m and
    the upper limit blends K Omega^2 into P / (eta Omega); at r Omega_rated both are P / (eta Omega)."""
    w_half = W_MIN + 0.5 * (W_OPEN - W_MIN)
    w_mid = 0.5 * (W_CLOSE + W_FULL)
    lim = _limits(p, [W_MIN, w_half, 0.8, w_mid, W_FULL])
    assert K * W_OPEN**2 == pytest.approx(6.0496e6, rel=1e-4)  # the hand numbers quoted above
    assert K * W_CLOSE**2 == pytest.approx(11.326e6, rel=1e-4)
    q_full = 10e6 / (ETA * np.array([W_MIN, w_half, 0.8, w_mid, W_FULL]))
    lower = [0.0, 0.5 * K * w_half**2, K * 0.64, K * W_CLOSE**2, q_full[4]]
    np.testing.assert_allclose(lim.lower, lower, rtol=1e-8, atol=1e-3)
    upper_mid = 0.5 * K * w_mid**2 + 0.5 * q_full[3]
    np.testing.assert_allclose(lim.upper, [K * W_OPEN**2, K * W_OPEN**2, K * 0.64, upper_mid, q_full[4]], rtol=1e-9)
    assert np.all(lim.switch == 0.0)


def test_full_load_switch_ramps_latches_and_releases(p):
    """Pitch 1 deg above the minimum: halfway (s = 0.5); 2 deg: latched (s = 1), and still 1 back at
    0.02 rad above the minimum; released at 0.005 rad above it (s = 0.005 / 0.0349 = 0.143).
    Latched, both limits are P / (eta max(Omega, Omega_min)) up to the pull-out torque 15.6e6 N m
    (below the minimum speed P / (eta Omega_min) = 16.94e6 N m is above it)."""
    min_pitch = 0.01
    steps = [(math.radians(1.0), 0.5, False), (BAND, 1.0, True), (0.02, 1.0, True), (0.005, 0.005 / BAND, False)]
    latch = np.array([False])
    for above, s_expected, latch_expected in steps:
        lim = _limits(p, 0.8, pitch=min_pitch + above, min_pitch=min_pitch, full_load=latch[0])
        latch = lim.full_load
        assert lim.switch[0] == pytest.approx(s_expected, rel=1e-9), above
        assert bool(latch[0]) is latch_expected, above
    q_full = 10e6 / (ETA * 0.8)
    lim = _limits(p, 0.8, pitch=math.radians(1.0), full_load=False)  # half-way: the average of both
    assert lim.upper[0] == pytest.approx(0.5 * K * 0.64 + 0.5 * q_full, rel=1e-9)
    lim = _limits(p, [0.5, 0.8], pitch=0.3, full_load=True)
    np.testing.assert_allclose(lim.lower, [15.6e6, q_full], rtol=1e-9)
    np.testing.assert_allclose(lim.upper, lim.lower, rtol=1e-12)


def test_limits_never_exceed_the_pull_out_torque_and_lower_never_above_upper(p):
    omega = np.linspace(0.3, 1.3, 201)
    for pitch, latch in ((0.0, False), (math.radians(1.0), False), (0.2, True)):
        lim = _limits(p, omega, pitch=pitch, full_load=latch)
        assert np.all(lim.lower <= lim.upper) and np.all(lim.upper <= 15.6e6)
        assert np.all(lim.lower >= 0.0)


def test_derated_limits_cap_the_power_at_the_setpoint(p):
    """P_sp = 0.8, torque strategy (limits around rated speed): at 0.9045 rad/s the uncapped law
    would allow K Omega^2 (9.6 MW); the cap keeps the power at 8 MW. Speed strategy (limits around
    Omega_ref = 1.005 x 0.8^(1/3) = 0.93289 rad/s): at r Omega_ref the limits are 8 MW of constant
    power. At P_sp = 1 passing the set-point changes nothing."""
    assert K * ETA * W_CLOSE**3 == pytest.approx(9.6e6, rel=0.01)
    lim = _limits(p, W_CLOSE, power_setpoint=0.8)
    assert lim.upper[0] * W_CLOSE * ETA == pytest.approx(8e6, rel=1e-9)
    w_ref = W_RATED * 0.8 ** (1 / 3)
    lim = _limits(p, 0.95 * w_ref, power_setpoint=0.8, speed_reference=w_ref)
    np.testing.assert_allclose(np.array([lim.lower[0], lim.upper[0]]) * 0.95 * w_ref * ETA, 8e6, rtol=1e-9)
    omega = np.linspace(0.5, 1.1, 61)
    a, b = _limits(p, omega), _limits(p, omega, power_setpoint=1.0, speed_reference=p.rated_speed)
    np.testing.assert_array_equal(a.upper, b.upper)
    np.testing.assert_array_equal(a.lower, b.lower)
    # derated, the power allowed by the upper limit never exceeds P_sp x the rated envelope's excess
    for p_sp in (0.5, 0.8, 0.95):
        capped = _limits(p, omega, power_setpoint=p_sp).upper * omega * ETA
        rated = _limits(p, omega).upper * omega * ETA
        assert np.all(capped <= (p_sp * 10e6 + np.maximum(rated - 10e6, 0.0)) * (1 + 1e-9))


def test_bad_limit_constants_are_refused(p):
    """r must lie in (0.5, 1), the band above the 0.01 rad release, and the two opening bands must
    not overlap (r = 0.6: Omega_min / r = 1.047 > (2r - 1) Omega_rated = 0.201 rad/s)."""
    for field, value in (("torque_limit_speed_ratio", 1.0), ("torque_limit_speed_ratio", 0.5),
                         ("torque_limit_speed_ratio", 0.6), ("full_load_pitch_band", 0.005)):
        with pytest.raises(ConfigError, match=field):
            dataclasses.replace(p, **{field: value})


def test_speed_strategy_stage_opens_its_limits_around_the_derated_reference(p):
    """The stage with the speed strategy at P_sp = 0.8 (Omega_ref = 0.93289 rad/s), held at 0.85
    rad/s (below the reference: the torque PI pushes down onto the lower limit) at minimum pitch:
    the torque stops at K (0.9 Omega_ref)^2 = 9.756e6 N m; limits around rated speed would stop it
    at K (0.85)^2 = 10.00e6 N m."""
    w_ref = W_RATED * 0.8 ** (1 / 3)
    floor = K * (0.9 * w_ref) ** 2
    signals = {"rotor_speed": np.array([0.85]), "pitch": np.array([0.0]), "hub_wind_speed": np.array([10.0]),
               "generator_torque_reference": np.array([floor]), "power_setpoint": np.array([0.8])}
    stage = BaselineController(p, ETA, "speed")
    stage.reset(signals, 0.05)
    for _ in range(3):
        stage.step(signals)
    assert signals["generator_torque_reference"][0] == pytest.approx(floor, rel=1e-6)
    assert floor == pytest.approx(9.756e6, rel=1e-3)
