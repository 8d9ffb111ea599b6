"""Morelli (1998) global polynomial F-16 aerodynamics with analytic control derivatives.

This is the onboard model's own implementation, independent of the plant's tables.
All angles are in rad, the rate inputs are non-dimensional (p b/2V, q c/2V, r b/2V), and
the coefficients are those of ``autopilot/data/morelli.json`` passed in as a (19, 10)
matrix (row = letter a..s). Morelli's rate terms replace the Stevens & Lewis DAMP table:
no DAMP is added here.

References
----------
E. A. Morelli, "Global Nonlinear Parametric Modeling with Application to F-16
Aerodynamics", Proc. ACC 1998, pp. 997-1001, Tables 2-3.
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.control.layout import FloatArray

#: An argument vector: an array, or a tuple of floats (no allocation in compiled code).
Vector = FloatArray | tuple[float, ...]

#: Moment reference of the Morelli fit, fraction of c-bar.
MORELLI_XCG_REF: float = 0.35

# Row index of each letter in the coefficient matrix.
_A, _B, _C, _D, _E, _F, _G, _H, _I, _J = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
_K, _L, _M, _N, _O, _P, _Q, _R, _S = 10, 11, 12, 13, 14, 15, 16, 17, 18

#: Index of each coefficient in the (6,) result vector.
CX, CY, CZ, CL, CM, CN = 0, 1, 2, 3, 4, 5


@numba.njit(cache=True)
def _poly(c: FloatArray, row: int, order: int, x: float) -> float:
    """Evaluate ``sum_i c[row, i] x^i`` for ``i = 0..order`` (Horner)."""
    acc = c[row, order]
    for i in range(order - 1, -1, -1):
        acc = acc * x + c[row, i]
    return acc  # type: ignore[no-any-return]  # ndarray elements are untyped


@numba.njit(cache=True)
def _static_lateral(c: FloatArray, a: float, b: float) -> tuple[float, float]:
    """Return C_l0 and C_n0 (letters h and o)."""
    a2, b2 = a * a, b * b
    cl0 = (
        c[_H, 0] * b
        + c[_H, 1] * a * b
        + c[_H, 2] * a2 * b
        + c[_H, 3] * b2
        + c[_H, 4] * a * b2
        + c[_H, 5] * a2 * a * b
        + c[_H, 6] * a2 * a2 * b
        + c[_H, 7] * a2 * b2
    )
    cn0 = (
        c[_O, 0] * b
        + c[_O, 1] * a * b
        + c[_O, 2] * b2
        + c[_O, 3] * a * b2
        + c[_O, 4] * a2 * b
        + c[_O, 5] * a2 * b2
        + c[_O, 6] * a2 * a * b
    )
    return cl0, cn0


@numba.njit(cache=True)
def _control_power(c: FloatArray, a: float, b: float) -> tuple[float, float, float, float]:
    """Return C_l,da, C_l,dr, C_n,da, C_n,dr (letters k, l, r, s), per rad."""
    a2 = a * a
    clda = (
        c[_K, 0]
        + c[_K, 1] * a
        + c[_K, 2] * b
        + c[_K, 3] * a2
        + c[_K, 4] * a * b
        + c[_K, 5] * a2 * b
        + c[_K, 6] * a2 * a
    )
    cldr = (
        c[_L, 0]
        + c[_L, 1] * a
        + c[_L, 2] * b
        + c[_L, 3] * a * b
        + c[_L, 4] * a2 * b
        + c[_L, 5] * a2 * a * b
        + c[_L, 6] * b * b
    )
    cnda = (
        c[_R, 0]
        + c[_R, 1] * a
        + c[_R, 2] * b
        + c[_R, 3] * a * b
        + c[_R, 4] * a2 * b
        + c[_R, 5] * a2 * a * b
        + c[_R, 6] * a2
        + c[_R, 7] * a2 * a
        + c[_R, 8] * b * b * b
        + c[_R, 9] * a * b * b * b
    )
    cndr = (
        c[_S, 0]
        + c[_S, 1] * a
        + c[_S, 2] * b
        + c[_S, 3] * a * b
        + c[_S, 4] * a2 * b
        + c[_S, 5] * a2
    )
    return clda, cldr, cnda, cndr


@numba.njit(cache=True)
def compute_coefficients(
    c: FloatArray,
    angles_rad: Vector,
    surfaces_rad: Vector,
    rates_hat: Vector,
    xcg_frac_mac: float,
    chord_over_span: float,
) -> tuple[FloatArray, FloatArray]:
    """Compute the body-axis force and moment coefficients and their control derivatives.

    Parameters
    ----------
    c : numpy.ndarray
        (19, 10) Morelli coefficient matrix (rows a..s).
    angles_rad : numpy.ndarray or tuple of float
        (2,) ``[alpha, beta]``, rad.
    surfaces_rad : numpy.ndarray or tuple of float
        (3,) ``[elevator, aileron, rudder]``, rad.
    rates_hat : numpy.ndarray or tuple of float
        (3,) non-dimensional rates ``[p b/2V, q c/2V, r b/2V]``.
    xcg_frac_mac : float
        Centre of gravity, fraction of c-bar; moments are moved from 0.35 c-bar to it.
    chord_over_span : float
        c-bar / b, dimensionless (for the yaw-moment c.g. shift).

    Returns
    -------
    coef : numpy.ndarray
        (6,) ``[C_X, C_Y, C_Z, C_l, C_m, C_n]`` (body axes, about x_cg).
    dcoef_du : numpy.ndarray
        (6, 3) partial derivatives of ``coef`` w.r.t. ``surfaces_rad``, per rad.

    References
    ----------
    Morelli (1998), Table 2; model assembly in ``morelli.json``.
    """
    a, b = angles_rad[0], angles_rad[1]
    de, da, dr = surfaces_rad[0], surfaces_rad[1], surfaces_rad[2]
    ph, qh, rh = rates_hat[0], rates_hat[1], rates_hat[2]
    a2 = a * a
    cx0 = (
        c[_A, 0]
        + c[_A, 1] * a
        + c[_A, 2] * de * de
        + c[_A, 3] * de
        + c[_A, 4] * a * de
        + c[_A, 5] * a2
        + c[_A, 6] * a2 * a
    )
    cy0 = c[_C, 0] * b + c[_C, 1] * da + c[_C, 2] * dr
    cz_alpha = c[_F, 0] + c[_F, 1] * a + c[_F, 2] * a2 + c[_F, 3] * a2 * a + c[_F, 4] * a2 * a2
    cz0 = cz_alpha * (1.0 - b * b) + c[_F, 5] * de
    cm0 = (
        c[_M, 0]
        + c[_M, 1] * a
        + c[_M, 2] * de
        + c[_M, 3] * a * de
        + c[_M, 4] * de * de
        + c[_M, 5] * a2 * de
        + c[_M, 6] * de * de * de
        + c[_M, 7] * a * de * de
    )
    cl0, cn0 = _static_lateral(c, a, b)
    clda, cldr, cnda, cndr = _control_power(c, a, b)
    shift = MORELLI_XCG_REF - xcg_frac_mac
    out = np.empty(6)
    out[CX] = cx0 + _poly(c, _B, 4, a) * qh
    out[CY] = cy0 + _poly(c, _D, 3, a) * ph + _poly(c, _E, 3, a) * rh
    out[CZ] = cz0 + _poly(c, _G, 4, a) * qh
    out[CL] = cl0 + _poly(c, _I, 3, a) * ph + _poly(c, _J, 4, a) * rh + clda * da + cldr * dr
    out[CM] = cm0 + _poly(c, _N, 5, a) * qh + out[CZ] * shift
    out[CN] = (
        cn0
        + _poly(c, _P, 4, a) * ph
        + _poly(c, _Q, 2, a) * rh
        + cnda * da
        + cndr * dr
        - out[CY] * shift * chord_over_span
    )
    d = np.zeros((6, 3))
    d[CX, 0] = 2.0 * c[_A, 2] * de + c[_A, 3] + c[_A, 4] * a
    d[CY, 1], d[CY, 2] = c[_C, 1], c[_C, 2]
    d[CZ, 0] = c[_F, 5]
    d[CL, 1], d[CL, 2] = clda, cldr
    d[CM, 0] = (
        c[_M, 2]
        + c[_M, 3] * a
        + 2.0 * c[_M, 4] * de
        + c[_M, 5] * a2
        + 3.0 * c[_M, 6] * de * de
        + 2.0 * c[_M, 7] * a * de
        + c[_F, 5] * shift
    )
    d[CN, 1] = cnda - c[_C, 1] * shift * chord_over_span
    d[CN, 2] = cndr - c[_C, 2] * shift * chord_over_span
    return out, d
