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


@given(x=st.floats(-1e6, 1e6, allow_nan=False), r=st.sampled_from([5 / 3, 1 / 3, 7 / 5]))
def test_signed_power_never_nan_and_odd(x, r):
    """GIVEN any finite x (negative included) and the exponents used WHEN sig(x)^r is
    taken THEN it is finite, has the sign of x and magnitude |x|^r."""
    y = signed_power(x, r)
    assert math.isfinite(y)
    assert math.copysign(1.0, y) == math.copysign(1.0, x) or y == 0.0
    assert math.isclose(abs(y), abs(x) ** r, rel_tol=1e-12, abs_tol=1e-300)
