"""Onboard actuator model: exact lag and rate limit."""

from __future__ import annotations

import math

import numpy as np

from autopilot.control import actuator_model


def test_small_step_is_exact_first_order_lag(ap_config):
    """GIVEN a 1 deg step (rate 20.2 deg/s < limits) WHEN stepped 0.1 s THEN the output is
    1 deg (1 - exp(-20.2 t)) exactly."""
    p = ap_config.actuator_model
    d = np.zeros(3)
    cmd = np.radians([1.0, 1.0, 1.0])
    for _ in range(25):
        d = actuator_model.actuator_kernel(d, cmd, 0.004, p.packed)
    np.testing.assert_allclose(d, cmd * (1 - math.exp(-20.2 * 0.1)), rtol=1e-12)


def test_large_step_is_rate_limited_and_clipped(ap_config):
    """GIVEN a 40 deg command WHEN stepped 0.1 s THEN each surface moved at its rate
    limit (60, 80, 120 deg/s) and never passes its position limit."""
    p = ap_config.actuator_model
    d = np.zeros(3)
    for _ in range(25):
        d = actuator_model.actuator_kernel(d, np.radians([40.0, 40.0, 40.0]), 0.004, p.packed)
    np.testing.assert_allclose(np.degrees(d), [6.0, 8.0, 12.0], rtol=1e-9)
    for _ in range(500):
        d = actuator_model.actuator_kernel(d, np.radians([40.0, 40.0, 40.0]), 0.004, p.packed)
    np.testing.assert_allclose(np.degrees(d), [25.0, 21.5, 30.0], atol=1e-6)
