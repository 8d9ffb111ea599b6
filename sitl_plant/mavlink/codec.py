"""The plant's MAVLink codec: sensor frames, truth and surfaces out; actuator controls in.

The one place in the plant where MAVLink field names, scaled integers (``lat`` in 1e-7 deg,
``alt`` in mm, speeds in cm/s, ``cog`` in cdeg, accelerations in mG) and wire units (hPa,
degC, deg) appear. Every function is pure: no sockets, no clock, no state. The plant speaks
the stock ``ardupilotmega`` dialect only (it knows nothing of the vehicle's own dialect).

Frames: the stock HIL messages are already body FRD and earth NED (``HIL_STATE_QUATERNION``'s
``vx, vy, vz`` are north, east, down), so no axis flips are needed; altitudes are MSL, up
positive (= -down of the plant's NED origin, which sits at sea level).

Positions go out as latitude/longitude by a flat-earth projection about a
:class:`GeoOrigin`, with the WGS-84 meridian and prime-vertical radii at the origin's latitude.
The wire quantises what it carries: float32 for the ``HIL_SENSOR``/``AOA_SSA`` floats,
half an LSB of the scaled integers (lat/lon 0.5e-7 deg ~ 6 mm, alt 0.5 mm, speeds 0.5 cm/s,
accelerations 0.5 mG). Integers that would overflow their field saturate at its limits, and a
NaN sent in an integer field becomes 0 (float fields carry NaN as NaN).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, overload

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_plant.messages import ActuatorCommand, FloatArray, GpsSample, SensorFrame, SensorTruth

#: The dialect the plant speaks (for its endpoint): stock ardupilotmega, MAVLink 2.
DIALECT = mavlink

WGS84_A_M = 6378137.0  #: WGS-84 semi-major axis, m
WGS84_E2 = 6.69437999014e-3  #: WGS-84 first eccentricity squared
STANDARD_GRAVITY_M_S2 = 9.80665  #: 1 g, m/s^2 (the "G" of mG)
CELSIUS_ZERO_K = 273.15  #: 0 degC, K
PA_PER_HPA = 100.0
SEA_LEVEL_DENSITY_KG_M3 = 1.225  #: ISA sea-level density, for equivalent airspeed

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

GPS_FIX_3D = 3
N_SURFACES = 3  #: elevator, aileron, rudder
THROTTLE_CHANNEL = 3  #: ACTUATOR_OUTPUT_STATUS.actuator[3] / HIL_ACTUATOR_CONTROLS.controls[3]
_UINT16_UNKNOWN = 65535
_INT16_MAX = 32767
_INT32_MAX = 2**31 - 1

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


@dataclass(frozen=True, slots=True)
class GeoOrigin:
    """Geodetic position of the plant's NED origin (at sea level)."""

    lat_deg: float  #: latitude, deg, (-90, 90)
    lon_deg: float  #: longitude, deg, [-180, 180]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 < self.lat_deg < 90.0):
            raise ValueError(f"origin latitude {self.lat_deg} deg must be in (-90, 90)")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"origin longitude {self.lon_deg} deg must be in [-180, 180]")


@dataclass(frozen=True, slots=True)
class GpsFixQuality:
    """The ``HIL_GPS`` fields the plant's GPS model does not produce."""

    hdop: float  #: horizontal dilution of precision, dimensionless, >= 0
    vdop: float  #: vertical dilution of precision, dimensionless, >= 0
    satellites_visible: int  #: satellites used, 0..254


#: What a receiver with a clear sky reports; pass your own to :func:`encode_sensor_frame`.
NOMINAL_GPS_QUALITY = GpsFixQuality(hdop=0.8, vdop=1.2, satellites_visible=12)


def earth_radii_m(lat_deg: float) -> tuple[float, float]:
    """WGS-84 radii of curvature at a latitude.

    Parameters
    ----------
    lat_deg : float
        Geodetic latitude, deg.

    Returns
    -------
    tuple of float
        (meridian radius M, prime-vertical radius N), m; 1 m north is 1/M rad of latitude,
        1 m east is 1/(N cos lat) rad of longitude.
    """
    s = math.sin(math.radians(lat_deg))
    w = 1.0 - WGS84_E2 * s * s
    return WGS84_A_M * (1.0 - WGS84_E2) / w**1.5, WGS84_A_M / math.sqrt(w)


