"""Plant link of the flight computer: HIL sensors, GPS, vanes and truth in; surfaces out.

Frames: the HIL messages are body FRD and earth NED already, no axis flips. GPS positions come
in as latitude/longitude and leave as NED metres about a home
:class:`~simlink.wire.GeoOrigin`; down = -altitude MSL. Surfaces travel
normalised by their position limits, so both sides must be given the same limits (the
plant's 25, 21.5 and 30 deg).

Every field read is bounded (:mod:`~autopilot.mavlink.codec.field_bounds`): a decoder
raises :class:`~autopilot.mavlink.codec.field_bounds.FieldRefusedError`, naming the field,
rather than return a physically impossible (or NaN, or infinite) value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.mavlink.codec.field_bounds import checked, checked_sample_time
from autopilot.mavlink.codec.telemetry import wire_float, wire_time_us
from autopilot.mavlink.codec.wire import (
    N_CONTROLS,
    MavlinkMessage,
    as_vector,
    dialect,
    geo_position,
    surface_limits,
)
from autopilot.messages import (
    BaroSample,
    FloatArray,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    SurfaceCommand,
    VaneSample,
)
from simlink.wire import (
    CELSIUS_ZERO_K,
    GPS_FIX_3D,
    N_SURFACES,
    PA_PER_HPA,
    STANDARD_GRAVITY_M_S2,
    THROTTLE_CHANNEL,
    GeoOrigin,
    expect_message,
)

_SURFACE_NAMES = ("elevator", "aileron", "rudder")  #: actuator[0..2]


@dataclass(frozen=True, slots=True)
class TruthSample:
    """The simulator's ground truth from ``HIL_STATE_QUATERNION`` (logs, truth feedback)."""

    time_us: int  #: simulated time, us
    quaternion_bn: FloatArray  #: (4,) attitude body->NED [w, x, y, z]
    omega_b_rad_s: FloatArray  #: (3,) body rates p, q, r, rad/s, FRD
    position_ned_m: FloatArray  #: (3,) position about home, m, NED; down = -altitude MSL
    velocity_ned_m_s: FloatArray  #: (3,) velocity, m/s, NED
    indicated_airspeed_m_s: float  #: indicated airspeed, m/s
    true_airspeed_m_s: float  #: true airspeed, m/s
    specific_force_b_m_s2: FloatArray  #: (3,) specific force, m/s^2, FRD


def decode_hil_sensor(
    msg: MavlinkMessage,
) -> tuple[ImuSample, MagSample | None, BaroSample | None, PitotSample | None]:
    """The samples of one ``HIL_SENSOR``, by its ``fields_updated`` bits.

    Parameters
    ----------
    msg : MAVLink_hil_sensor_message
        Accel m/s^2, gyro rad/s, mag gauss (FRD), pressures hPa, temperature degC.

    Returns
    -------
    tuple
        (imu, mag, baro, pitot), all stamped with ``time_usec``. The IMU is always decoded;
        ``mag`` needs all three mag bits, ``baro`` the absolute-pressure bit (its temperature
        is NaN unless the temperature bit is set too), ``pitot`` the differential-pressure
        bit; a sensor without its bits is ``None``. Pressures in Pa, temperature in K.

    Raises
    ------
    FieldRefusedError
        If a field it decodes is outside its bound (fields of sensors without their bits,
        and ``pressure_alt``, are not read).
    """
    mav = dialect()
    expect_message(msg, mav.MAVLINK_MSG_ID_HIL_SENSOR)
    time_us = int(msg.time_usec)
    bits = int(msg.fields_updated)
    imu = ImuSample(
        time_us=time_us,
        specific_force_b_m_s2=_fields(msg, "HIL_SENSOR", ("xacc", "yacc", "zacc")),
        omega_b_rad_s=_fields(msg, "HIL_SENSOR", ("xgyro", "ygyro", "zgyro")),
    )
    mag_bits = (
        mav.HIL_SENSOR_UPDATED_XMAG | mav.HIL_SENSOR_UPDATED_YMAG | mav.HIL_SENSOR_UPDATED_ZMAG
    )
    mag = None
    if bits & mag_bits == mag_bits:
        mag = MagSample(
            time_us=time_us, field_b_gauss=_fields(msg, "HIL_SENSOR", ("xmag", "ymag", "zmag"))
        )
    baro = None
    if bits & mav.HIL_SENSOR_UPDATED_ABS_PRESSURE:
        temperature_k = (
            checked("HIL_SENSOR.temperature", msg.temperature) + CELSIUS_ZERO_K
            if bits & mav.HIL_SENSOR_UPDATED_TEMPERATURE
            else math.nan
        )
        baro = BaroSample(
            time_us=time_us,
            static_pressure_pa=checked("HIL_SENSOR.abs_pressure", msg.abs_pressure) * PA_PER_HPA,
            temperature_k=temperature_k,
        )
    pitot = None
    if bits & mav.HIL_SENSOR_UPDATED_DIFF_PRESSURE:
        diff_hpa = checked("HIL_SENSOR.diff_pressure", msg.diff_pressure)
        pitot = PitotSample(time_us=time_us, differential_pressure_pa=diff_hpa * PA_PER_HPA)
    return imu, mag, baro, pitot


