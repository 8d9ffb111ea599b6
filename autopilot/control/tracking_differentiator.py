"""Nonlinear tracking differentiator (NTD), paper eq. (2)-(3), per axis.

    y1' = y2
    y2' = -gamma sat(y1 - v0 + y2 |y2| / (2 gamma) + 2 zeta sqrt(delta / gamma) y2, delta)

The paper prints ``+gamma sat(...)``; with that sign the origin of the error dynamics is
unstable (the error accelerates away from zero), so the stable sign of Han's
time-optimal switching law is used. ``y1`` tracks ``v0`` and ``y2`` approximates
``v0'`` without differentiating ``v0``.

Why ``gamma`` and ``delta`` matter: inside the boundary layer the paper's law
(``zeta = 0``) is a spring of stiffness ``gamma / delta`` (1/s^2) with only the quadratic
damping ``y2|y2|/(2 delta)``, which vanishes for small signals: the NTD rings at
``w = sqrt(gamma/delta)`` rad/s after every change of its held input, and the amplitude
decays only like 1/t. ``y2`` is the ``x2c'`` that enters the surface command, so the
ringing goes straight to the surfaces (22 Hz on the rudder at gamma = 200, delta = 0.01).
The linear term ``2 zeta sqrt(delta/gamma) y2`` (not in the paper) makes the boundary
layer a damped second-order system, ``y2' = -w^2 e - 2 zeta w y2``; outside it the term
shifts the switching curve by ``2 zeta y2 / w`` (1 ms of ``y2`` at these gains). A large
``delta`` lowers ``w`` into the closed-loop band (delta >= 0.05 with gamma = 300 rings at
about 13 Hz), a large ``gamma`` makes it fast. Outside the boundary layer the NTD can
follow signals whose second derivative stays below ``gamma``.

Discretisation: ``v0`` is held over the control step, which is split into ``substeps``
semi-implicit (symplectic) Euler steps; for the linear core this is stable for
``h sqrt(gamma/delta) < 2`` (h = dt/substeps), whereas explicit Euler would amplify an
undamped oscillation at every step.

References
----------
Paper eq. (2)-(3); J. Han, "From PID to active disturbance rejection control", IEEE TIE
56(3), 2009 (tracking differentiator).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.control.layout import FloatArray


def substep_ratio(gamma: float, delta: float, substeps: int, dt_s: float) -> float:
    """``h sqrt(gamma/delta)``, ``h = dt / substeps``: the sub-step against the boundary layer.

    Inside the boundary layer the NTD is an oscillator at ``sqrt(gamma/delta)`` rad/s; the
    semi-implicit Euler sub-step is stable below 2 and resolves it only below 1 (at 3.2 it
    runs a limit cycle of ``|y2|`` ~ 17 rad/s^2 at gamma 1e4, delta 1e-3). The config
    loader and the parameter protocol refuse a ratio >= 1.

    Parameters
    ----------
    gamma : float
        NTD acceleration bound, rad/s^3 (> 0).
    delta : float
        NTD boundary layer, rad/s (> 0).
    substeps : int
        NTD sub-steps per control step (>= 1).
    dt_s : float
        Control step, s.

    Returns
    -------
    float
        The dimensionless ratio ``dt_s / substeps * sqrt(gamma / delta)``.
    """
    return dt_s / substeps * math.sqrt(gamma / delta)


@numba.njit(cache=True)
def saturate(x: float, delta: float) -> float:
    """Return sat(x, delta) of eq. (3): x/delta inside [-delta, delta], else sign(x).

    Parameters
    ----------
    x : float
        Switching-function value, unit of ``delta`` (rad/s in the NTD).
    delta : float
        Boundary-layer half width, > 0.

    Returns
    -------
    float
        Dimensionless value in [-1, 1].
    """
    if x > delta:
        return 1.0
    if x < -delta:
        return -1.0
    return x / delta


@numba.njit(cache=True)
def ntd_kernel(
    y1: FloatArray,
    y2: FloatArray,
    v0: FloatArray,
    dt_s: float,
    gamma: float,
    delta: float,
    substeps: int,
    damping: float,
) -> tuple[FloatArray, FloatArray]:
    """Advance the NTD by ``dt_s`` with the input ``v0`` held.

    Parameters
    ----------
    y1, y2 : numpy.ndarray
        (n,) state: tracking and derivative signals.
    v0 : numpy.ndarray
        (n,) input signal.
    dt_s : float
        Step, s.
    gamma : float
        Acceleration bound, unit of v0 per s^2.
    delta : float
        Boundary layer, unit of v0.
    substeps : int
        Number of integration sub-steps (>= 1).
    damping : float
        Boundary-layer damping ratio zeta (0: the paper's law).

    Returns
    -------
    y1_new, y2_new : numpy.ndarray
        (n,) each.
    """
    h = dt_s / substeps
    a = y1.copy()
    b = y2.copy()
    inv2g = 0.5 / gamma
    lead = 2.0 * damping * np.sqrt(delta / gamma)
    for i in range(a.shape[0]):
        for _ in range(substeps):
            b[i] -= (
                h * gamma * saturate(a[i] - v0[i] + b[i] * abs(b[i]) * inv2g + lead * b[i], delta)
            )
            a[i] += h * b[i]
    return a, b
