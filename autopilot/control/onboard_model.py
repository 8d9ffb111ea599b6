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
from dataclasses import dataclass

import numba
import numpy as np

from autopilot.control.linalg3 import matmul3, matvec3
from autopilot.control.morelli import compute_coefficients
from autopilot.control.types import (
    IN_AIRSPEED,
    IN_ALPHA,
    IN_BETA,
    IN_P,
    IN_PHI,
    IN_Q,
    IN_QBAR,
    IN_R,
    IN_SURFACE,
    IN_THETA,
    IN_THROTTLE,
    MD_B,
    MD_CBAR,
    MD_G,
    MD_HENG,
    MD_IXX,
    MD_IXZ,
    MD_IYY,
    MD_IZZ,
    MD_MASS,
    MD_S,
    MD_THRUST_PER_THROTTLE,
    MD_XCG,
    ControllerInput,
    FloatArray,
    OnboardModelParams,
)


@dataclass(frozen=True, slots=True)
class OnboardModelTerms:
    """The terms of eq. (1) at one flight condition."""

    f1_rad_s: FloatArray  #: (3,) drift of [alpha, beta, phi], rad/s
    g1: FloatArray  #: (3, 3) kinematic matrix, dimensionless (rad/s per rad/s)
    f2_rad_s2: FloatArray  #: (3,) drift of [p, q, r], rad/s^2
    g2_rad_s2_per_rad: FloatArray  #: (3, 3) control matrix, columns [de, da, dr]
    f3_rad_s: FloatArray  #: (2,) [theta', psi'], rad/s
    surface_force_term_rad_s: FloatArray  #: (3,) h(x1) u, part of M1, rad/s


@numba.njit(cache=True)
def inverse_inertia(model: FloatArray) -> FloatArray:
    """Return ``J^-1`` for ``J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]]``, 1/(kg m^2)."""
    ixx, iyy, izz, ixz = model[MD_IXX], model[MD_IYY], model[MD_IZZ], model[MD_IXZ]
    gam = ixx * izz - ixz * ixz
    jinv = np.zeros((3, 3))
    jinv[0, 0], jinv[0, 2] = izz / gam, ixz / gam
    jinv[1, 1] = 1.0 / iyy
    jinv[2, 0], jinv[2, 2] = ixz / gam, ixx / gam
    return jinv


@numba.njit(cache=True)
def compute_kinematic_matrix(alpha: float, beta: float, phi: float, theta: float) -> FloatArray:
    """Return g1 (3, 3): rotational part of [alpha', beta', phi'] per body rate [p, q, r]."""
    ca, sa, tb = math.cos(alpha), math.sin(alpha), math.tan(beta)
    tt = math.tan(theta)
    g1 = np.empty((3, 3))
    g1[0, 0], g1[0, 1], g1[0, 2] = -ca * tb, 1.0, -sa * tb
    g1[1, 0], g1[1, 1], g1[1, 2] = sa, 0.0, -ca
    g1[2, 0], g1[2, 1], g1[2, 2] = 1.0, math.sin(phi) * tt, math.cos(phi) * tt
    return g1


@numba.njit(cache=True)
def _wind_angle_rates(inp: FloatArray, acc_b: FloatArray) -> tuple[float, float]:
    """Return alpha', beta' (rad/s) produced by a body specific-force-plus-gravity acc_b."""
    v = inp[IN_AIRSPEED]
    alpha, beta = inp[IN_ALPHA], inp[IN_BETA]
    ub = v * math.cos(alpha) * math.cos(beta)
    vb = v * math.sin(beta)
    wb = v * math.sin(alpha) * math.cos(beta)
    den = ub * ub + wb * wb
    ax, ay, az = acc_b[0], acc_b[1], acc_b[2]
    alpha_dot = (ub * az - wb * ax) / den
    beta_dot = (v * ay - vb * (ub * ax + vb * ay + wb * az) / v) * math.cos(beta) / den
    return alpha_dot, beta_dot