def _fields(msg: MavlinkMessage, kind: str, names: Sequence[str]) -> FloatArray:
    """The named fields of ``msg`` as a vector, each checked against its bound."""
    return as_vector([checked(f"{kind}.{name}", getattr(msg, name)) for name in names])


def decode_aoa_ssa(msg: MavlinkMessage, time_us: int | None = None) -> VaneSample:
    """The vane sample of one ``AOA_SSA`` (AOA and SSA in deg).

    Parameters
    ----------
    msg : MAVLink_aoa_ssa_message
        The message.
    time_us : int, optional
        Time to stamp the sample with, us; default the message's ``time_usec`` (the vane
        sample time). Pass the frame time for senders that leave ``time_usec`` at 0.

    Returns
    -------
    VaneSample
        Angle of attack and sideslip, rad.

    Raises
    ------
    FieldRefusedError
        If AOA or SSA is outside its bound.
    """
    expect_message(msg, dialect().MAVLINK_MSG_ID_AOA_SSA)
    return VaneSample(
        time_us=int(msg.time_usec) if time_us is None else int(time_us),
        alpha_rad=math.radians(checked("AOA_SSA.AOA", msg.AOA)),
        beta_rad=math.radians(checked("AOA_SSA.SSA", msg.SSA)),
    )


def home_from_hil_gps(msg: MavlinkMessage) -> GeoOrigin:
    """A home at the horizontal position of a ``HIL_GPS`` fix (e.g. the first one).

    Parameters
    ----------
    msg : MAVLink_hil_gps_message
        The fix.

    Returns
    -------
    GeoOrigin
        Its latitude and longitude, deg.

    Raises
    ------
    FieldRefusedError
        If the latitude or longitude is outside its bound.
    """
    expect_message(msg, dialect().MAVLINK_MSG_ID_HIL_GPS)
    lat_e7, lon_e7 = checked("HIL_GPS.lat", msg.lat), checked("HIL_GPS.lon", msg.lon)
    return GeoOrigin(lat_deg=lat_e7 * 1e-7, lon_deg=lon_e7 * 1e-7)


def decode_hil_gps(msg: MavlinkMessage, home: GeoOrigin | None) -> GpsSample | None:
    """The fix of one ``HIL_GPS`` in the local NED frame about ``home``.

    Parameters
    ----------
    msg : MAVLink_hil_gps_message
        lat/lon 1e-7 deg, alt mm MSL, vn/ve/vd cm/s; ``time_usec`` = when the fix was valid.
    home : GeoOrigin or None
        Origin of the local frame; ``None`` puts it at this fix (north = east = 0), for the
        first fix before a home is known (see :func:`home_from_hil_gps`).

    Returns
    -------
    GpsSample or None
        Position m NED (down = -altitude MSL) and velocity m/s NED, stamped with the fix time;
        ``None`` without a 3D fix (``fix_type`` < 3).

    Raises
    ------
    FieldRefusedError
        If a field of a 3D fix is outside its bound.
    """
    expect_message(msg, dialect().MAVLINK_MSG_ID_HIL_GPS)
    if msg.fix_type < GPS_FIX_3D:
        return None
    lat, lon, alt = (int(msg.lat), int(msg.lon), int(msg.alt))
    for name, value in (("lat", lat), ("lon", lon), ("alt", alt)):
        checked(f"HIL_GPS.{name}", value)
    return GpsSample(
        time_us=int(msg.time_usec),
        position_ned_m=geo_position(lat, lon, alt, home),
        velocity_ned_m_s=_fields(msg, "HIL_GPS", ("vn", "ve", "vd")) * 0.01,
    )


