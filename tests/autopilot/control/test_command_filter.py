"""Command filter: exact discretisation against the analytic step response."""

from __future__ import annotations

import math

import numpy as np

from autopilot.control import command_filter
from autopilot.control.types import CommandFilterGains


def test_step_response_matches_analytic_second_order():
    """GIVEN wn = 4 rad/s, zeta = 0.8, a unit step held from rest WHEN stepped at 250 Hz
    THEN y_c(t) equals 1 - e^(-zeta wn t)(cos wd t + zeta/sqrt(1-zeta^2) sin wd t) and
    y_c' equals wn/sqrt(1-zeta^2) e^(-zeta wn t) sin wd t to round-off."""
    gains = CommandFilterGains(4.0, 0.8)
    wn, z = 4.0, 0.8
    wd = wn * math.sqrt(1 - z * z)
    state = command_filter.CommandFilterState(np.zeros(3), np.zeros(3))
    dt = 0.004
    for k in range(1, 501):
        state, out = command_filter.step(state, np.array([1.0, -2.0, 0.5]), dt, gains)
        t = k * dt
        env = math.exp(-z * wn * t)
        y = 1 - env * (math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))
        yd = wn / math.sqrt(1 - z * z) * env * math.sin(wd * t)
        np.testing.assert_allclose(out.y_c_rad, np.array([1.0, -2.0, 0.5]) * y, atol=1e-12)
        np.testing.assert_allclose(out.y_c_dot_rad_s, np.array([1.0, -2.0, 0.5]) * yd, atol=1e-11)
    # envelope of the residual at t = 2 s: e^(-zeta wn t) / sqrt(1 - zeta^2)
    assert abs(out.y_c_rad[0] - 1.0) <= math.exp(-z * wn * 2.0) / math.sqrt(1 - z * z)


def test_second_derivative_is_the_continuous_right_hand_side():
    """GIVEN any state WHEN stepped THEN y_c'' = wn^2 (y_d - y_c) - 2 zeta wn y_c'."""
    gains = CommandFilterGains(4.0, 0.8)
    state = command_filter.CommandFilterState(
        np.array([0.1, 0.0, -0.2]), np.array([0.3, -0.1, 0.0])
    )
    _, out = command_filter.step(state, np.array([0.5, 0.0, 0.0]), 0.004, gains)
    expect = 16.0 * (np.array([0.5, 0.0, 0.0]) - out.y_c_rad) - 6.4 * out.y_c_dot_rad_s
    np.testing.assert_allclose(out.y_c_ddot_rad_s2, expect, atol=1e-12)
