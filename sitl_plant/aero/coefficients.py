"""Stevens & Lewis F-16 coefficient build-up (static, control, damping, c.g. transfer).

All arguments are SI (rad, rad/s, m/s, m); the book's degree-based formulas are evaluated
with the book's own constants so that published check values are reproduced exactly.

References
----------
Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., Sec. 3.4 and App. A
(subroutines CX, CY, CZ, CL, CM, CN, DAMP).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from sitl_plant.aero.tables import (
    CLP,
    CLR,
    CMQ,
    CNP,
    CNR,
    CXQ,
    CYP,
    CYR,
    CZQ,
    AeroTables,
    blend1,
    blend2,
    segment,
)
from sitl_plant.units import BOOK_RAD_TO_DEG

#: Aileron and rudder normalisation of the book (deflection / 20 deg and / 30 deg).
AILERON_NORM_RAD = 20.0 * np.pi / 180.0
RUDDER_NORM_RAD = 30.0 * np.pi / 180.0
#: Moment reference of the tables, fraction of the mean aerodynamic chord.
XCG_REF_FRAC_CBAR = 0.35


class AeroCoefficients(NamedTuple):
    """The six body-axis coefficients of :func:`compute_aero_coefficients`."""

    cx: float  #: axial force coefficient
    cy: float  #: side force coefficient
    cz: float  #: normal force coefficient
    cl: float  #: rolling moment coefficient
    cm: float  #: pitching moment coefficient
    cn: float  #: yawing moment coefficient


@numba.njit(cache=True, error_model="numpy", inline="always")
def compute_aero_coefficients(
    tables: AeroTables,
    alpha_rad: float,
    beta_rad: float,
    surfaces_rad: tuple[float, float, float],
    rates_hat: tuple[float, float, float],
    xcg_frac_cbar: float,
    cbar_over_b: float,
) -> AeroCoefficients:
    """Total body-axis force and moment coefficients about the actual c.g.

    Parameters
    ----------
    tables : AeroTables
        Tables from :func:`sitl_plant.aero.tables.load_aero_tables`.
    alpha_rad, beta_rad : float
        Angle of attack and sideslip, rad.
    surfaces_rad : tuple of float
        Actual (elevator, aileron, rudder) deflections, rad, book signs.
    rates_hat : tuple of float
        Nondimensional rates (p b/2V, q cbar/2V, r b/2V).
    xcg_frac_cbar : float
        Centre-of-gravity position, fraction of cbar (positive aft).
    cbar_over_b : float
        Mean chord over span.

    Returns
    -------
    tuple of float
        (C_X, C_Y, C_Z, C_l, C_m, C_n), body axes FRD, moments positive right-wing-down,
        nose-up, nose-right.
    """
    el, ail, rdr = surfaces_rad
    p_hat, q_hat, r_hat = rates_hat
    ail_n = ail / AILERON_NORM_RAD
    rdr_n = rdr / RUDDER_NORM_RAD
    beta_deg = beta_rad * BOOK_RAD_TO_DEG
    el_deg = el * BOOK_RAD_TO_DEG
    sgn_beta = 1.0 if beta_rad >= 0.0 else -1.0
    # Every table shares the alpha grid: locate alpha (and each other argument) once.
    ia, fa = segment(alpha_rad, tables.alpha0_rad, tables.dalpha_rad, tables.cz.shape[0])
    ie, fe = segment(el, tables.el0_rad, tables.del_rad, tables.cx.shape[1])
    iab, fab = segment(abs(beta_rad), tables.absbeta0_rad, tables.dabsbeta_rad, tables.cl.shape[1])
    ib, fb = segment(beta_rad, tables.beta0_rad, tables.dbeta_rad, tables.dlda.shape[1])

    cx0 = blend2(tables.cx, ia, fa, ie, fe)
    cy0 = -0.02 * beta_deg + 0.021 * ail_n + 0.086 * rdr_n
    cz0 = blend1(tables.cz, ia, fa) * (1.0 - (beta_deg / 57.3) ** 2) - 0.19 * (el_deg / 25.0)
    cm0 = blend2(tables.cm, ia, fa, ie, fe)
    cl0 = (
        sgn_beta * blend2(tables.cl, ia, fa, iab, fab)
        + blend2(tables.dlda, ia, fa, ib, fb) * ail_n
        + blend2(tables.dldr, ia, fa, ib, fb) * rdr_n
    )
    cn0 = (
        sgn_beta * blend2(tables.cn, ia, fa, iab, fab)
        + blend2(tables.dnda, ia, fa, ib, fb) * ail_n
        + blend2(tables.dndr, ia, fa, ib, fb) * rdr_n
    )

    d = tables.damp
    cx = cx0 + blend1(d[CXQ], ia, fa) * q_hat
    cy = cy0 + blend1(d[CYR], ia, fa) * r_hat + blend1(d[CYP], ia, fa) * p_hat
    cz = cz0 + blend1(d[CZQ], ia, fa) * q_hat
    cl = cl0 + blend1(d[CLR], ia, fa) * r_hat + blend1(d[CLP], ia, fa) * p_hat
    cm = cm0 + blend1(d[CMQ], ia, fa) * q_hat + cz * (XCG_REF_FRAC_CBAR - xcg_frac_cbar)
    cn = (
        cn0
        + blend1(d[CNR], ia, fa) * r_hat
        + blend1(d[CNP], ia, fa) * p_hat
        - cy * (XCG_REF_FRAC_CBAR - xcg_frac_cbar) * cbar_over_b
    )
    return AeroCoefficients(cx, cy, cz, cl, cm, cn)