def assemble_frame(
    hil_sensor: MavlinkMessage,
    *,
    aoa_ssa: MavlinkMessage | None = None,
    hil_gps: MavlinkMessage | None = None,
    home: GeoOrigin | None = None,
) -> SensorFrame:
    """The sensor frame carried by one ``HIL_SENSOR`` and the messages sent with it.

    The plant sends ``AOA_SSA`` and ``HIL_GPS`` (when those sensors sampled) before the
    ``HIL_SENSOR`` of the same frame, so a receiver keeps the latest of each and assembles
    the frame when ``HIL_SENSOR`` arrives.

    Parameters
    ----------
    hil_sensor : MAVLink_hil_sensor_message
        The frame's ``HIL_SENSOR``; its ``time_usec`` is the frame time.
    aoa_ssa : MAVLink_aoa_ssa_message, optional
        The vanes of this frame.
    hil_gps : MAVLink_hil_gps_message, optional
        A fix that arrived with this frame (its own, older, ``time_usec`` is kept).
    home : GeoOrigin, optional
        Home for the fix, see :func:`decode_hil_gps`.

    Returns
    -------
    SensorFrame
        ``time_us`` = ``hil_sensor.time_usec``; absent sensors are ``None``.

    Raises
    ------
    FieldRefusedError
        If a field is outside its bound, or the vanes' or the fix's time is after the
        frame's or more than ``MAX_SAMPLE_AGE_US`` before it.
    """
    return complete_frame(
        decode_hil_sensor(hil_sensor), aoa_ssa=aoa_ssa, hil_gps=hil_gps, home=home
    )


def complete_frame(
    samples: tuple[ImuSample, MagSample | None, BaroSample | None, PitotSample | None],
    *,
    aoa_ssa: MavlinkMessage | None = None,
    hil_gps: MavlinkMessage | None = None,
    home: GeoOrigin | None = None,
) -> SensorFrame:
    """:func:`assemble_frame` of a ``HIL_SENSOR`` already decoded.

    Parameters
    ----------
    samples : tuple
        (imu, mag, baro, pitot) of :func:`decode_hil_sensor`.
    aoa_ssa : MAVLink_aoa_ssa_message, optional
        The vanes of this frame.
    hil_gps : MAVLink_hil_gps_message, optional
        A fix that arrived with this frame.
    home : GeoOrigin, optional
        Home for the fix, see :func:`decode_hil_gps`.

    Returns
    -------
    SensorFrame
        As :func:`assemble_frame`.

    Raises
    ------
    FieldRefusedError
        As :func:`assemble_frame`, for the vanes and the fix.
    """
    imu, mag, baro, pitot = samples
    vanes = None if aoa_ssa is None else decode_aoa_ssa(aoa_ssa)
    if vanes is not None:
        checked_sample_time("AOA_SSA.time_usec", vanes.time_us, imu.time_us)
    gps = None if hil_gps is None else decode_hil_gps(hil_gps, home)
    if gps is not None:
        checked_sample_time("HIL_GPS.time_usec", gps.time_us, imu.time_us)
    return SensorFrame(
        time_us=imu.time_us, imu=imu, mag=mag, baro=baro, pitot=pitot, vanes=vanes, gps=gps
    )


def decode_truth(msg: MavlinkMessage, home: GeoOrigin | None) -> TruthSample:
    """The simulator's ground truth from ``HIL_STATE_QUATERNION``.

    Parameters
    ----------
    msg : MAVLink_hil_state_quaternion_message
        Quaternion w, x, y, z; rates rad/s; lat/lon 1e-7 deg; alt mm MSL; vx, vy, vz north,
        east, down cm/s; airspeeds cm/s; accelerations mG.
    home : GeoOrigin or None
        Origin of the local frame; ``None`` puts it at this position (north = east = 0).

    Returns
    -------
    TruthSample
        The state in SI units, NED/FRD.
    """
    expect_message(msg, dialect().MAVLINK_MSG_ID_HIL_STATE_QUATERNION)
    mg = STANDARD_GRAVITY_M_S2 * 1e-3
    return TruthSample(
        time_us=int(msg.time_usec),
        quaternion_bn=as_vector(msg.attitude_quaternion),
        omega_b_rad_s=as_vector((msg.rollspeed, msg.pitchspeed, msg.yawspeed)),
        position_ned_m=geo_position(msg.lat, msg.lon, msg.alt, home),
        velocity_ned_m_s=as_vector((msg.vx, msg.vy, msg.vz)) * 0.01,
        indicated_airspeed_m_s=msg.ind_airspeed * 0.01,
        true_airspeed_m_s=msg.true_airspeed * 0.01,
        specific_force_b_m_s2=as_vector((msg.xacc, msg.yacc, msg.zacc)) * mg,
    )


