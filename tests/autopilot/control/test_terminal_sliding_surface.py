"""Sliding surface eq. (11) and the signed fractional power."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from autopilot.control.terminal_sliding_surface import signed_power, sliding_surface

A = np.array([5.0, 0.5, 1.0])


def test_zero_errors_give_zero_surface():
    """GIVEN e2 = e2' = 0 WHEN S is evaluated THEN S = 0 exactly."""
    np.testing.assert_array_equal(
        sliding_surface(np.zeros(3), np.zeros(3), A, 5.0, 3.0), np.zeros(3)
    )


def test_surface_is_odd_in_the_errors():
    """GIVEN (e2, e2') and (-e2, -e2') WHEN S is evaluated THEN S changes sign only."""
    e2, de2 = np.array([0.1, -0.2, 0.3]), np.array([-0.7, 0.4, 2.0])
    np.testing.assert_allclose(
        sliding_surface(-e2, -de2, A, 5.0, 3.0), -sliding_surface(e2, de2, A, 5.0, 3.0)
    )


def test_surface_matches_hand_computed_values():
    """GIVEN e2 = (0.1, -0.2, 0.3) rad/s, e2' = (8, -27, 1/8) rad/s^2, a = (5, 0.5, 1) and
    rho1/rho2 = 5/3 WHEN S is evaluated THEN S = e2 + a sig(e2')^(5/3) with
    8^(5/3) = 32, (-27)^(5/3) = -243, (1/8)^(5/3) = 1/32 by hand:
    (0.1 + 160, -0.2 - 121.5, 0.3 + 0.03125). A flipped sign of either term fails."""
    s = sliding_surface(np.array([0.1, -0.2, 0.3]), np.array([8.0, -27.0, 0.125]), A, 5.0, 3.0)
    np.testing.assert_allclose(s, [160.1, -121.7, 0.33125], rtol=1e-13)


def test_surface_with_the_shipped_exponent():
    """GIVEN rho1/rho2 = 11/7 (configs/autopilot.toml), e2' = 128 = 2^7, e2 = -1, a = 0.5
    WHEN S is evaluated THEN S = -1 + 0.5 * 2^11 = 1023 (and -1023 mirrored)."""
    a = np.full(3, 0.5)
    s = sliding_surface(np.array([-1.0, 1.0, 0.0]), np.array([128.0, -128.0, 0.0]), a, 11.0, 7.0)
    np.testing.assert_allclose(s, [1023.0, -1023.0, 0.0], rtol=1e-13)


@given(x=st.floats(-1e6, 1e6, allow_nan=False), r=st.sampled_from([5 / 3, 1 / 3, 7 / 5]))
def test_signed_power_never_nan_and_odd(x, r):
    """GIVEN any finite x (negative included) and the exponents used WHEN sig(x)^r is
    taken THEN it is finite, has the sign of x and magnitude |x|^r."""
    y = signed_power(x, r)
    assert math.isfinite(y)
    assert math.copysign(1.0, y) == math.copysign(1.0, x) or y == 0.0
    assert math.isclose(abs(y), abs(x) ** r, rel_tol=1e-12, abs_tol=1e-300)
