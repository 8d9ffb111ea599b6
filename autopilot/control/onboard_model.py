"""Onboard F-16 model: the f1, g1, f2, g2, f3 of the paper's eq. (1).

The strict-feedback form is

    x1' = f1(x1, x3) + g1(x1, x3) x2 + M1,   x1 = [alpha, beta, phi]
    x2' = f2(x1, x2) + g2(x1) u + M2,        x2 = [p, q, r]
    x3' = f3(x1, x2),                        x3 = [theta, psi]

built from the Morelli (1998) polynomials (``morelli.py``) and the rigid-body equations
of Stevens & Lewis (flat Earth, constant mass, engine angular momentum along +x body):

- ``g1`` is the kinematic matrix with ``[alpha', beta', phi']_rot = g1 [p, q, r]``.
- ``f1`` is the alpha', beta' part due to the aerodynamic force at zero surface
  deflection (rate terms included), thrust along +x body and gravity; its phi component
  is 0. The surface force term ``h(x1) u`` is left in M1, as the paper does; it is
  returned separately (``surface_force_term``) for diagnostics and test plants.
- ``J w' = M - w x (J w + h_E)``: ``g2 = J^-1 dM/du`` (analytic Morelli control
  derivatives at the current ACTUAL deflection, so the elevator nonlinearity is
  linearised where the surface is) and ``f2 = J^-1 (M(u) - w x (J w + h_E)) - g2 u``, so
  that ``f2 + g2 u`` equals the model at that deflection.

Engine estimate: ``T = k_T * throttle`` (``thrust_per_throttle_n``), calibrated at the
operating point (10.2 kN at throttle 0.236, 200 m/s, 4000 m). Thrust enters x1' only
through ``-sin(alpha) T / (m V)`` in alpha' (about 1e-4 rad/s here) and not at all in
x2', so a finer engine model would not change the control law; the residual is part of
M1 and absorbed by the outer observer.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from autopilot.control.layout import (
    ControlInput,
    FloatArray,
    OnboardModel,
    input_record,
    model_record,
)
from autopilot.control.linalg3 import matmul3
from autopilot.control.morelli import Vector, compute_coefficients


@numba.njit(cache=True, inline="always")
def inverse_inertia(m: OnboardModel) -> FloatArray:
    """Return ``J^-1`` for ``J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]``.

    Parameters
    ----------
    m : OnboardModel
        Onboard model record; reads its inertias, kg m^2.

    Returns
    -------
    FloatArray
        (3, 3) inverse inertia in body FRD axes, 1/(kg m^2).
    """
    ixx, iyy, izz, ixz = m.ixx_kg_m2, m.iyy_kg_m2, m.izz_kg_m2, m.ixz_kg_m2
    gam = ixx * izz - ixz * ixz
    jinv = np.zeros((3, 3))
    jinv[0, 0], jinv[0, 2] = izz / gam, ixz / gam
    jinv[1, 1] = 1.0 / iyy
    jinv[2, 0], jinv[2, 2] = ixz / gam, ixx / gam
    return jinv


@numba.njit(cache=True)
def compute_kinematic_matrix(alpha: float, beta: float, phi: float, theta: float) -> FloatArray:
    """Return g1: the rotational part of ``[alpha', beta', phi']`` per body rate ``[p, q, r]``.

    Parameters
    ----------
    alpha, beta : float
        Angle of attack and sideslip, rad.
    phi, theta : float
        Roll and pitch angles, rad.

    Returns
    -------
    FloatArray
        (3, 3) ``g1`` of eq. (1), dimensionless (rad/s of x1' per rad/s of body rate, FRD).
    """
    ca, sa, tb = math.cos(alpha), math.sin(alpha), math.tan(beta)
    tt = math.tan(theta)
    g1 = np.empty((3, 3))
    g1[0, 0], g1[0, 1], g1[0, 2] = -ca * tb, 1.0, -sa * tb
    g1[1, 0], g1[1, 1], g1[1, 2] = sa, 0.0, -ca
    g1[2, 0], g1[2, 1], g1[2, 2] = 1.0, math.sin(phi) * tt, math.cos(phi) * tt
    return g1


@numba.njit(cache=True, inline="always")
def _wind_angle_rates(i: ControlInput, acc_b: Vector) -> tuple[float, float]:
    """Return alpha', beta' (rad/s) produced by a body specific-force-plus-gravity acc_b."""
    v = i.airspeed
    alpha, beta = i.x1[0], i.x1[1]
    ub = v * math.cos(alpha) * math.cos(beta)
    vb = v * math.sin(beta)
    wb = v * math.sin(alpha) * math.cos(beta)
    den = ub * ub + wb * wb
    ax, ay, az = acc_b[0], acc_b[1], acc_b[2]
    alpha_dot = (ub * az - wb * ax) / den
    beta_dot = (v * ay - vb * (ub * ax + vb * ay + wb * az) / v) * math.cos(beta) / den
    return alpha_dot, beta_dot


class ModelTerms(NamedTuple):
    """The onboard model's terms of eq. (1) (:func:`compute_model_terms`)."""

    f1: FloatArray  #: (3,) drift of x1 = [alpha, beta, phi], rad/s
    g1: FloatArray  #: (3, 3) kinematic matrix of x2 into x1-dot
    f2: FloatArray  #: (3,) drift of x2 = [p, q, r], rad/s^2
    g2: FloatArray  #: (3, 3) control effectiveness on x2-dot, rad/s^2 per rad
    f3: FloatArray  #: (2,) theta-dot and psi-dot of the kinematics, rad/s
    h1u: FloatArray  #: (3,) h(x1) u, the surfaces' direct effect on x1-dot, rad/s


@numba.njit(cache=True, inline="always")
def compute_model_terms(i: ControlInput, m: OnboardModel, coef: FloatArray) -> ModelTerms:
    """Evaluate f1, g1, f2, g2, f3 and h(x1) u of eq. (1).

    Parameters
    ----------
    i : ControlInput
        Controller input (angles rad, rates rad/s, airspeed m/s, q-bar Pa, throttle 0..1,
        ACTUAL surfaces rad).
    m : OnboardModel
        Mass properties, geometry and engine estimate (SI).
    coef : numpy.ndarray
        (19, 10) Morelli coefficient matrix.

    Returns
    -------
    f1, g1, f2, g2, f3, h1u : numpy.ndarray
        (3,) rad/s, (3, 3), (3,) rad/s^2, (3, 3) rad/s^2 per rad, (2,) rad/s, (3,) rad/s.

    References
    ----------
    Paper eq. (1); Stevens & Lewis force, moment and kinematic equations (model.md §4).
    """
    alpha, beta, phi, theta = i.x1[0], i.x1[1], i.x1[2], i.theta
    p, q, r = i.x2[0], i.x2[1], i.x2[2]
    v, qbar = i.airspeed, i.qbar
    span, chord, area = m.span_m, m.chord_m, m.wing_area_m2
    mass = m.mass_kg
    # Scalars and tuples, not arrays: this runs every control step and an array costs an
    # allocation; every expression is the one of the array form, element by element.
    angles = (alpha, beta)
    rates_hat = (p * span / (2.0 * v), q * chord / (2.0 * v), r * span / (2.0 * v))
    surf = (i.surfaces[0], i.surfaces[1], i.surfaces[2])
    xcg = m.xcg_frac_mac
    cfu, dcdu = compute_coefficients(coef, angles, surf, rates_hat, xcg, chord / span)
    cf0, _ = compute_coefficients(coef, angles, (0.0, 0.0, 0.0), rates_hat, xcg, chord / span)
    g = m.gravity_m_s2
    grav_b = (
        -g * math.sin(theta),
        g * math.cos(theta) * math.sin(phi),
        g * math.cos(theta) * math.cos(phi),
    )
    qs_m = qbar * area / mass
    acc0 = (
        qs_m * cf0[0] + grav_b[0] + m.thrust_per_throttle_n * i.throttle / mass,
        qs_m * cf0[1] + grav_b[1],
        qs_m * cf0[2] + grav_b[2],
    )
    f1 = np.zeros(3)
    f1[0], f1[1] = _wind_angle_rates(i, acc0)
    h1u = np.zeros(3)
    h1u[0], h1u[1] = _wind_angle_rates(
        i, (qs_m * (cfu[0] - cf0[0]), qs_m * (cfu[1] - cf0[1]), qs_m * (cfu[2] - cf0[2]))
    )
    g1 = compute_kinematic_matrix(alpha, beta, phi, theta)
    f3 = np.array(
        [
            q * math.cos(phi) - r * math.sin(phi),
            (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
        ]
    )
    scale = (qbar * area * span, qbar * area * chord, qbar * area * span)
    dmdu = np.empty((3, 3))
    for axis in range(3):
        for j in range(3):
            dmdu[axis, j] = scale[axis] * dcdu[3 + axis, j]
    jinv = inverse_inertia(m)
    ixx, iyy, izz, ixz = m.ixx_kg_m2, m.iyy_kg_m2, m.izz_kg_m2, m.ixz_kg_m2
    hw = (ixx * p - ixz * r + m.engine_momentum_kg_m2_s, iyy * q, izz * r - ixz * p)
    # moment - gyro, the net moment: moment = scale * cfu[3:6], gyro = w x (J w + h_E)
    net = (
        scale[0] * cfu[3] - (q * hw[2] - r * hw[1]),
        scale[1] * cfu[4] - (r * hw[0] - p * hw[2]),
        scale[2] * cfu[5] - (p * hw[1] - q * hw[0]),
    )
    g2 = matmul3(jinv, dmdu)
    f2 = np.empty(3)  # J^-1 (moment - gyro) - g2 u, as matvec3 sums
    for k in range(3):
        f2[k] = (jinv[k, 0] * net[0] + jinv[k, 1] * net[1] + jinv[k, 2] * net[2]) - (
            g2[k, 0] * surf[0] + g2[k, 1] * surf[1] + g2[k, 2] * surf[2]
        )
    return ModelTerms(f1, g1, f2, g2, f3, h1u)


@numba.njit(cache=True)
def model_terms_kernel(inp: FloatArray, model: FloatArray, coef: FloatArray) -> ModelTerms:
    """:func:`compute_model_terms` on flat vectors, for callers outside the kernels.

    Parameters
    ----------
    inp : FloatArray
        (N_INPUT,) ``layout.pack_input``'s vector.
    model : FloatArray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : FloatArray
        (19, 10) Morelli coefficient matrix.

    Returns
    -------
    f1, g1, f2, g2, f3, h1u : FloatArray
        As :func:`compute_model_terms`: (3,) rad/s, (3, 3), (3,) rad/s^2, (3, 3) rad/s^2
        per rad, (2,) rad/s, (3,) rad/s.
    """
    return compute_model_terms(input_record(inp), model_record(model), coef)