def decode_actuator_positions(
    msg: MavlinkMessage,
    limits_rad: Sequence[float] | FloatArray,
) -> tuple[FloatArray, float]:
    """The measured surfaces and throttle from the plant's ``ACTUATOR_OUTPUT_STATUS``.

    Parameters
    ----------
    msg : MAVLink_actuator_output_status_message
        ``actuator[0..2]`` = elevator, aileron, rudder deflection / limit, ``actuator[3]`` =
        throttle 0..1 when its ``active`` bit is set; ``time_usec`` = the plant's frame time.
    limits_rad : sequence of float
        (3,) elevator, aileron, rudder position limits, rad, > 0 (the plant's).

    Returns
    -------
    tuple of (FloatArray, float)
        ((3,) elevator, aileron, rudder, rad; throttle 0..1, NaN if the plant sent none).

    Raises
    ------
    FieldRefusedError
        If a surface is beyond 1.5 times its limit or the throttle outside 0..1.
    """
    expect_message(msg, dialect().MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS)
    throttle = (
        checked("ACTUATOR_OUTPUT_STATUS.throttle", msg.actuator[THROTTLE_CHANNEL])
        if int(msg.active) & (1 << THROTTLE_CHANNEL)
        else math.nan
    )
    surfaces = as_vector(
        [
            checked(f"ACTUATOR_OUTPUT_STATUS.{name}", value)
            for name, value in zip(_SURFACE_NAMES, msg.actuator[:N_SURFACES], strict=True)
        ]
    )
    return surfaces * surface_limits(limits_rad), throttle


def encode_surface_command(
    cmd: SurfaceCommand,
    limits_rad: Sequence[float] | FloatArray,
) -> MavlinkMessage:
    """The flight computer's output as ``HIL_ACTUATOR_CONTROLS``.

    Parameters
    ----------
    cmd : SurfaceCommand
        Surfaces rad, throttle 0..1, and the ``time_us`` of the frame it answers.
    limits_rad : sequence of float
        (3,) elevator, aileron, rudder position limits, rad, > 0 (the plant's).

    Returns
    -------
    MAVLink_hil_actuator_controls_message
        ``time_usec`` = ``cmd.time_us``; ``controls[0..2]`` = surface / limit (not clipped;
        beyond float32's range saturated, see
        :func:`~autopilot.mavlink.codec.telemetry.wire_float`), ``controls[3]`` = throttle,
        the other 12 zero; ``mode`` = HIL enabled, armed;
        ``flags`` 0.
    """
    mav = dialect()
    surfaces = as_vector((cmd.elevator_rad, cmd.aileron_rad, cmd.rudder_rad)) / surface_limits(
        limits_rad
    )
    controls = [wire_float(v) for v in surfaces] + [wire_float(cmd.throttle_frac)]
    return mav.MAVLink_hil_actuator_controls_message(
        time_usec=wire_time_us(cmd.time_us),
        controls=controls + [0.0] * (N_CONTROLS - len(controls)),
        mode=mav.MAV_MODE_FLAG_HIL_ENABLED | mav.MAV_MODE_FLAG_SAFETY_ARMED,
        flags=0,
    )


def encode_timesync_request(sent_ns: int) -> MavlinkMessage:
    """``TIMESYNC`` asking the plant for its clock (``tc1`` 0, ``ts1`` our send time).

    Parameters
    ----------
    sent_ns : int
        Our clock at sending, ns (any origin; the reply echoes it).

    Returns
    -------
    MavlinkMessage
        The request.
    """
    return dialect().MAVLink_timesync_message(tc1=0, ts1=int(sent_ns))


def decode_timesync_reply(msg: MavlinkMessage) -> tuple[int, int] | None:
    """The plant's answer to a ``TIMESYNC`` request: (its clock, our echoed send time), ns.

    Parameters
    ----------
    msg : MavlinkMessage
        A ``TIMESYNC`` message.

    Returns
    -------
    tuple of int or None
        ``(tc1, ts1)`` of a reply; None for a request (``tc1`` 0).
    """
    if int(msg.tc1) == 0:
        return None
    return int(msg.tc1), int(msg.ts1)
