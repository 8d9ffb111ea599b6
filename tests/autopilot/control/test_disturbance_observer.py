"""NDO eq. (7)/(10): exponential convergence at the rate L = c (1 + x^2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import disturbance_observer as ndo


@pytest.mark.parametrize("c", [2.0, 5.0])
def test_constant_disturbance_error_decays_like_exp_minus_lt(c):
    """GIVEN a channel held at constant x (x' = F + M = 0, so M = -F) WHEN the observer
    starts at M_hat = 0 THEN after t = 0.4 s the error ratio is exp(-L t),
    L = c (1 + x^2) (exact: the discretisation is exact for frozen x)."""
    x = np.array([0.1, -0.3, 0.5])
    known = np.array([0.2, -1.0, 0.05])
    m_true = -known
    z = -c * (x + x**3 / 3)  # M_hat = z + p(x) = 0
    dt, n = 0.004, 100
    for _ in range(n):
        z, _, _ = ndo.ndo_kernel(z, x, known, dt, c)
    _, m_hat, _ = ndo.ndo_kernel(z, x, known, dt, c)
    ratio = (m_true - m_hat) / m_true
    np.testing.assert_allclose(ratio, np.exp(-c * (1 + x**2) * n * dt), rtol=1e-9)


def test_tracks_disturbance_on_moving_state():
    """GIVEN x' = M(t) = 0.3 cos(t) with known part F = 0 WHEN observed with c = 5
    THEN after the transient the error is within the first-order lag bound
    A w / sqrt(L^2 + w^2) with L >= 5 (a first-order observer of bandwidth L)."""
    c, dt = 5.0, 0.001
    z = np.zeros(3)
    worst = 0.0
    for k in range(4000):
        t = k * dt
        x = np.full(3, 0.3 * math.sin(t))
        z, m_hat, _ = ndo.ndo_kernel(z, x, np.zeros(3), dt, c)
        if t > 2.0:
            worst = max(worst, np.abs(m_hat - 0.3 * math.cos(t)).max())
    assert worst <= 0.3 * 1.0 / math.sqrt(5.0**2 + 1.0) * 1.01


@pytest.mark.parametrize("c", [2.0, 5.0])
def test_gain_is_the_derivative_of_the_observer_shape(c):
    """GIVEN x from -1.5 to 1.5 (|x| near and at 1 included) WHEN p(x) and L(x) are
    evaluated THEN L = c (1 + x^2) and the central difference of p, whose truncation
    error for a cubic is exactly c h^2 / 3, equals L (the NDO requirement L = dp/dx)."""
    x = np.array([-1.5, -1.0, -0.97, -0.4, 0.0, 0.25, 0.99, 1.0, 1.03, 1.5])
    h = 1e-4
    p_plus, _ = ndo.observer_shape(x + h, c)
    p_minus, _ = ndo.observer_shape(x - h, c)
    _, gain = ndo.observer_shape(x, c)
    np.testing.assert_allclose(gain, c * (1.0 + x**2), rtol=1e-15)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h) - c * h**2 / 3, gain, rtol=0, atol=1e-9)


def test_tracks_large_disturbance_where_the_cubic_term_matters():
    """GIVEN x' = M(t) = 1.5 cos(t) (x = 1.5 sin(t), so L = 5 (1 + x^2) swings from 5 to
    16) with known part F = 0 WHEN observed with c = 5 THEN after the transient the error
    stays within sup|M'| / min L = 1.5 / 5 (error dynamics e' = M' - L(t) e, valid only
    if dp/dx = L) plus one step of lag, sup|M'| dt."""
    c, dt, amp = 5.0, 0.001, 1.5
    z = np.zeros(3)
    worst = 0.0
    for k in range(8000):
        t = k * dt
        x = np.full(3, amp * math.sin(t))
        z, m_hat, _ = ndo.ndo_kernel(z, x, np.zeros(3), dt, c)
        if t > 2.0:
            worst = max(worst, np.abs(m_hat - amp * math.cos(t)).max())
    assert worst <= amp / c + amp * dt
