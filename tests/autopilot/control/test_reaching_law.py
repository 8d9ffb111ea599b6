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
NO_RATE_GAP = np.full(3, np.inf)
#: Gap of the F-16 servos' rate saturation: rate limit / 20.2 rad/s (Stevens & Lewis).
SERVO_GAP = np.radians([60.0, 80.0, 120.0]) / 20.2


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
        nu = integrate_with_anti_windup(nu, w, 0.004, G2, g2_inv, u1 + u2, LIMITS,
                                         u1 + u2, NO_RATE_GAP)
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
    nu = integrate_with_anti_windup(np.zeros(3), w, 0.004, G2, g2_inv, np.zeros(3), LIMITS,
                                    np.zeros(3), NO_RATE_GAP)
    np.testing.assert_allclose(nu, w * 0.004, atol=1e-15)


def test_integrand_terms_match_eq_14():
    """GIVEN e2' = 8, S = -2 WHEN evaluated THEN w = rho2/(a rho1) 8^(1/3) + k2 S - k3."""
    w = reaching_integrand(np.full(3, 8.0), np.full(3, -2.0), np.full(3, 0.5), 5.0, 3.0,
                           np.full(3, 5.0), np.full(3, 0.1))
    np.testing.assert_allclose(w, 3.0 / 2.5 * 2.0 - 10.0 - 0.1)


def test_rate_saturated_surface_freezes_its_share_in_the_gap_direction():
    """GIVEN the elevator command 10 deg ahead of the modelled elevator (beyond 60 deg/s /
    20.2 rad/s = 2.97 deg, so the servo is rate limited) and an integrand that asks for
    more elevator WHEN stepped THEN the elevator share of u2 does not move, the aileron
    and rudder shares advance exactly as without saturation."""
    g2_inv = np.linalg.inv(G2)
    w = np.array([0.0, 1.0, 0.5])
    du2_plain = -g2_inv @ (w * 0.004)
    assert du2_plain[0] > 0  # the integrand pushes the elevator further toward its command
    u_cmd = np.radians([10.0, 0.0, 0.0])
    nu = integrate_with_anti_windup(np.zeros(3), w, 0.004, G2, g2_inv, u_cmd, LIMITS,
                                    np.zeros(3), SERVO_GAP)
    du2 = -g2_inv @ nu
    assert du2[0] == 0.0
    np.testing.assert_allclose(du2[1:], du2_plain[1:], rtol=1e-12, atol=1e-18)


def test_rate_gap_lets_the_integral_pull_back_and_small_gaps_through():
    """GIVEN a rate-limited elevator (gap 10 deg) and an integrand that asks for LESS
    elevator, or a gap below the servo's 2.97 deg WHEN stepped THEN nu advances by w dt
    exactly: the test only stops pushing further into the rate limit."""
    g2_inv = np.linalg.inv(G2)
    w = np.array([0.0, -1.0, 0.0])
    assert (-g2_inv @ w)[0] < 0
    for u_cmd in (np.radians([10.0, 0.0, 0.0]), np.radians([2.9, 0.0, 0.0])):
        nu = integrate_with_anti_windup(np.zeros(3), w, 0.004, G2, g2_inv, u_cmd, LIMITS,
                                        np.zeros(3), SERVO_GAP)
        np.testing.assert_allclose(nu, w * 0.004, atol=1e-15)
    w_push = -w
    nu = integrate_with_anti_windup(np.zeros(3), w_push, 0.004, G2, g2_inv,
                                    np.radians([2.9, 0.0, 0.0]), LIMITS, np.zeros(3),
                                    SERVO_GAP)
    np.testing.assert_allclose(nu, w_push * 0.004, atol=1e-15)
