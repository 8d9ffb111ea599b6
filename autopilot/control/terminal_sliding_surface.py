"""Nonsingular terminal sliding surface, paper eq. (11).

    S = e2 + a sig(e2')^(rho1/rho2),   sig(x)^r = sign(x) |x|^r

with ``rho1``, ``rho2`` positive odd integers and ``1 < rho1/rho2 < 2``. Every
fractional power is taken as ``sign(x)|x|^r``, which equals the real odd root for odd
``rho2`` and is never NaN for negative ``x`` (``(-8.0) ** (1/3)`` would be).

References
----------
Paper eq. (11)-(13); Y. Feng, X. Yu, Z. Man, "Non-singular terminal sliding mode control
of rigid manipulators", Automatica 38(12), 2002.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.control.layout import FloatArray


@numba.njit(cache=True)
def signed_power(x: float, exponent: float) -> float:
    """Return ``sign(x) |x|^exponent`` (0 at x = 0), never NaN for finite x.

    Parameters
    ----------
    x : float
        Base, any unit.
    exponent : float
        Exponent, > 0.

    Returns
    -------
    float
        Signed power.
    """
    if x == 0.0:
        return 0.0
    mag = math.pow(abs(x), exponent)
    return mag if x > 0.0 else -mag


@numba.njit(cache=True)
def sliding_surface(
    e2: FloatArray, e2_dot: FloatArray, a: FloatArray, rho1: float, rho2: float
) -> FloatArray:
    """Evaluate eq. (11) per axis.

    Parameters
    ----------
    e2 : numpy.ndarray
        (3,) inner tracking error x2 - x2c, rad/s.
    e2_dot : numpy.ndarray
        (3,) its time derivative, rad/s^2.
    a : numpy.ndarray
        (3,) surface coefficients, > 0.
    rho1, rho2 : float
        Positive odd integers, 1 < rho1/rho2 < 2.

    Returns
    -------
    numpy.ndarray
        (3,) S, rad/s.
    """
    r = rho1 / rho2
    s = np.empty(3)
    for i in range(3):
        s[i] = e2[i] + a[i] * signed_power(e2_dot[i], r)
    return s
