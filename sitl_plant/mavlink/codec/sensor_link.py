"""The sensor frame on the wire: ``AOA_SSA``, ``HIL_GPS``, then ``HIL_SENSOR``.

The stock HIL messages are already body FRD and earth NED, so no axis flips are needed;
altitudes are MSL, up positive (= -down of the plant's NED origin, which sits at sea level).
The wire quantises what it carries: float32 for the ``HIL_SENSOR``/``AOA_SSA`` floats, half
an LSB of the scaled integers (lat/lon 0.5e-7 deg ~ 6 mm, alt 0.5 mm, speeds 0.5 cm/s, ``cog``
0.5 cdeg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from simlink.wire import CELSIUS_ZERO_K, GPS_FIX_3D, PA_PER_HPA, GeoOrigin, clip_int
from sitl_plant.mavlink.codec.air_data import pressure_altitude_m
from sitl_plant.mavlink.codec.wire import (
    UINT16_UNKNOWN,
    int16,
    lat_lon_alt,
    mavlink,
    uint16_known,
)
from sitl_plant.messages import GpsSample, SensorFrame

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


@dataclass(frozen=True, slots=True)
class GpsFixQuality:
    """The ``HIL_GPS`` fields the plant's GPS model does not produce."""

    hdop: float  #: horizontal dilution of precision, dimensionless, >= 0
    vdop: float  #: vertical dilution of precision, dimensionless, >= 0
    satellites_visible: int  #: satellites used, 0..254


#: What a receiver with a clear sky reports; pass your own to :func:`encode_sensor_frame`.
NOMINAL_GPS_QUALITY = GpsFixQuality(hdop=0.8, vdop=1.2, satellites_visible=12)


def _hil_sensor(frame: SensorFrame) -> mavlink.MAVLink_hil_sensor_message:
    fields = IMU_BITS
    acc = frame.imu.specific_force_b_m_s2
    gyro = frame.imu.omega_b_rad_s
    mag = (0.0, 0.0, 0.0)
    abs_hpa = diff_hpa = pressure_alt = temperature_c = 0.0
    if frame.mag is not None:
        fields |= MAG_BITS
        mag = frame.mag.field_b_gauss
    if frame.baro is not None:
        fields |= BARO_BITS
        abs_hpa = frame.baro.static_pressure_pa / PA_PER_HPA
        pressure_alt = pressure_altitude_m(frame.baro.static_pressure_pa)
        temperature_c = frame.baro.temperature_k - CELSIUS_ZERO_K
    if frame.pitot is not None:
        fields |= PITOT_BITS
        diff_hpa = frame.pitot.differential_pressure_pa / PA_PER_HPA
    return mavlink.MAVLink_hil_sensor_message(
        time_usec=frame.time_us,
        xacc=float(acc[0]),
        yacc=float(acc[1]),
        zacc=float(acc[2]),
        xgyro=float(gyro[0]),
        ygyro=float(gyro[1]),
        zgyro=float(gyro[2]),
        xmag=float(mag[0]),
        ymag=float(mag[1]),
        zmag=float(mag[2]),
        abs_pressure=float(abs_hpa),
        diff_pressure=float(diff_hpa),
        pressure_alt=float(pressure_alt),
        temperature=float(temperature_c),
        fields_updated=fields,
        id=0,
    )


def _hil_gps(
    gps: GpsSample, origin: GeoOrigin, quality: GpsFixQuality
) -> mavlink.MAVLink_hil_gps_message:
    lat, lon, alt = lat_lon_alt(gps.position_ned_m, origin)
    vn, ve, vd = (float(v) for v in gps.velocity_ned_m_s)
    vel_cm_s = uint16_known(100.0 * math.hypot(vn, ve))
    cog_cdeg = (
        UINT16_UNKNOWN
        if vel_cm_s == 0
        else round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100.0) % 36000
    )
    return mavlink.MAVLink_hil_gps_message(
        time_usec=gps.time_us,
        fix_type=GPS_FIX_3D,
        lat=lat,
        lon=lon,
        alt=alt,
        eph=uint16_known(100.0 * quality.hdop),
        epv=uint16_known(100.0 * quality.vdop),
        vel=vel_cm_s,
        vn=int16(100.0 * vn),
        ve=int16(100.0 * ve),
        vd=int16(100.0 * vd),
        cog=cog_cdeg,
        satellites_visible=clip_int(quality.satellites_visible, 0, 254),
        id=0,
        yaw=0,
    )


def encode_sensor_frame(
    frame: SensorFrame,
    origin: GeoOrigin,
    gps_quality: GpsFixQuality = NOMINAL_GPS_QUALITY,
) -> list[mavlink.MAVLink_message]:
    """The messages that carry one sensor frame, ``HIL_SENSOR`` last.

    Parameters
    ----------
    frame : SensorFrame
        The frame; IMU always, the other sensors when they produced a sample.
    origin : GeoOrigin
        Geodetic position of the NED origin, for ``HIL_GPS``.
    gps_quality : GpsFixQuality, optional
        DOPs and satellite count reported with a fix.

    Returns
    -------
    list of MAVLink_message
        ``AOA_SSA`` if the vanes sampled (``time_usec`` = vane time, AOA/SSA in deg), then
        ``HIL_GPS`` if a fix is present (``time_usec`` = the fix time, older than the frame by
        the GPS latency; 3D fix), then ``HIL_SENSOR`` (``time_usec`` = frame time; accel m/s^2,
        gyro rad/s, mag gauss, pressures hPa, ``pressure_alt`` m, temperature degC;
        ``fields_updated`` has exactly the bits of the sensors in this frame). Sending
        ``HIL_SENSOR`` last lets a receiver take it as the end of the frame. Every sample of
        ``HIL_SENSOR`` is stamped with the frame time.
    """
    out: list[mavlink.MAVLink_message] = []
    if frame.vanes is not None:
        out.append(
            mavlink.MAVLink_aoa_ssa_message(
                time_usec=frame.vanes.time_us,
                AOA=math.degrees(frame.vanes.alpha_rad),
                SSA=math.degrees(frame.vanes.beta_rad),
            )
        )
    if frame.gps is not None:
        out.append(_hil_gps(frame.gps, origin, gps_quality))
    out.append(_hil_sensor(frame))
    return out