def ned_to_lat_lon_deg(north_m: float, east_m: float, origin: GeoOrigin) -> tuple[float, float]:
    """Flat-earth latitude and longitude of a NED offset from ``origin``.

    Parameters
    ----------
    north_m, east_m : float
        Offset from the origin, m, NED.
    origin : GeoOrigin
        Where the offset is measured from.

    Returns
    -------
    tuple of float
        (latitude, longitude), deg; longitude wrapped to [-180, 180).
    """
    meridian_m, prime_vertical_m = earth_radii_m(origin.lat_deg)
    lat_deg = origin.lat_deg + math.degrees(north_m / meridian_m)
    lon_deg = origin.lon_deg + math.degrees(
        east_m / (prime_vertical_m * math.cos(math.radians(origin.lat_deg)))
    )
    return lat_deg, (lon_deg + 180.0) % 360.0 - 180.0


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


def _clip_int(value: float, low: int, high: int) -> int:
    """Nearest integer, saturated to [low, high]; NaN gives 0."""
    if math.isnan(value):
        return 0
    return int(min(max(round(value), low), high))


def _int16(value: float) -> int:
    return _clip_int(value, -_INT16_MAX, _INT16_MAX)


def _uint16_known(value: float) -> int:
    """An unsigned 16-bit field whose 65535 means "unknown": saturate below it."""
    return _clip_int(value, 0, _UINT16_UNKNOWN - 1)


