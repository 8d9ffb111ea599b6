"""Air-data fields the wire carries that the plant's models do not give directly.

``HIL_SENSOR.pressure_alt`` (the ISA 1976 pressure altitude of the static pressure) and
``HIL_STATE_QUATERNION.ind_airspeed`` (the equivalent airspeed of the true state).
"""

from __future__ import annotations

import math

from simlink.wire import SEA_LEVEL_DENSITY_KG_M3, STANDARD_GRAVITY_M_S2
from sitl_plant.messages import SensorTruth

# ISA 1976 troposphere and lower stratosphere (geopotential altitude).
_ISA_R_J_KG_K = 287.05287
_ISA_SEA_LEVEL_PA = 101325.0
_ISA_SEA_LEVEL_K = 288.15
_ISA_LAPSE_K_M = -0.0065
_ISA_TROPOPAUSE_M = 11000.0
_ISA_TROPOPAUSE_K = _ISA_SEA_LEVEL_K + _ISA_LAPSE_K_M * _ISA_TROPOPAUSE_M
_ISA_TROPOSPHERE_EXPONENT = -_ISA_R_J_KG_K * _ISA_LAPSE_K_M / STANDARD_GRAVITY_M_S2
_ISA_TROPOPAUSE_PA = _ISA_SEA_LEVEL_PA * (_ISA_TROPOPAUSE_K / _ISA_SEA_LEVEL_K) ** (
    1.0 / _ISA_TROPOSPHERE_EXPONENT
)


def pressure_altitude_m(static_pressure_pa: float) -> float:
    """ISA 1976 pressure altitude (standard setting 1013.25 hPa), valid up to 20 km.

    Parameters
    ----------
    static_pressure_pa : float
        Static pressure, Pa, > 0.

    Returns
    -------
    float
        Geopotential pressure altitude, m (NaN for a non-positive or NaN pressure).
    """
    if not static_pressure_pa > 0.0:
        return math.nan
    if static_pressure_pa >= _ISA_TROPOPAUSE_PA:
        ratio = static_pressure_pa / _ISA_SEA_LEVEL_PA
        return _ISA_SEA_LEVEL_K / _ISA_LAPSE_K_M * (ratio**_ISA_TROPOSPHERE_EXPONENT - 1.0)
    scale_height_m = _ISA_R_J_KG_K * _ISA_TROPOPAUSE_K / STANDARD_GRAVITY_M_S2
    return _ISA_TROPOPAUSE_M - scale_height_m * math.log(static_pressure_pa / _ISA_TROPOPAUSE_PA)


def equivalent_airspeed_m_s(truth: SensorTruth) -> float:
    """Equivalent airspeed V sqrt(rho / rho0) of a true state, rho = p / (R T).

    Parameters
    ----------
    truth : SensorTruth
        True airspeed, static pressure and temperature.

    Returns
    -------
    float
        Equivalent airspeed, m/s (0 for a non-positive density).
    """
    density = truth.static_pressure_pa / (_ISA_R_J_KG_K * truth.temperature_k)
    return truth.airspeed_m_s * math.sqrt(max(density, 0.0) / SEA_LEVEL_DENSITY_KG_M3)
