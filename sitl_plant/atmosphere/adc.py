"""Atmospheres: the Stevens & Lewis model's own ("ADC") and the U.S. Standard Atmosphere 1976.

Both return (density kg/m^3, speed of sound m/s, static pressure Pa, temperature K) at a
geometric altitude in metres. The ADC model is the book's subroutine ADC, converted to SI
at its interface; ISA 1976 covers 0-32 km (troposphere, tropopause, lower stratosphere)
with the geopotential correction.

References
----------
Stevens & Lewis, App. A, subroutine ADC; U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562).
"""

from __future__ import annotations

import math

import numba

from sitl_plant.units import FT_TO_M, PSF_TO_PA, RANKINE_TO_K, SLUG_FT3_TO_KG_M3

ATMOSPHERE_MODELS = ("stevens_lewis", "isa1976")
ATMOSPHERE_STEVENS_LEWIS = 0
ATMOSPHERE_ISA1976 = 1

_R_AIR_J_KG_K = 287.05287
_GAMMA_AIR = 1.4
_G0_M_S2 = 9.80665
_EARTH_RADIUS_M = 6356766.0
#: (base geopotential altitude m, base temperature K, lapse K/m, base pressure Pa)
_ISA_LAYERS = (
    (0.0, 288.15, -0.0065, 101325.0),
    (11000.0, 216.65, 0.0, 22632.06),
    (20000.0, 216.65, 0.001, 5474.889),
)


@numba.njit(cache=True, error_model="numpy")
def stevens_lewis_atmosphere(altitude_m: float) -> tuple[float, float, float, float]:
    """The book's ADC atmosphere (linear temperature, rho = rho0 tau^4.14).

    Parameters
    ----------
    altitude_m : float
        Altitude above sea level, m.

    Returns
    -------
    tuple of float
        (density kg/m^3, speed of sound m/s, static pressure Pa, temperature K).
    """
    h_ft = altitude_m / FT_TO_M
    tfac = 1.0 - 0.703e-5 * h_ft
    temp_r = 390.0 if h_ft >= 35000.0 else 519.0 * tfac
    rho_slug_ft3 = 2.377e-3 * tfac**4.14
    sound_ft_s = math.sqrt(1.4 * 1716.3 * temp_r)
    ps_psf = 1715.0 * rho_slug_ft3 * temp_r
    return (
        rho_slug_ft3 * SLUG_FT3_TO_KG_M3,
        sound_ft_s * FT_TO_M,
        ps_psf * PSF_TO_PA,
        temp_r * RANKINE_TO_K,
    )


@numba.njit(cache=True, error_model="numpy")
def isa1976_atmosphere(altitude_m: float) -> tuple[float, float, float, float]:
    """U.S. Standard Atmosphere 1976 below 32 km (extrapolated above).

    Parameters
    ----------
    altitude_m : float
        Geometric altitude above sea level, m.

    Returns
    -------
    tuple of float
        (density kg/m^3, speed of sound m/s, static pressure Pa, temperature K).
    """
    hgp = _EARTH_RADIUS_M * altitude_m / (_EARTH_RADIUS_M + altitude_m)
    k = 0
    for i in range(len(_ISA_LAYERS)):
        if hgp >= _ISA_LAYERS[i][0]:
            k = i
    h_b, t_b, lapse, p_b = _ISA_LAYERS[k]
    temp_k = t_b + lapse * (hgp - h_b)
    if lapse == 0.0:
        pressure_pa = p_b * math.exp(-_G0_M_S2 * (hgp - h_b) / (_R_AIR_J_KG_K * t_b))
    else:
        pressure_pa = p_b * (temp_k / t_b) ** (-_G0_M_S2 / (_R_AIR_J_KG_K * lapse))
    rho = pressure_pa / (_R_AIR_J_KG_K * temp_k)
    return rho, math.sqrt(_GAMMA_AIR * _R_AIR_J_KG_K * temp_k), pressure_pa, temp_k


@numba.njit(cache=True, error_model="numpy")
def atmosphere(model: int, altitude_m: float) -> tuple[float, float, float, float]:
    """Dispatch to the selected atmosphere (``ATMOSPHERE_STEVENS_LEWIS`` or ``ATMOSPHERE_ISA1976``).

    Parameters
    ----------
    model : int
        Atmosphere selector.
    altitude_m : float
        Altitude above sea level, m.

    Returns
    -------
    tuple of float
        (density kg/m^3, speed of sound m/s, static pressure Pa, temperature K).
    """
    if model == ATMOSPHERE_ISA1976:
        return isa1976_atmosphere(altitude_m)
    return stevens_lewis_atmosphere(altitude_m)
