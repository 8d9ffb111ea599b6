"""High-order terminal sliding-mode reaching law, paper eq. (14), with saturation.

    u  = u1 + u2
    u1 = -g2^-1 (f2 + M2_hat - x2c')
    u2 = -g2^-1 nu,   nu' = rho2/(a rho1) sig(e2')^(2 - rho1/rho2) + k2 S + k3 sgn(S)

The integral ``nu`` (rad/s^2, one per axis) is the controller's state. The total
command is clipped at the surface limits. Anti-windup by conditional integration in
surface space: the increment of u2 that the new integrand asks for is computed
(``du2 = -g2^-1 dnu``), its components are zeroed for every surface that is on its limit
and would be pushed further out, and the remainder is mapped back (``dnu = -g2 du2``).
A saturated surface thus freezes its share of the integral while the other surfaces keep
integrating.

The same test also covers RATE saturation: a surface whose command leads the onboard
actuator model's deflection by more than ``rate_gap`` (the margin times rate_limit /
bandwidth, the gap at which the modelled servo runs at its rate limit) is treated as
saturated in the direction of that gap. Without it the integral winds up while the servo
slews, and the command reverses too late: the paper scenario's pitch-over from 10 deg
to -2 deg overshoots by 3 deg under the uncertainties.

References
----------
Paper eq. (14), (23)-(24).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from autopilot.control.layout import FloatArray
from autopilot.control.terminal_sliding_surface import signed_power


@numba.njit(cache=True)
def reaching_integrand(
    e2_dot: FloatArray,
    s: FloatArray,
    a: FloatArray,
    rho1: float,
    rho2: float,
    k2: FloatArray,
    k3: FloatArray,
) -> FloatArray:
    """Return the integrand of u2 in eq. (14).

    ``rho2/(a rho1) sig(e2')^(2 - rho1/rho2) + k2 S + k3 sgn(S)``, per axis.

    Parameters
    ----------
    e2_dot : FloatArray
        (3,) derivative of the inner tracking error, rad/s^2.
    s : FloatArray
        (3,) sliding surface S of eq. (11), rad/s.
    a : FloatArray
        (3,) surface coefficients a_i of eq. (11), > 0.
    rho1, rho2 : float
        Odd exponents of eq. (11), 1 < rho1/rho2 < 2.
    k2 : FloatArray
        (3,) linear reaching gain, 1/s^2.
    k3 : FloatArray
        (3,) switching gain, rad/s^3.

    Returns
    -------
    FloatArray
        (3,) ``nu'``, rad/s^3.
    """
    r = rho1 / rho2
    w = np.empty(3)
    for i in range(3):
        sgn = 1.0 if s[i] > 0.0 else (-1.0 if s[i] < 0.0 else 0.0)
        w[i] = rho2 / (a[i] * rho1) * signed_power(e2_dot[i], 2.0 - r) + k2[i] * s[i] + k3[i] * sgn
    return w


@numba.njit(cache=True)
def saturate_command(u: FloatArray, limits: FloatArray) -> FloatArray:
    """Clip each surface command to ``[-limit, limit]``.

    Parameters
    ----------
    u : FloatArray
        (3,) elevator, aileron, rudder commands, rad.
    limits : FloatArray
        (3,) position limits, rad (> 0).

    Returns
    -------
    FloatArray
        (3,) clipped commands, rad.
    """
    out = np.empty(3)
    for i in range(3):
        out[i] = min(max(u[i], -limits[i]), limits[i])
    return out


@numba.njit(cache=True)
def rate_limit_command(
    u: FloatArray, prev: FloatArray, rate_rad_s: FloatArray, dt_s: float
) -> FloatArray:
    """Move each command from ``prev`` toward ``u`` by at most ``rate dt`` (inf: ``u``).

    The software rate limiter of a fly-by-wire computer, matched to the servos: a
    command never asks for more rate than the servo has.

    Parameters
    ----------
    u : FloatArray
        (3,) commands after position saturation, rad.
    prev : FloatArray
        (3,) the previous step's (limited) commands, rad.
    rate_rad_s : FloatArray
        (3,) rate limits, rad/s (> 0; inf: no limiter on that surface).
    dt_s : float
        Step, s.

    Returns
    -------
    FloatArray
        (3,) limited commands, rad.
    """
    out = np.empty(3)
    for j in range(3):
        if np.isinf(rate_rad_s[j]):
            out[j] = u[j]
        else:
            step = rate_rad_s[j] * dt_s
            out[j] = prev[j] + min(max(u[j] - prev[j], -step), step)
    return out


class Saturation(NamedTuple):
    """What tells a saturated surface (:func:`integrate_with_anti_windup`), rad."""

    u_unsat: FloatArray  #: (3,) unsaturated total command u1 + u2, rad
    limits: FloatArray  #: (3,) surface position limits, rad
    u_actual: FloatArray  #: (3,) modelled actual deflections, rad
    #: (3,) command-to-deflection gap beyond which a surface counts as rate saturated, rad
    #: (``inf`` turns the rate test off)
    rate_gap: FloatArray


@numba.njit(cache=True)
def integrate_with_anti_windup(
    nu: FloatArray,
    w: FloatArray,
    dt_s: float,
    g2: FloatArray,
    g2_inv: FloatArray,
    sat: Saturation,
    u_limited: FloatArray | None = None,
) -> FloatArray:
    """Advance ``nu`` by ``w dt`` unless that drives a saturated surface further out.

    A surface is saturated when its command is on a position limit, when the clipped
    command leads the modelled actual deflection by at least ``rate_gap`` (rate limited),
    or when the software rate limiter held the command short of the clipped one
    (``u_limited``: then the integral must not push further in that direction).

    Parameters
    ----------
    nu : numpy.ndarray
        (3,) integral state, rad/s^2.
    w : numpy.ndarray
        (3,) integrand, rad/s^3.
    dt_s : float
        Step, s.
    g2, g2_inv : numpy.ndarray
        (3, 3) control matrix (rad/s^2 per rad) and its inverse.
    sat : Saturation
        The unsaturated command, the limits, the modelled deflections and the rate gap.
    u_limited : numpy.ndarray, optional
        (3,) the command after the software rate limiter, rad (None: no limiter).

    Returns
    -------
    numpy.ndarray
        (3,) new integral state, rad/s^2.
    """
    u_unsat, limits, u_actual, rate_gap = sat.u_unsat, sat.limits, sat.u_actual, sat.rate_gap
    du2 = np.empty(3)  # -g2^-1 (w dt), as -matvec3 sums it
    for j in range(3):
        du2[j] = -(
            g2_inv[j, 0] * (w[0] * dt_s)
            + g2_inv[j, 1] * (w[1] * dt_s)
            + g2_inv[j, 2] * (w[2] * dt_s)
        )
    for j in range(3):
        if (u_unsat[j] >= limits[j] and du2[j] > 0.0) or (
            u_unsat[j] <= -limits[j] and du2[j] < 0.0
        ):
            du2[j] = 0.0
        clipped = min(max(u_unsat[j], -limits[j]), limits[j])
        gap = clipped - u_actual[j]
        if abs(gap) >= rate_gap[j] and gap * du2[j] > 0.0:
            du2[j] = 0.0
        if u_limited is not None:
            held = clipped - u_limited[j]
            if held != 0.0 and held * du2[j] > 0.0:
                du2[j] = 0.0
    new_nu = np.empty(3)  # nu - g2 du2
    for j in range(3):
        new_nu[j] = nu[j] - (g2[j, 0] * du2[0] + g2[j, 1] * du2[1] + g2[j, 2] * du2[2])
    return new_nu


@numba.njit(cache=True)
def equivalent_control(
    g2_inv: FloatArray, f2: FloatArray, m2_hat: FloatArray, x2c_dot: FloatArray
) -> FloatArray:
    """Return ``u1 = -g2^-1 (f2 + M2_hat - x2c')`` of eq. (14).

    Parameters
    ----------
    g2_inv : FloatArray
        (3, 3) inverse of the control matrix g2, rad per rad/s^2.
    f2 : FloatArray
        (3,) drift of the rate dynamics at zero deflection, rad/s^2, body FRD.
    m2_hat : FloatArray
        (3,) inner disturbance estimate, rad/s^2.
    x2c_dot : FloatArray
        (3,) NTD derivative of the virtual rate command, rad/s^2.

    Returns
    -------
    FloatArray
        (3,) equivalent surface command, rad.
    """
    v = (
        f2[0] + m2_hat[0] - x2c_dot[0],
        f2[1] + m2_hat[1] - x2c_dot[1],
        f2[2] + m2_hat[2] - x2c_dot[2],
    )
    u1 = np.empty(3)  # -matvec3(g2_inv, v)
    for j in range(3):
        u1[j] = -(g2_inv[j, 0] * v[0] + g2_inv[j, 1] * v[1] + g2_inv[j, 2] * v[2])
    return u1
