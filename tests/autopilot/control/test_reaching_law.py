"""Reaching law eq. (14): saturation and anti-windup."""

from __future__ import annotations

import numpy as np

from autopilot.control.reaching_law import (
    integrate_with_anti_windup,
    reaching_integrand,
    saturate_command,
)

LIMITS = np.radians([25.0, 21.5, 30.0])
G2 = np.array([[0.0, -48.0, 8.0], [-12.6, 0.0, 0.0], [0.0, -2.3, -3.9]])


def test_u2_stays_bounded_while_surface_on_limit():
    """GIVEN a persistent positive S that drives the elevator (axis q) beyond +25 deg
    WHEN the integral is stepped 10 s THEN the elevator share of u2 stops growing once the
    limit is reached, while the aileron share (not on its limit) keeps integrating."""
    nu = np.zeros(3)
    g2_inv = np.linalg.inv(G2)
    u1 = np.array([0.3, 0.0, 0.0])
    w = reaching_integrand(np.zeros(3), np.array([0.0, -1.0, 0.0]), np.full(3, 0.5), 5.0,
                           3.0, np.full(3, 5.0), np.full(3, 0.1))
    history = []
    for _ in range(2500):
        u2 = -g2_inv @ nu
        nu = integrate_with_anti_windup(nu, w, 0.004, G2, g2_inv, u1 + u2, LIMITS)
        history.append(u2)
    history = np.array(history)
    elevator_total = u1[0] + history[:, 0]
    assert elevator_total.max() < LIMITS[0] + 0.01
    assert abs(history[-1, 0] - history[-500, 0]) < 1e-12
    cmd = saturate_command(u1 + history[-1], LIMITS)
    assert np.all(np.abs(cmd) <= LIMITS)


def test_without_saturation_integral_is_plain():
    """GIVEN commands inside the limits WHEN stepped THEN nu advances by w dt exactly."""
    g2_inv = np.linalg.inv(G2)
    w = np.array([0.1, -0.2, 0.3])
    nu = integrate_with_anti_windup(np.zeros(3), w, 0.004, G2, g2_inv, np.zeros(3), LIMITS)
    np.testing.assert_allclose(nu, w * 0.004, atol=1e-15)


def test_integrand_terms_match_eq_14():
    """GIVEN e2' = 8, S = -2 WHEN evaluated THEN w = rho2/(a rho1) 8^(1/3) + k2 S - k3."""
    w = reaching_integrand(np.full(3, 8.0), np.full(3, -2.0), np.full(3, 0.5), 5.0, 3.0,
                           np.full(3, 5.0), np.full(3, 0.1))
    np.testing.assert_allclose(w, 3.0 / 2.5 * 2.0 - 10.0 - 0.1)
