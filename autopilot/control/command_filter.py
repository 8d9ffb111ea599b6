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