def _lat_lon_alt(position_ned_m: FloatArray, origin: GeoOrigin) -> tuple[int, int, int]:
    """(lat 1e-7 deg, lon 1e-7 deg, alt mm MSL) of a NED position."""
    lat_deg, lon_deg = ned_to_lat_lon_deg(
        float(position_ned_m[0]), float(position_ned_m[1]), origin
    )
    return (
        _clip_int(lat_deg * 1e7, -900_000_000, 900_000_000),
        _clip_int(lon_deg * 1e7, -1_800_000_000, 1_800_000_000),
        _clip_int(-1000.0 * float(position_ned_m[2]), -_INT32_MAX, _INT32_MAX),
    )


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
    lat, lon, alt = _lat_lon_alt(gps.position_ned_m, origin)
    vn, ve, vd = (float(v) for v in gps.velocity_ned_m_s)
    vel_cm_s = _uint16_known(100.0 * math.hypot(vn, ve))
    cog_cdeg = (
        _UINT16_UNKNOWN
        if vel_cm_s == 0
        else round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100.0) % 36000
    )
    return mavlink.MAVLink_hil_gps_message(
        time_usec=gps.time_us,
        fix_type=GPS_FIX_3D,
        lat=lat,
        lon=lon,
        alt=alt,
        eph=_uint16_known(100.0 * quality.hdop),
        epv=_uint16_known(100.0 * quality.vdop),
        vel=vel_cm_s,
        vn=_int16(100.0 * vn),
        ve=_int16(100.0 * ve),
        vd=_int16(100.0 * vd),
        cog=cog_cdeg,
        satellites_visible=_clip_int(quality.satellites_visible, 0, 254),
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


@overload
def encode_truth(
    truth: SensorTruth,
    origin: GeoOrigin,
    /,
    *,
    indicated_airspeed_m_s: float | None = None,
) -> mavlink.MAVLink_hil_state_quaternion_message: ...


@overload
def encode_truth(
    time_us: int,
    quaternion_bn: FloatArray,
    omega_b_rad_s: FloatArray,
    position_ned_m: FloatArray,
    velocity_ned_m_s: FloatArray,
    airspeed_m_s: float,
    specific_force_b_m_s2: FloatArray,
    origin: GeoOrigin,
    /,
    *,
    indicated_airspeed_m_s: float | None = None,
) -> mavlink.MAVLink_hil_state_quaternion_message: ...


def encode_truth(
    *args: Any,
    indicated_airspeed_m_s: float | None = None,
) -> mavlink.MAVLink_hil_state_quaternion_message:
    """Ground truth as ``HIL_STATE_QUATERNION`` (for logs and evaluation only).

    Two call forms: ``encode_truth(truth, origin)`` with a
    :class:`~sitl_plant.messages.SensorTruth`, or ``encode_truth(time_us, quaternion_bn,
    omega_b_rad_s, position_ned_m, velocity_ned_m_s, airspeed_m_s, specific_force_b_m_s2,
    origin)`` with the same quantities one by one.

    Parameters
    ----------
    *args
        ``truth`` (SensorTruth) and ``origin``; or ``time_us`` (int, us), ``quaternion_bn``
        ((4,) body->NED ``[w, x, y, z]``), ``omega_b_rad_s`` ((3,) rad/s, FRD),
        ``position_ned_m`` ((3,) m from the origin, NED), ``velocity_ned_m_s`` ((3,) m/s,
        NED), ``airspeed_m_s`` (true airspeed, m/s), ``specific_force_b_m_s2`` ((3,) m/s^2,
        FRD) and ``origin`` (GeoOrigin of the NED origin).
    indicated_airspeed_m_s : float, optional
        Indicated (equivalent) airspeed, m/s. Default: from a SensorTruth, the equivalent
        airspeed V sqrt(rho / rho0) with rho = p / (R T); otherwise the true airspeed.

    Returns
    -------
    MAVLink_hil_state_quaternion_message
        Quaternion w, x, y, z; rates rad/s; lat/lon 1e-7 deg; alt mm MSL; ``vx, vy, vz``
        north, east, down cm/s; airspeeds cm/s; ``xacc..zacc`` specific force in mG.
    """
    if len(args) == 2 and isinstance(args[0], SensorTruth):
        truth, origin = args
        values = (
            truth.time_us,
            truth.quaternion_bn,
            truth.omega_b_rad_s,
            truth.position_ned_m,
            truth.velocity_ned_m_s,
            truth.airspeed_m_s,
            truth.specific_force_b_m_s2,
        )
        if indicated_airspeed_m_s is None:
            density = truth.static_pressure_pa / (_ISA_R_J_KG_K * truth.temperature_k)
            indicated_airspeed_m_s = truth.airspeed_m_s * math.sqrt(
                max(density, 0.0) / SEA_LEVEL_DENSITY_KG_M3
            )
    elif len(args) == 8:
        values, origin = args[:7], args[7]
    else:
        raise TypeError("encode_truth takes (truth, origin) or the 7 quantities and origin")
    return _hil_state_quaternion(values, origin, indicated_airspeed_m_s)


def _hil_state_quaternion(
    values: tuple[Any, ...],
    origin: GeoOrigin,
    indicated_airspeed_m_s: float | None,
) -> mavlink.MAVLink_hil_state_quaternion_message:
    time_us, quaternion_bn, omega, position, velocity, airspeed_m_s, force = values
    lat, lon, alt = _lat_lon_alt(position, origin)
    ias = airspeed_m_s if indicated_airspeed_m_s is None else indicated_airspeed_m_s
    to_mg = 1000.0 / STANDARD_GRAVITY_M_S2
    return mavlink.MAVLink_hil_state_quaternion_message(
        time_usec=int(time_us),
        attitude_quaternion=[float(q) for q in quaternion_bn],
        rollspeed=float(omega[0]),
        pitchspeed=float(omega[1]),
        yawspeed=float(omega[2]),
        lat=lat,
        lon=lon,
        alt=alt,
        vx=_int16(100.0 * float(velocity[0])),
        vy=_int16(100.0 * float(velocity[1])),
        vz=_int16(100.0 * float(velocity[2])),
        ind_airspeed=_clip_int(100.0 * ias, 0, _UINT16_UNKNOWN),
        true_airspeed=_clip_int(100.0 * airspeed_m_s, 0, _UINT16_UNKNOWN),
        xacc=_int16(to_mg * float(force[0])),
        yacc=_int16(to_mg * float(force[1])),
        zacc=_int16(to_mg * float(force[2])),
    )


def _limits(limits_rad: Sequence[float] | FloatArray) -> tuple[float, float, float]:
    if len(limits_rad) != N_SURFACES:
        raise ValueError(f"need {N_SURFACES} surface limits (elevator, aileron, rudder)")
    elevator, aileron, rudder = (float(v) for v in limits_rad)
    if not min(elevator, aileron, rudder) > 0.0:
        raise ValueError(f"surface limits must be positive, got {tuple(limits_rad)}")
    return elevator, aileron, rudder


def _expect(msg: mavlink.MAVLink_message, msg_id: int) -> None:
    if msg.get_msgId() != msg_id:
        raise TypeError(f"expected MAVLink message id {msg_id}, got {msg.get_type()}")


def encode_actuator_positions(
    time_us: int,
    surfaces_rad: FloatArray,
    limits_rad: Sequence[float] | FloatArray,
    throttle_frac: float | None = None,
) -> mavlink.MAVLink_actuator_output_status_message:
    """The measured surface deflections as ``ACTUATOR_OUTPUT_STATUS`` (position sensor).

    ``ACTUATOR_OUTPUT_STATUS`` is chosen over ``SERVO_OUTPUT_RAW`` (integer PWM steps would
    quantise the deflection) and is the message that reports what the actuators are doing
    (``HIL_ACTUATOR_CONTROLS`` is autopilot -> simulator). Channels are those of
    ``HIL_ACTUATOR_CONTROLS``.

    Parameters
    ----------
    time_us : int
        Simulated time of the deflections, us.
    surfaces_rad : FloatArray
        (3,) actual elevator, aileron, rudder deflections, rad.
    limits_rad : sequence of float
        (3,) elevator, aileron, rudder position limits, rad, > 0.
    throttle_frac : float, optional
        Throttle the engine is flying with, 0..1.

    Returns
    -------
    MAVLink_actuator_output_status_message
        ``actuator[0..2]`` = deflection / limit (float32, -1..1 within the limits),
        ``actuator[3]`` = throttle (when given); ``active`` has the bits of the channels
        filled; the other channels 0.
    """
    limits = _limits(limits_rad)
    actuator = [float(s) / lim for s, lim in zip(surfaces_rad, limits, strict=True)]
    if throttle_frac is not None:
        actuator.append(float(throttle_frac))
    return mavlink.MAVLink_actuator_output_status_message(
        time_usec=int(time_us),
        active=(1 << len(actuator)) - 1,
        actuator=actuator + [0.0] * (32 - len(actuator)),
    )


def decode_actuator_controls(
    msg: mavlink.MAVLink_hil_actuator_controls_message,
    limits_rad: Sequence[float] | FloatArray,
) -> tuple[int, ActuatorCommand]:
    """The autopilot's command from ``HIL_ACTUATOR_CONTROLS``.

    Parameters
    ----------
    msg : MAVLink_hil_actuator_controls_message
        ``controls[0..2]`` = elevator, aileron, rudder normalised by their position limits,
        ``controls[3]`` = throttle 0..1.
    limits_rad : sequence of float
        (3,) the plant's elevator, aileron, rudder position limits, rad, > 0.

    Returns
    -------
    tuple of (int, ActuatorCommand)
        (``time_usec`` the command answers, us; the command in rad and throttle fraction).
        Nothing is clipped or checked: NaN or infinite controls come out as such, for the
        plant to refuse (:class:`~sitl_plant.messages.InvalidCommandError`).
    """
    _expect(msg, mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS)
    elevator, aileron, rudder = _limits(limits_rad)
    controls = msg.controls
    return int(msg.time_usec), ActuatorCommand(
        elevator_rad=float(controls[0]) * elevator,
        aileron_rad=float(controls[1]) * aileron,
        rudder_rad=float(controls[2]) * rudder,
        throttle_frac=float(controls[THROTTLE_CHANNEL]),
    )


def encode_heartbeat() -> mavlink.MAVLink_heartbeat_message:
    """The plant's 1 Hz ``HEARTBEAT``: a generic component that is not an autopilot.

    Returns
    -------
    MAVLink_heartbeat_message
        ``type`` MAV_TYPE_GENERIC, ``autopilot`` MAV_AUTOPILOT_INVALID, no mode flags,
        ``system_status`` MAV_STATE_ACTIVE.
    """
    return mavlink.MAVLink_heartbeat_message(
        type=mavlink.MAV_TYPE_GENERIC,
        autopilot=mavlink.MAV_AUTOPILOT_INVALID,
        base_mode=0,
        custom_mode=0,
        system_status=mavlink.MAV_STATE_ACTIVE,
        mavlink_version=3,
    )


def encode_frame_messages(
    frame: SensorFrame,
    truth: SensorTruth,
    surfaces_rad: FloatArray,
    limits_rad: FloatArray,
    throttle_frac: float,
    origin: GeoOrigin,
) -> list[mavlink.MAVLink_message]:
    """Everything the plant sends for one frame, in order, ``HIL_SENSOR`` last.

    ``AOA_SSA`` and ``HIL_GPS`` when sampled, ``HIL_STATE_QUATERNION`` (truth, for logs),
    ``ACTUATOR_OUTPUT_STATUS`` (the actual surfaces and throttle), then ``HIL_SENSOR``.

    Parameters
    ----------
    frame : SensorFrame
        The sensor samples of the frame.
    truth : SensorTruth
        The true state they were taken from.
    surfaces_rad : FloatArray
        (3,) actual elevator, aileron, rudder, rad.
    limits_rad : FloatArray
        (3,) their position limits, rad (the normalisation).
    throttle_frac : float
        Throttle in force, 0..1.
    origin : GeoOrigin
        Latitude and longitude of the plant's NED origin.

    Returns
    -------
    list
        The messages to send.
    """
    msgs = encode_sensor_frame(frame, origin)
    msgs.insert(-1, encode_truth(truth, origin))
    msgs.insert(
        -1, encode_actuator_positions(frame.time_us, surfaces_rad, limits_rad, throttle_frac)
    )
    return msgs
