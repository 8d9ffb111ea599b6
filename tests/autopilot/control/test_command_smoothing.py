"""The command smoothing shared by both controllers: rate limiter and low-passes, analytic."""

import math

import numpy as np
import pytest

from autopilot.control.gains import CommandSmoothing
from autopilot.control.outer_loop import low_pass
from autopilot.control.reaching_law import (
    Saturation,
    integrate_with_anti_windup,
    rate_limit_command,
)
from autopilot.errors import FieldError

DT = 0.004
G2 = np.diag([-20.0, -30.0, 10.0])
LIMITS = np.radians([25.0, 21.5, 30.0])
NO_GAP = np.full(3, math.inf)


def test_a_ramp_faster_than_the_limit_comes_out_at_the_limit_and_catches_up():
    """GIVEN an elevator command ramping at 120 deg/s and held at 20 deg from 1/6 s on,
    through a 60 deg/s limiter THEN the output ramps at exactly 60 deg/s (0.24 deg per
    4-ms step) until it meets the held 20 deg at 1/3 s, then equals it; the aileron, a
    40 deg/s ramp within its 80 deg/s, passes through unchanged."""
    rate = np.radians([60.0, 80.0, 120.0])
    prev = np.zeros(3)
    out = []
    for k in range(1, 151):
        t = k * DT
        u = np.radians([min(120.0 * t, 20.0), 40.0 * t, 0.0])
        prev = rate_limit_command(u, prev, rate, DT)
        out.append(prev.copy())
    out = np.degrees(np.array(out))
    steps = np.diff(np.concatenate([[0.0], out[:, 0]]))
    n_ramp = int(round(20.0 / 0.24))  # 83.33: 83 full steps, then the last partial one
    np.testing.assert_allclose(steps[:n_ramp], 0.24, rtol=1e-12)
    assert out[n_ramp, 0] == pytest.approx(20.0, abs=1e-12)
    np.testing.assert_allclose(out[n_ramp:, 0], 20.0, atol=1e-12)
    np.testing.assert_allclose(out[:, 1], 40.0 * DT * np.arange(1, 151), rtol=1e-12)


def test_an_infinite_rate_is_no_limiter_bit_for_bit():
    """GIVEN rate inf THEN the output is the input itself (the paper's law unchanged)."""
    u = np.array([0.1, -0.3, 1e-17])
    assert np.array_equal(rate_limit_command(u, np.zeros(3), NO_GAP, DT), u)


def test_a_first_order_low_pass_step_response_is_1_minus_exp():
    """GIVEN tau = 48 ms (12 steps) and a unit step held from t = 0 THEN after 12 steps the
    output is 1 - exp(-1) = 0.632 (the discretisation is exact for a held input); tau = 0
    passes the input through."""
    y = np.zeros(3)
    for _ in range(12):
        y = low_pass(y, np.ones(3), DT, 12 * DT)
    np.testing.assert_allclose(y, 1.0 - math.exp(-1.0), rtol=1e-12)
    assert np.array_equal(low_pass(y, np.full(3, 2.5), DT, 0.0), np.full(3, 2.5))


def test_the_anti_windup_sees_the_rate_limited_command():
    """GIVEN an integrand pushing the elevator further toward a command the rate limiter
    holds back (clipped 5 deg, sent 1 deg) THEN the elevator share of u2 stays put while
    the other surfaces integrate; pulling back (the opposite integrand) integrates."""
    g2_inv = np.linalg.inv(G2)
    w = np.array([1.0, 0.5, 0.2])  # du2 = -g2^-1 w dt: elevator +
    assert (-g2_inv @ w)[0] > 0
    u = np.radians([5.0, 0.0, 0.0])
    sent = np.radians([1.0, 0.0, 0.0])
    nu = integrate_with_anti_windup(
        np.zeros(3), w, DT, G2, g2_inv, Saturation(u, LIMITS, u, NO_GAP), sent
    )
    du2 = -g2_inv @ nu
    assert du2[0] == 0.0
    np.testing.assert_allclose(du2[1:], (-g2_inv @ (w * DT))[1:], rtol=1e-12)
    back = integrate_with_anti_windup(
        np.zeros(3), -w, DT, G2, g2_inv, Saturation(u, LIMITS, u, NO_GAP), sent
    )
    np.testing.assert_allclose(back, -w * DT, rtol=1e-12)


def test_smoothing_ranges_are_checked():
    """GIVEN a negative time constant or a zero rate fraction THEN FieldError names it."""
    with pytest.raises(FieldError, match="x2c_dot_tau_s"):
        CommandSmoothing(x2c_dot_tau_s=-0.01)
    with pytest.raises(FieldError, match="command_rate_fraction"):
        CommandSmoothing(command_rate_fraction=0.0)
    rates = CommandSmoothing(command_rate_fraction=0.5).command_rate_rad_s(np.array([1.0, 2, 4]))
    np.testing.assert_allclose(rates, [0.5, 1.0, 2.0])
