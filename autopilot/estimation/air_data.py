"""Air-data relations of the estimator: ISA barometric altitude, impact pressure, density.

Standard-atmosphere constants (ISA troposphere) and the isentropic (subsonic) / Rayleigh
pitot (supersonic) impact-pressure relations, with the derivatives the EKF needs.

References
----------
ICAO Doc 7488 / U.S. Standard Atmosphere 1976, troposphere layer; NASA RP-1046 (Gracey,
"Measurement of aircraft speed and altitude"), eq. (6) and (7) for q_c(M).
"""

from __future__ import annotations

import math

import numba

ISA_T0_K = 288.15  #: sea-level temperature, K
ISA_LAPSE_K_M = 0.0065  #: troposphere lapse rate, K/m
ISA_P0_PA = 101325.0  #: sea-level pressure, Pa
R_AIR_J_KG_K = 287.05287  #: specific gas constant of dry air, J/(kg K)
G0_M_S2 = 9.80665  #: standard gravity of the barometric formula, m/s^2
GAMMA_AIR = 1.4  #: ratio of specific heats
BARO_EXPONENT = R_AIR_J_KG_K * ISA_LAPSE_K_M / G0_M_S2  #: R L / g0, ~0.190263
_RAYLEIGH_K = 166.92158  #: constant of the Rayleigh pitot formula for gamma = 1.4


@numba.njit(cache=True)
def baro_altitude_m(static_pressure_pa: float) -> tuple[float, float]:
    """Return the ISA pressure altitude and its derivative with respect to pressure.

    ``h = T0/L (1 - (p/p0)^(R L/g0))``.

    Parameters
    ----------
    static_pressure_pa : float
        Static pressure, Pa (> 0).

    Returns
    -------
    altitude_m, dh_dp_m_pa : float
        Pressure altitude, m; ``dh/dp = -R T(h) / (g0 p)``, m/Pa (negative).
    """
    ratio = (static_pressure_pa / ISA_P0_PA) ** BARO_EXPONENT
    altitude_m = ISA_T0_K / ISA_LAPSE_K_M * (1.0 - ratio)
    dh_dp = -ISA_T0_K * R_AIR_J_KG_K * ratio / (G0_M_S2 * static_pressure_pa)
    return altitude_m, dh_dp


@numba.njit(cache=True)
def isa_pressure_temperature(altitude_m: float) -> tuple[float, float]:
    """Return the ISA troposphere static pressure and temperature at an altitude.

    Parameters
    ----------
    altitude_m : float
        Geopotential altitude above mean sea level, m (troposphere, below 11 km).

    Returns
    -------
    pressure_pa, temperature_k : float
        Static pressure, Pa; air temperature ``T0 - L h``, K.
    """
    temperature_k = ISA_T0_K - ISA_LAPSE_K_M * altitude_m
    pressure_pa = ISA_P0_PA * (temperature_k / ISA_T0_K) ** (1.0 / BARO_EXPONENT)
    return pressure_pa, temperature_k


@numba.njit(cache=True)
def impact_pressure_pa(
    airspeed_m_s: float, static_pressure_pa: float, temperature_k: float
) -> tuple[float, float]:
    """Return the pitot impact pressure q_c and its derivative with respect to airspeed.

    Subsonic: ``q_c = p ((1 + 0.2 M^2)^3.5 - 1)``; supersonic (Rayleigh pitot):
    ``q_c = p (166.92158 M^7 / (7 M^2 - 1)^2.5 - 1)``; both continuous with their first
    derivative at M = 1.

    Parameters
    ----------
    airspeed_m_s : float
        True airspeed, m/s (>= 0).
    static_pressure_pa : float
        Static pressure, Pa.
    temperature_k : float
        Static air temperature, K.

    Returns
    -------
    q_c_pa, dq_dv_pa_s_m : float
        Impact pressure, Pa; its derivative with respect to airspeed, Pa s/m.

    References
    ----------
    NASA RP-1046, eq. (6) (subsonic) and (7) (supersonic).
    """
    sound_m_s = math.sqrt(GAMMA_AIR * R_AIR_J_KG_K * temperature_k)
    mach = airspeed_m_s / sound_m_s
    p = static_pressure_pa
    if mach <= 1.0:
        base = 1.0 + 0.2 * mach * mach
        q_c = p * (base**3.5 - 1.0)
        dq_dm = 1.4 * p * mach * base**2.5
    else:
        den = 7.0 * mach * mach - 1.0
        q_c = p * (_RAYLEIGH_K * mach**7 / den**2.5 - 1.0)
        dq_dm = p * _RAYLEIGH_K * mach**6 * (14.0 * mach * mach - 7.0) / den**3.5
    return q_c, dq_dm / sound_m_s


