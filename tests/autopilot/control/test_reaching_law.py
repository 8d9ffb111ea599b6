"""Reaching law eq. (14): saturation and anti-windup."""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.control.reaching_law import (
    Saturation,
    integrate_with_anti_windup,
    reaching_integrand,
    saturate_command,
)

LIMITS = np.radians([25.0, 21.5, 30.0])
G2 = np.array([[0.0, -48.0, 8.0], [-12.6, 0.0, 0.0], [0.0, -2.3, -3.9]])
NO_RATE_GAP = np.full(3, np.inf)
#: Gap of the F-16 servos' rate saturation: rate limit / 20.2 rad/s (Stevens & Lewis).
SERVO_GAP = np.radians([60.0, 80.0, 120.0]) / 20.2


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_u2_stays_bounded_while_surface_on_limit(direction):
    """GIVEN a persistent integrand that drives the elevator (axis q) past its +25 deg
    (direction +1) or -25 deg (direction -1) limit and the aileron (axis p) inside its
    limit WHEN the integral is stepped 10 s THEN the elevator share of u2 is frozen from
    the first step on which the command is at or beyond the limit, and the aileron share
    advances every step by exactly its unsaturated mapping (-g2^-1 w dt)_aileron; the
    clipped command sits on the limit."""
    g2_inv = np.linalg.inv(G2)
    dt, n = 0.004, 2500
    w = direction * np.array([0.5, 5.0, 0.0])
    du2_plain = -g2_inv @ (w * dt)
    assert direction * du2_plain[0] > 0  # the integrand pushes the elevator outward
    nu = np.zeros(3)
    history = []
    for _ in range(n):
        u2 = -g2_inv @ nu
        nu = integrate_with_anti_windup(
            nu, w, dt, G2, g2_inv, Saturation(u2, LIMITS, u2, NO_RATE_GAP)
        )
        history.append(u2)
    elevator = direction * np.array(history)[:, 0]
    on_limit = np.flatnonzero(elevator >= LIMITS[0])
    assert on_limit.size > 0 and on_limit[0] < n // 2  # the limit is really reached
    first = on_limit[0]
    # overshoot is at most the one increment that crossed the limit, then it stays put
    assert elevator[first] < LIMITS[0] + abs(du2_plain[0])
    np.testing.assert_allclose(elevator[first:], elevator[first], rtol=0, atol=1e-12)
    u2_final = -g2_inv @ nu
    np.testing.assert_allclose(direction * u2_final[0], elevator[first], rtol=0, atol=1e-12)
    np.testing.assert_allclose(u2_final[1], n * du2_plain[1], rtol=1e-9)
    assert abs(u2_final[1]) > 0.05 and abs(u2_final[1]) < LIMITS[1]  # really integrated
    cmd = saturate_command(u2_final, LIMITS)
    assert cmd[0] == direction * LIMITS[0]  # the surface sits on the limit it was driven to
    np.testing.assert_array_equal(cmd[1:], u2_final[1:])


def test_without_saturation_integral_is_plain():
    """GIVEN commands inside the limits WHEN stepped THEN nu advances by w dt exactly."""
    g2_inv = np.linalg.inv(G2)
    w = np.array([0.1, -0.2, 0.3])
    nu = integrate_with_anti_windup(
        np.zeros(3), w, 0.004, G2, g2_inv, Saturation(np.zeros(3), LIMITS, np.zeros(3), NO_RATE_GAP)
    )
    np.testing.assert_allclose(nu, w * 0.004, atol=1e-15)


def test_integrand_terms_match_eq_14():
    """GIVEN e2' = 8, S = -2 WHEN evaluated THEN w = rho2/(a rho1) 8^(1/3) + k2 S - k3."""
    w = reaching_integrand(
        np.full(3, 8.0),
        np.full(3, -2.0),
        np.full(3, 0.5),
        5.0,
        3.0,
        np.full(3, 5.0),
        np.full(3, 0.1),
    )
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
    nu = integrate_with_anti_windup(
        np.zeros(3), w, 0.004, G2, g2_inv, Saturation(u_cmd, LIMITS, np.zeros(3), SERVO_GAP)
    )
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
        nu = integrate_with_anti_windup(
            np.zeros(3), w, 0.004, G2, g2_inv, Saturation(u_cmd, LIMITS, np.zeros(3), SERVO_GAP)
        )
        np.testing.assert_allclose(nu, w * 0.004, atol=1e-15)
    w_push = -w
    nu = integrate_with_anti_windup(
        np.zeros(3),
        w_push,
        0.004,
        G2,
        g2_inv,
        Saturation(np.radians([2.9, 0.0, 0.0]), LIMITS, np.zeros(3), SERVO_GAP),
    )
    np.testing.assert_allclose(nu, w_push * 0.004, atol=1e-15)
