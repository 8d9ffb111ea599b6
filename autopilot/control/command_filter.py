"""Second-order command filter giving y_c and y_c' from the target y_d.

Per axis ``y_c / y_d = wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (paper §4, wn = 4 rad/s,
zeta = 0.8). The 2-state system ``x = [y_c, y_c']`` is discretised exactly for a
zero-order-hold input: ``x+ = Phi x + Gamma y_d`` with ``Phi = expm(A dt)`` in closed
form (underdamped, 0 < zeta < 1) and ``Gamma = [1 - Phi11, -Phi21]`` (the step response
from rest).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.control.layout import FloatArray


@numba.njit(cache=True)
def transition_matrix(wn: float, zeta: float, dt_s: float) -> tuple[float, float, float, float]:
    """Return ``Phi = expm(A dt)`` of ``A = [[0, 1], [-wn^2, -2 zeta wn]]`` as 4 scalars.

    Parameters
    ----------
    wn : float
        Natural frequency, rad/s.
    zeta : float
        Damping ratio, 0 < zeta < 1.
    dt_s : float
        Step, s.

    Returns
    -------
    tuple of float
        ``Phi11, Phi12 (s), Phi21 (1/s), Phi22``.
    """
    sigma = zeta * wn
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    decay = math.exp(-sigma * dt_s)
    c, s = math.cos(wd * dt_s), math.sin(wd * dt_s)
    return (
        decay * (c + sigma / wd * s),
        decay * s / wd,
        -decay * wn * wn / wd * s,
        decay * (c - sigma / wd * s),
    )


@numba.njit(cache=True)
def command_filter_kernel(
    y: FloatArray, ydot: FloatArray, y_d: FloatArray, dt_s: float, wn: float, zeta: float
) -> tuple[FloatArray, FloatArray]:
    """Advance the filter one step with ``y_d`` held over it.

    Parameters
    ----------
    y, ydot : numpy.ndarray
        (3,) filter state, rad and rad/s.
    y_d : numpy.ndarray
        (3,) target, rad, held constant over the step.
    dt_s : float
        Step, s.
    wn, zeta : float
        Natural frequency (rad/s) and damping ratio.

    Returns
    -------
    y_new, ydot_new : numpy.ndarray
        (3,) each: rad, rad/s.
    """
    p11, p12, p21, p22 = transition_matrix(wn, zeta, dt_s)
    y_new, yd_new = np.empty(3), np.empty(3)
    for i in range(3):
        y_new[i] = p11 * y[i] + p12 * ydot[i] + (1.0 - p11) * y_d[i]
        yd_new[i] = p21 * y[i] + p22 * ydot[i] - p21 * y_d[i]
    return y_new, yd_new


@numba.njit(cache=True)
def limited_filter_kernel(
    q1: FloatArray,
    q2: FloatArray,
    x0: FloatArray,
    dt_s: float,
    wn: float,
    zeta: float,
    rate_limit: FloatArray,
    magnitude_limit: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Advance the magnitude- and rate-limited command filter one step (``x0`` held).

    Per axis (Farrell, Polycarpou, Sharma & Dong, IEEE TAC 54(6), 2009, Fig. 1):
    ``q1' = q2``, ``q2' = 2 zeta wn (S_R(wn / (2 zeta) (S_M(x0) - q1)) - q2)``, with
    ``S_M`` and ``S_R`` clipping at the magnitude and rate limits. Where the rate clip is
    not active at the start of the step, the filter is the linear
    ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` and is stepped exactly (``transition_matrix``);
    where it is, ``q2`` relaxes exactly toward the limit ``+-R`` with time constant
    ``1 / (2 zeta wn)`` and ``q1`` integrates it. Infinite limits leave the linear filter.

    Parameters
    ----------
    q1, q2 : numpy.ndarray
        (3,) filter state: the filtered command and its rate.
    x0 : numpy.ndarray
        (3,) raw command, held over the step.
    dt_s : float
        Step, s.
    wn, zeta : float
        Natural frequency (rad/s, > 0) and damping ratio (0 < zeta < 1).
    rate_limit, magnitude_limit : numpy.ndarray
        (3,) limits of ``q2`` and of ``x0`` (positive; inf: none), units of q2 and q1.

    Returns
    -------
    q1_new, q2_new : numpy.ndarray
        (3,) each.
    """
    p11, p12, p21, p22 = transition_matrix(wn, zeta, dt_s)
    c = 2.0 * zeta * wn
    decay = math.exp(-c * dt_s)
    q1_new, q2_new = np.empty(3), np.empty(3)
    for i in range(3):
        target = min(max(x0[i], -magnitude_limit[i]), magnitude_limit[i])
        demand = wn * wn / c * (target - q1[i])
        if abs(demand) <= rate_limit[i]:
            q1_new[i] = p11 * q1[i] + p12 * q2[i] + (1.0 - p11) * target
            q2_new[i] = p21 * q1[i] + p22 * q2[i] - p21 * target
        else:
            r = math.copysign(rate_limit[i], demand)
            q2_new[i] = r + (q2[i] - r) * decay
            q1_new[i] = q1[i] + r * dt_s + (q2[i] - r) * (1.0 - decay) / c
    return q1_new, q2_new
