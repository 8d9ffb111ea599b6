"""Command filter: exact discretisation against the analytic step response."""

from __future__ import annotations

import math

import numpy as np

from autopilot.control import command_filter


def test_step_response_matches_analytic_second_order():
    """GIVEN wn = 4 rad/s, zeta = 0.8, a unit step held from rest WHEN stepped at 250 Hz
    THEN y_c(t) equals 1 - e^(-zeta wn t)(cos wd t + zeta/sqrt(1-zeta^2) sin wd t) and
    y_c' equals wn/sqrt(1-zeta^2) e^(-zeta wn t) sin wd t to round-off."""
    wn, z = 4.0, 0.8
    wd = wn * math.sqrt(1 - z * z)
    y_c, y_c_dot = np.zeros(3), np.zeros(3)
    dt = 0.004
    for k in range(1, 501):
        y_c, y_c_dot = command_filter.command_filter_kernel(
            y_c, y_c_dot, np.array([1.0, -2.0, 0.5]), dt, wn, z
        )
        t = k * dt
        env = math.exp(-z * wn * t)
        y = 1 - env * (math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))
        yd = wn / math.sqrt(1 - z * z) * env * math.sin(wd * t)
        np.testing.assert_allclose(y_c, np.array([1.0, -2.0, 0.5]) * y, atol=1e-12)
        np.testing.assert_allclose(y_c_dot, np.array([1.0, -2.0, 0.5]) * yd, atol=1e-11)
    # envelope of the residual at t = 2 s: e^(-zeta wn t) / sqrt(1 - zeta^2)
    assert abs(y_c[0] - 1.0) <= math.exp(-z * wn * 2.0) / math.sqrt(1 - z * z)