@numba.njit(cache=True)
def impact_pressure_air_data_variance(
    airspeed_m_s: float,
    static_pressure_pa: float,
    temperature_k: float,
    pressure_sigma_pa: float,
    temperature_sigma_k: float,
) -> float:
    """Return the variance the baro's noise adds to a predicted impact pressure, Pa^2.

    At a given airspeed ``q_c = p g(M)`` with ``M = V / sqrt(gamma R T)``, so
    ``dq_c/dp = q_c / p`` and ``dq_c/dT = -(dq_c/dV) V / (2 T)``: 0.2 K of temperature
    noise moves q_c by ~15 Pa at 200 m/s, 4000 m, three times the pitot's own noise.

    Parameters
    ----------
    airspeed_m_s : float
        True airspeed, m/s.
    static_pressure_pa, temperature_k : float
        The baro sample the prediction uses, Pa and K.
    pressure_sigma_pa, temperature_sigma_k : float
        Their noise, Pa and K.

    Returns
    -------
    float
        ``(dq_c/dp sigma_p)^2 + (dq_c/dT sigma_T)^2``, Pa^2.
    """
    q_c, dq_dv = impact_pressure_pa(airspeed_m_s, static_pressure_pa, temperature_k)
    dq_dp = q_c / static_pressure_pa
    dq_dt = -dq_dv * airspeed_m_s / (2.0 * temperature_k)
    return (dq_dp * pressure_sigma_pa) ** 2 + (dq_dt * temperature_sigma_k) ** 2


@numba.njit(cache=True)
def airspeed_from_impact_pressure(
    q_c_pa: float, static_pressure_pa: float, temperature_k: float
) -> float:
    """Return the true airspeed (m/s) that gives an impact pressure (inverse of the above).

    Closed form below Mach 1, Newton iterations on the Rayleigh formula above.

    Parameters
    ----------
    q_c_pa : float
        Impact pressure, Pa (>= 0; negative values give 0).
    static_pressure_pa : float
        Static pressure, Pa.
    temperature_k : float
        Static air temperature, K.

    Returns
    -------
    float
        True airspeed, m/s.
    """
    sound_m_s = math.sqrt(GAMMA_AIR * R_AIR_J_KG_K * temperature_k)
    ratio = max(q_c_pa, 0.0) / static_pressure_pa
    mach = math.sqrt(5.0 * ((ratio + 1.0) ** (2.0 / 7.0) - 1.0))
    if mach > 1.0:
        v = mach * sound_m_s
        for _ in range(20):
            q, dq = impact_pressure_pa(v, static_pressure_pa, temperature_k)
            v -= (q - q_c_pa) / dq
        return v
    return mach * sound_m_s


@numba.njit(cache=True)
def air_density_kg_m3(static_pressure_pa: float, temperature_k: float) -> float:
    """Return the air density ``p / (R T)`` (ideal gas).

    Parameters
    ----------
    static_pressure_pa : float
        Static pressure, Pa.
    temperature_k : float
        Air temperature, K (> 0).

    Returns
    -------
    float
        Air density, kg/m^3.
    """
    return static_pressure_pa / (R_AIR_J_KG_K * temperature_k)
