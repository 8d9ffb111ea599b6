"""The aerodynamic tables' validity envelope."""

from __future__ import annotations

import math

import numba

#: The tables' validity range (Stevens & Lewis): alpha -10..45 deg, beta +-30 deg.
ALPHA_MIN_RAD = math.radians(-10.0)
ALPHA_MAX_RAD = math.radians(45.0)
BETA_MAX_RAD = math.radians(30.0)


@numba.njit(cache=True, error_model="numpy")
def in_envelope(alpha_rad: float, beta_rad: float) -> bool:
    """Whether the flow angles lie inside the aerodynamic tables' range.

    Parameters
    ----------
    alpha_rad, beta_rad : float
        Angle of attack and sideslip, rad.

    Returns
    -------
    bool
        True inside alpha -10..45 deg and |beta| <= 30 deg.
    """
    return ALPHA_MIN_RAD <= alpha_rad <= ALPHA_MAX_RAD and abs(beta_rad) <= BETA_MAX_RAD