@numba.njit(cache=True)
def compute_model_terms(
    inp: FloatArray, model: FloatArray, coef: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Evaluate f1, g1, f2, g2, f3 and h(x1) u of eq. (1).

    Parameters
    ----------
    inp : numpy.ndarray
        (N_INPUT,) controller input vector, layout ``IN_*`` of ``types.py`` (angles rad,
        rates rad/s, airspeed m/s, q-bar Pa, throttle 0..1, ACTUAL surfaces rad).
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed`` (SI).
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
    alpha, beta, phi, theta = inp[IN_ALPHA], inp[IN_BETA], inp[IN_PHI], inp[IN_THETA]
    p, q, r = inp[IN_P], inp[IN_Q], inp[IN_R]
    v, qbar = inp[IN_AIRSPEED], inp[IN_QBAR]
    span, chord, area = model[MD_B], model[MD_CBAR], model[MD_S]
    mass = model[MD_MASS]
    angles = np.array([alpha, beta])
    rates_hat = np.array([p * span / (2.0 * v), q * chord / (2.0 * v), r * span / (2.0 * v)])
    surf = inp[IN_SURFACE].copy()
    cfu, dcdu = compute_coefficients(coef, angles, surf, rates_hat, model[MD_XCG], chord / span)
    cf0, _ = compute_coefficients(coef, angles, np.zeros(3), rates_hat, model[MD_XCG], chord / span)
    g = model[MD_G]
    grav_b = np.array(
        [
            -g * math.sin(theta),
            g * math.cos(theta) * math.sin(phi),
            g * math.cos(theta) * math.cos(phi),
        ]
    )
    qs_m = qbar * area / mass
    acc0 = qs_m * cf0[0:3] + grav_b
    acc0[0] += model[MD_THRUST_PER_THROTTLE] * inp[IN_THROTTLE] / mass
    f1 = np.zeros(3)
    f1[0], f1[1] = _wind_angle_rates(inp, acc0)
    h1u = np.zeros(3)
    h1u[0], h1u[1] = _wind_angle_rates(inp, qs_m * (cfu[0:3] - cf0[0:3]))
    g1 = compute_kinematic_matrix(alpha, beta, phi, theta)
    f3 = np.array(
        [
            q * math.cos(phi) - r * math.sin(phi),
            (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
        ]
    )
    scale = np.array([qbar * area * span, qbar * area * chord, qbar * area * span])
    moment = scale * cfu[3:6]
    dmdu = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            dmdu[i, j] = scale[i] * dcdu[3 + i, j]
    jinv = inverse_inertia(model)
    ixx, iyy, izz, ixz = model[MD_IXX], model[MD_IYY], model[MD_IZZ], model[MD_IXZ]
    hw = np.array([ixx * p - ixz * r + model[MD_HENG], iyy * q, izz * r - ixz * p])
    gyro = np.array([q * hw[2] - r * hw[1], r * hw[0] - p * hw[2], p * hw[1] - q * hw[0]])
    g2 = matmul3(jinv, dmdu)
    f2 = matvec3(jinv, moment - gyro) - matvec3(g2, surf)
    return f1, g1, f2, g2, f3, h1u


def evaluate_onboard_model(inp: ControllerInput, model: OnboardModelParams) -> OnboardModelTerms:
    """Evaluate the eq. (1) terms at the condition of ``inp`` (convenience wrapper).

    Parameters
    ----------
    inp : ControllerInput
        Estimate and ACTUAL surface deflections (the target fields are not used).
    model : OnboardModelParams
        Onboard mass properties, geometry, engine estimate and Morelli coefficients.

    Returns
    -------
    OnboardModelTerms
        f1, g1, f2, g2, f3 and the surface force term h(x1) u.
    """
    f1, g1, f2, g2, f3, h1u = compute_model_terms(
        inp.to_array(), model.packed, model.morelli_coefficients
    )
    return OnboardModelTerms(f1, g1, f2, g2, f3, h1u)
