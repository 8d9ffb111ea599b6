"""What the plant's codec modules share: its dialect and the wire's constants.

The conventions the flight computer's codec must agree with (WGS-84, standard gravity, the
hPa and degC scalings, the channels, :class:`~simlink.wire.GeoOrigin`) are
:mod:`simlink.wire`'s. Here: the ``fields_updated`` bits of ``HIL_SENSOR`` per sensor, the
``HIL_GPS`` fields the GPS model does not produce, and the ISA 1976 atmosphere of
``HIL_SENSOR.pressure_alt`` (the pressure altitude of the static pressure, standard
setting 1013.25 hPa, valid to 20 km).
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from simlink.wire import STANDARD_GRAVITY_M_S2

#: The dialect the plant speaks (for its endpoint): stock ardupilotmega, MAVLink 2.
DIALECT = mavlink

UINT16_UNKNOWN = 65535  #: an unsigned 16-bit field's "unknown"

#: fields_updated bits of HIL_SENSOR, per sensor
IMU_BITS = (
    mavlink.HIL_SENSOR_UPDATED_XACC
    | mavlink.HIL_SENSOR_UPDATED_YACC
    | mavlink.HIL_SENSOR_UPDATED_ZACC
    | mavlink.HIL_SENSOR_UPDATED_XGYRO
    | mavlink.HIL_SENSOR_UPDATED_YGYRO
    | mavlink.HIL_SENSOR_UPDATED_ZGYRO
)
MAG_BITS = (
    mavlink.HIL_SENSOR_UPDATED_XMAG
    | mavlink.HIL_SENSOR_UPDATED_YMAG
    | mavlink.HIL_SENSOR_UPDATED_ZMAG
)
BARO_BITS = (
    mavlink.HIL_SENSOR_UPDATED_ABS_PRESSURE
    | mavlink.HIL_SENSOR_UPDATED_PRESSURE_ALT
    | mavlink.HIL_SENSOR_UPDATED_TEMPERATURE
)
PITOT_BITS = mavlink.HIL_SENSOR_UPDATED_DIFF_PRESSURE

#: ``HIL_GPS`` as a receiver with a clear sky reports it: HDOP, VDOP, satellites used
GPS_HDOP, GPS_VDOP, GPS_SATELLITES = 0.8, 1.2, 12

# ISA 1976 troposphere and lower stratosphere (geopotential altitude).
ISA_R_J_KG_K = 287.05287
ISA_SEA_LEVEL_PA = 101325.0
ISA_SEA_LEVEL_K = 288.15
ISA_LAPSE_K_M = -0.0065
ISA_TROPOPAUSE_M = 11000.0
ISA_TROPOPAUSE_K = ISA_SEA_LEVEL_K + ISA_LAPSE_K_M * ISA_TROPOPAUSE_M
ISA_TROPOSPHERE_EXPONENT = -ISA_R_J_KG_K * ISA_LAPSE_K_M / STANDARD_GRAVITY_M_S2
ISA_TROPOPAUSE_PA = ISA_SEA_LEVEL_PA * (ISA_TROPOPAUSE_K / ISA_SEA_LEVEL_K) ** (
    1.0 / ISA_TROPOSPHERE_EXPONENT
)
