"""Stevens & Lewis F-16 coefficient build-up (static, control, damping, c.g. transfer).

All arguments are SI (rad, rad/s, m/s, m); the book's degree-based formulas are evaluated
with the book's own constants so that published check values are reproduced exactly.

References
----------
Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., Sec. 3.4 and App. A
(subroutines CX, CY, CZ, CL, CM, CN, DAMP).
"""

from __future__ import annotations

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
    interp1,
    interp2,
)
from sitl_plant.units import BOOK_RAD_TO_DEG

#: Aileron and rudder normalisation of the book (deflection / 20 deg and / 30 deg).
AILERON_NORM_RAD = 20.0 * np.pi / 180.0
RUDDER_NORM_RAD = 30.0 * np.pi / 180.0
#: Moment reference of the tables, fraction of the mean aerodynamic chord.
XCG_REF_FRAC_CBAR = 0.35


@numba.njit(cache=True)
def compute_aero_coefficients(
    tables: AeroTables,
    alpha_rad: float,
    beta_rad: float,
    surfaces_rad: tuple[float, float, float],
    rates_hat: tuple[float, float, float],
    xcg_frac_cbar: float,
    cbar_over_b: float,
) -> tuple[float, float, float, float, float, float]:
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
    a0, da = tables.alpha0_rad, tables.dalpha_rad
    ail_n = ail / AILERON_NORM_RAD
    rdr_n = rdr / RUDDER_NORM_RAD
    beta_deg = beta_rad * BOOK_RAD_TO_DEG
    el_deg = el * BOOK_RAD_TO_DEG
    abs_beta = abs(beta_rad)
    sgn_beta = 1.0 if beta_rad >= 0.0 else -1.0

    cx0 = interp2(tables.cx, a0, da, tables.el0_rad, tables.del_rad, alpha_rad, el)
    cy0 = -0.02 * beta_deg + 0.021 * ail_n + 0.086 * rdr_n
    cz0 = interp1(tables.cz, a0, da, alpha_rad) * (1.0 - (beta_deg / 57.3) ** 2) \
        - 0.19 * (el_deg / 25.0)
    cm0 = interp2(tables.cm, a0, da, tables.el0_rad, tables.del_rad, alpha_rad, el)
    b0, db = tables.beta0_rad, tables.dbeta_rad
    ab0, dab = tables.absbeta0_rad, tables.dabsbeta_rad
    cl0 = (sgn_beta * interp2(tables.cl, a0, da, ab0, dab, alpha_rad, abs_beta)
           + interp2(tables.dlda, a0, da, b0, db, alpha_rad, beta_rad) * ail_n
           + interp2(tables.dldr, a0, da, b0, db, alpha_rad, beta_rad) * rdr_n)
    cn0 = (sgn_beta * interp2(tables.cn, a0, da, ab0, dab, alpha_rad, abs_beta)
           + interp2(tables.dnda, a0, da, b0, db, alpha_rad, beta_rad) * ail_n
           + interp2(tables.dndr, a0, da, b0, db, alpha_rad, beta_rad) * rdr_n)

    def damp(k: int) -> float:
        return interp1(tables.damp[k], a0, da, alpha_rad)

    cx = cx0 + damp(CXQ) * q_hat
    cy = cy0 + damp(CYR) * r_hat + damp(CYP) * p_hat
    cz = cz0 + damp(CZQ) * q_hat
    cl = cl0 + damp(CLR) * r_hat + damp(CLP) * p_hat
    cm = cm0 + damp(CMQ) * q_hat + cz * (XCG_REF_FRAC_CBAR - xcg_frac_cbar)
    cn = (cn0 + damp(CNR) * r_hat + damp(CNP) * p_hat
          - cy * (XCG_REF_FRAC_CBAR - xcg_frac_cbar) * cbar_over_b)
    return cx, cy, cz, cl, cm, cn
