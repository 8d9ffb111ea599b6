"""The flight computer's MAVLink codec: sensors and targets in; surfaces and telemetry out.

The one place in the autopilot where MAVLink field names, scaled integers (``lat`` in
1e-7 deg, ``alt`` in mm, speeds in cm/s, accelerations in mG) and wire units (hPa, degC,
deg, %) appear. Every function is pure: no sockets, no clock, no state. Messages are built
with the vehicle's dialect (:func:`autopilot.mavlink.dialect.load_dialect`); decoders read
fields by name, so messages parsed by the stock ``ardupilotmega`` module work as well.

Frames: the HIL messages are body FRD and earth NED already, no axis flips. GPS positions come
in as latitude/longitude and leave as NED metres about a home :class:`GeoOrigin` by a
flat-earth projection with the WGS-84 radii at home's latitude; down = -altitude MSL.

Surfaces travel normalised by their position limits (elevator, aileron, rudder), so both
sides must be given the same limits: the plant's 25, 21.5 and 30 deg.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from autopilot.mavlink.dialect import load_dialect
from autopilot.messages import (
    AttitudeTarget,
    BaroSample,
    FloatArray,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    StateEstimate,
    SurfaceCommand,
    VaneSample,
)

WGS84_A_M = 6378137.0  #: WGS-84 semi-major axis, m
WGS84_E2 = 6.69437999014e-3  #: WGS-84 first eccentricity squared
STANDARD_GRAVITY_M_S2 = 9.80665  #: 1 g, m/s^2 (the "G" of mG)
SEA_LEVEL_DENSITY_KG_M3 = 1.225  #: ISA sea-level density, for equivalent airspeed
CELSIUS_ZERO_K = 273.15  #: 0 degC, K
PA_PER_HPA = 100.0
N_SURFACES = 3  #: elevator, aileron, rudder
N_CONTROLS = 16  #: length of HIL_ACTUATOR_CONTROLS.controls
THROTTLE_CHANNEL = 3  #: controls[3] = throttle, 0..1
GPS_FIX_3D = 3

#: MAVLink message and field types are the dialect module's; annotated loosely here.
MavlinkMessage = Any


def _mav() -> ModuleType:
    return load_dialect()


@dataclass(frozen=True, slots=True)
class GeoOrigin:
    """Geodetic position of the autopilot's home (the origin of its local NED frame)."""

    lat_deg: float  #: latitude, deg, (-90, 90)
    lon_deg: float  #: longitude, deg, [-180, 180]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 < self.lat_deg < 90.0):
            raise ValueError(f"home latitude {self.lat_deg} deg must be in (-90, 90)")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"home longitude {self.lon_deg} deg must be in [-180, 180]")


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


@dataclass(frozen=True, slots=True)
class ControllerStatus:
    """What ``F16_CONTROLLER_STATUS`` carries. Arrays are (3,), axis orders as noted."""

    time_us: int  #: time_us of the sensor frame the step answered, us
    controller: int  #: F16_CONTROLLER_* value (TSMC 0, BASELINE 1)
    mode: int  #: F16_FLIGHT_MODE_* value (NORMAL 0, HOLD 1, WINGS_LEVEL 2, TRUTH_FEEDBACK 3)
    target_rad: FloatArray  #: target y_d (alpha, beta, phi), rad
    y_c_rad: FloatArray  #: command-filter output (alpha, beta, phi), rad
    e1_rad: FloatArray  #: outer tracking error (alpha, beta, phi), rad
    s_rad_s: FloatArray  #: sliding surface S (p, q, r), rad/s
    m1_hat_rad_s: FloatArray  #: outer NDO estimate (alpha, beta, phi rates), rad/s
    m2_hat_rad_s2: FloatArray  #: inner NDO estimate (p, q, r accelerations), rad/s^2
    u1_rad: FloatArray  #: equivalent-control part (elevator, aileron, rudder), rad
    u2_rad: FloatArray  #: reaching-law part (elevator, aileron, rudder), rad
    surface_cmd_rad: FloatArray  #: saturated command (elevator, aileron, rudder), rad
    rejected_samples: int  #: sensor samples refused since start (sent modulo 65536)


# ---------------------------------------------------------------- helpers
def earth_radii_m(lat_deg: float) -> tuple[float, float]:
    """WGS-84 radii of curvature at a latitude.

    Parameters
    ----------
    lat_deg : float
        Geodetic latitude, deg.

    Returns
    -------
    tuple of float
        (meridian radius M, prime-vertical radius N), m; 1 rad of latitude is M metres
        north, 1 rad of longitude is N cos(lat) metres east.
    """
    s = math.sin(math.radians(lat_deg))
    w = 1.0 - WGS84_E2 * s * s
    return WGS84_A_M * (1.0 - WGS84_E2) / w**1.5, WGS84_A_M / math.sqrt(w)


def lat_lon_to_ned_m(lat_deg: float, lon_deg: float, home: GeoOrigin) -> tuple[float, float]:
    """Flat-earth north and east offsets of a position from ``home``.

    Parameters
    ----------
    lat_deg, lon_deg : float
        Position, deg.
    home : GeoOrigin
        Origin of the local frame.

    Returns
    -------
    tuple of float
        (north, east), m; the longitude difference is wrapped to [-180, 180) deg first.
    """
    meridian_m, prime_vertical_m = earth_radii_m(home.lat_deg)
    dlon_deg = (lon_deg - home.lon_deg + 180.0) % 360.0 - 180.0
    return (math.radians(lat_deg - home.lat_deg) * meridian_m,
            math.radians(dlon_deg) * prime_vertical_m * math.cos(math.radians(home.lat_deg)))


def _clip_int(value: float, low: int, high: int) -> int:
    """Nearest integer, saturated to [low, high]; NaN gives 0."""
    if math.isnan(value):
        return 0
    return int(min(max(round(value), low), high))


def _vec(values: Sequence[float]) -> FloatArray:
    return np.array([float(v) for v in values], dtype=np.float64)


def _limits(limits_rad: Sequence[float] | FloatArray) -> FloatArray:
    limits = _vec(limits_rad)
    if limits.shape != (N_SURFACES,) or not np.all(limits > 0.0):
        raise ValueError(f"need 3 positive surface limits (elevator, aileron, rudder), got "
                         f"{tuple(limits_rad)}")
    return limits


def _expect(msg: MavlinkMessage, msg_id: int) -> None:
    if msg.get_msgId() != msg_id:
        raise TypeError(f"expected MAVLink message id {msg_id}, got {msg.get_type()}")


def _geo_position(lat_e7: int, lon_e7: int, alt_mm: int, home: GeoOrigin | None) -> FloatArray:
    lat_deg, lon_deg = lat_e7 * 1e-7, lon_e7 * 1e-7
    if home is None:
        north_m = east_m = 0.0
    else:
        north_m, east_m = lat_lon_to_ned_m(lat_deg, lon_deg, home)
    return np.array([north_m, east_m, -alt_mm * 1e-3])


# ---------------------------------------------------------------- plant -> autopilot
def decode_hil_sensor(msg: MavlinkMessage) -> tuple[
        ImuSample, MagSample | None, BaroSample | None, PitotSample | None]:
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
    """
    mav = _mav()
    _expect(msg, mav.MAVLINK_MSG_ID_HIL_SENSOR)
    time_us = int(msg.time_usec)
    bits = int(msg.fields_updated)
    imu = ImuSample(time_us=time_us, specific_force_b_m_s2=_vec((msg.xacc, msg.yacc, msg.zacc)),
                    omega_b_rad_s=_vec((msg.xgyro, msg.ygyro, msg.zgyro)))
    mag_bits = (mav.HIL_SENSOR_UPDATED_XMAG | mav.HIL_SENSOR_UPDATED_YMAG
                | mav.HIL_SENSOR_UPDATED_ZMAG)
    mag = None
    if bits & mag_bits == mag_bits:
        mag = MagSample(time_us=time_us, field_b_gauss=_vec((msg.xmag, msg.ymag, msg.zmag)))
    baro = None
    if bits & mav.HIL_SENSOR_UPDATED_ABS_PRESSURE:
        temperature_k = (float(msg.temperature) + CELSIUS_ZERO_K
                         if bits & mav.HIL_SENSOR_UPDATED_TEMPERATURE else math.nan)
        baro = BaroSample(time_us=time_us,
                          static_pressure_pa=float(msg.abs_pressure) * PA_PER_HPA,
                          temperature_k=temperature_k)
    pitot = None
    if bits & mav.HIL_SENSOR_UPDATED_DIFF_PRESSURE:
        pitot = PitotSample(time_us=time_us,
                            differential_pressure_pa=float(msg.diff_pressure) * PA_PER_HPA)
    return imu, mag, baro, pitot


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
    """
    _expect(msg, _mav().MAVLINK_MSG_ID_AOA_SSA)
    return VaneSample(time_us=int(msg.time_usec) if time_us is None else int(time_us),
                      alpha_rad=math.radians(msg.AOA), beta_rad=math.radians(msg.SSA))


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
    """
    _expect(msg, _mav().MAVLINK_MSG_ID_HIL_GPS)
    return GeoOrigin(lat_deg=msg.lat * 1e-7, lon_deg=msg.lon * 1e-7)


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
    """
    _expect(msg, _mav().MAVLINK_MSG_ID_HIL_GPS)
    if msg.fix_type < GPS_FIX_3D:
        return None
    return GpsSample(time_us=int(msg.time_usec),
                     position_ned_m=_geo_position(msg.lat, msg.lon, msg.alt, home),
                     velocity_ned_m_s=_vec((msg.vn, msg.ve, msg.vd)) * 0.01)


def assemble_frame(hil_sensor: MavlinkMessage, *, aoa_ssa: MavlinkMessage | None = None,
                   hil_gps: MavlinkMessage | None = None,
                   home: GeoOrigin | None = None) -> SensorFrame:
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
    """
    imu, mag, baro, pitot = decode_hil_sensor(hil_sensor)
    return SensorFrame(
        time_us=imu.time_us, imu=imu, mag=mag, baro=baro, pitot=pitot,
        vanes=None if aoa_ssa is None else decode_aoa_ssa(aoa_ssa),
        gps=None if hil_gps is None else decode_hil_gps(hil_gps, home))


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
    _expect(msg, _mav().MAVLINK_MSG_ID_HIL_STATE_QUATERNION)
    mg = STANDARD_GRAVITY_M_S2 * 1e-3
    return TruthSample(
        time_us=int(msg.time_usec), quaternion_bn=_vec(msg.attitude_quaternion),
        omega_b_rad_s=_vec((msg.rollspeed, msg.pitchspeed, msg.yawspeed)),
        position_ned_m=_geo_position(msg.lat, msg.lon, msg.alt, home),
        velocity_ned_m_s=_vec((msg.vx, msg.vy, msg.vz)) * 0.01,
        indicated_airspeed_m_s=msg.ind_airspeed * 0.01,
        true_airspeed_m_s=msg.true_airspeed * 0.01,
        specific_force_b_m_s2=_vec((msg.xacc, msg.yacc, msg.zacc)) * mg)


def decode_actuator_positions(msg: MavlinkMessage, limits_rad: Sequence[float] | FloatArray,
                              ) -> tuple[int, FloatArray]:
    """The measured surface deflections from the plant's ``ACTUATOR_OUTPUT_STATUS``.

    Parameters
    ----------
    msg : MAVLink_actuator_output_status_message
        ``actuator[0..2]`` = elevator, aileron, rudder deflection / limit.
    limits_rad : sequence of float
        (3,) elevator, aileron, rudder position limits, rad, > 0 (the plant's).

    Returns
    -------
    tuple of (int, FloatArray)
        (``time_usec`` of the deflections, us; (3,) elevator, aileron, rudder, rad).
    """
    _expect(msg, _mav().MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS)
    return int(msg.time_usec), _vec(msg.actuator[:N_SURFACES]) * _limits(limits_rad)


# ---------------------------------------------------------------- autopilot -> plant
def encode_surface_command(cmd: SurfaceCommand, limits_rad: Sequence[float] | FloatArray,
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
        ``time_usec`` = ``cmd.time_us``; ``controls[0..2]`` = surface / limit (not clipped),
        ``controls[3]`` = throttle, the other 12 zero; ``mode`` = HIL enabled, armed;
        ``flags`` 0.
    """
    mav = _mav()
    surfaces = _vec((cmd.elevator_rad, cmd.aileron_rad, cmd.rudder_rad)) / _limits(limits_rad)
    controls = [float(v) for v in surfaces] + [float(cmd.throttle_frac)]
    return mav.MAVLink_hil_actuator_controls_message(
        time_usec=int(cmd.time_us), controls=controls + [0.0] * (N_CONTROLS - len(controls)),
        mode=mav.MAV_MODE_FLAG_HIL_ENABLED | mav.MAV_MODE_FLAG_SAFETY_ARMED, flags=0)


# ---------------------------------------------------------------- autopilot -> GCS
def encode_attitude(time_boot_ms: int, estimate: StateEstimate) -> MavlinkMessage:
    """The estimate's attitude as ``ATTITUDE``.

    Parameters
    ----------
    time_boot_ms : int
        Time stamp, ms (simulated time / 1000).
    estimate : StateEstimate
        The estimate.

    Returns
    -------
    MAVLink_attitude_message
        Roll, pitch, yaw rad (yaw wrapped to [-pi, pi]); body rates rad/s.
    """
    omega = estimate.omega_b_rad_s
    return _mav().MAVLink_attitude_message(
        time_boot_ms=int(time_boot_ms) % 2**32, roll=float(estimate.phi_rad),
        pitch=float(estimate.theta_rad), yaw=math.remainder(estimate.psi_rad, math.tau),
        rollspeed=float(omega[0]), pitchspeed=float(omega[1]), yawspeed=float(omega[2]))


def climb_rate_m_s(estimate: StateEstimate) -> float:
    """Rate of climb implied by airspeed, flow angles and attitude in still air.

    Parameters
    ----------
    estimate : StateEstimate
        The estimate.

    Returns
    -------
    float
        dh/dt = V (cos a cos b sin th - sin b sin ph cos th - sin a cos b cos ph cos th), m/s.

    Notes
    -----
    The h-dot row of the flat-earth navigation equations, dh/dt = U sin th - V sin ph cos th
    - W cos ph cos th, with the body velocity (U, V, W) = V (cos a cos b, sin b, sin a cos b).
    """
    ca, sa = math.cos(estimate.alpha_rad), math.sin(estimate.alpha_rad)
    cb, sb = math.cos(estimate.beta_rad), math.sin(estimate.beta_rad)
    cph, sph = math.cos(estimate.phi_rad), math.sin(estimate.phi_rad)
    cth, sth = math.cos(estimate.theta_rad), math.sin(estimate.theta_rad)
    return estimate.airspeed_m_s * (ca * cb * sth - sb * sph * cth - sa * cb * cph * cth)


def encode_vfr_hud(estimate: StateEstimate, throttle_frac: float) -> MavlinkMessage:
    """The HUD numbers of ``VFR_HUD``.

    Parameters
    ----------
    estimate : StateEstimate
        The estimate.
    throttle_frac : float
        Throttle command, 0..1.

    Returns
    -------
    MAVLink_vfr_hud_message
        ``airspeed`` = equivalent airspeed sqrt(2 qbar / rho0) m/s (the message asks for
        indicated/calibrated airspeed); ``groundspeed`` = horizontal speed and ``climb`` =
        :func:`climb_rate_m_s`, both from the true airspeed in still air, m/s; ``heading``
        deg 0..359; ``throttle`` % 0..100; ``alt`` m MSL.
    """
    climb = climb_rate_m_s(estimate)
    true_airspeed = estimate.airspeed_m_s
    return _mav().MAVLink_vfr_hud_message(
        airspeed=math.sqrt(max(2.0 * estimate.qbar_pa / SEA_LEVEL_DENSITY_KG_M3, 0.0)),
        groundspeed=math.sqrt(max(true_airspeed * true_airspeed - climb * climb, 0.0)),
        heading=_clip_int(math.degrees(estimate.psi_rad) % 360.0, 0, 359),
        throttle=_clip_int(100.0 * min(max(throttle_frac, 0.0), 1.0), 0, 100),
        alt=float(estimate.altitude_m), climb=climb)


def encode_aoa_ssa(time_us: int, estimate: StateEstimate) -> MavlinkMessage:
    """The estimated angle of attack and sideslip as ``AOA_SSA``.

    Parameters
    ----------
    time_us : int
        Time stamp, us.
    estimate : StateEstimate
        The estimate.

    Returns
    -------
    MAVLink_aoa_ssa_message
        AOA and SSA, deg.
    """
    return _mav().MAVLink_aoa_ssa_message(time_usec=int(time_us),
                                          AOA=math.degrees(estimate.alpha_rad),
                                          SSA=math.degrees(estimate.beta_rad))


_STATUS_ARRAYS = (("target", "target_rad"), ("y_c", "y_c_rad"), ("e1", "e1_rad"),
                  ("s", "s_rad_s"), ("m1_hat", "m1_hat_rad_s"), ("m2_hat", "m2_hat_rad_s2"),
                  ("u1", "u1_rad"), ("u2", "u2_rad"), ("surface_cmd", "surface_cmd_rad"))


def encode_controller_status(status: ControllerStatus) -> MavlinkMessage:
    """The controller's internal signals as the dialect's ``F16_CONTROLLER_STATUS``.

    Parameters
    ----------
    status : ControllerStatus
        The signals, SI units and rad.

    Returns
    -------
    MAVLink_f16_controller_status_message
        Same units as ``status`` (float32); ``rejected_samples`` modulo 65536.
    """
    arrays = {wire: [float(v) for v in getattr(status, name)] for wire, name in _STATUS_ARRAYS}
    for wire, values in arrays.items():
        if len(values) != 3:
            raise ValueError(f"controller status {wire} needs 3 values, got {len(values)}")
    return _mav().MAVLink_f16_controller_status_message(
        time_usec=int(status.time_us), controller=int(status.controller),
        mode=int(status.mode), rejected_samples=int(status.rejected_samples) % 65536, **arrays)


def decode_controller_status(msg: MavlinkMessage) -> ControllerStatus:
    """The inverse of :func:`encode_controller_status`.

    Parameters
    ----------
    msg : MAVLink_f16_controller_status_message
        The message.

    Returns
    -------
    ControllerStatus
        The signals (float32 precision).
    """
    _expect(msg, _mav().MAVLINK_MSG_ID_F16_CONTROLLER_STATUS)
    arrays = {name: _vec(getattr(msg, wire)) for wire, name in _STATUS_ARRAYS}
    return ControllerStatus(time_us=int(msg.time_usec), controller=int(msg.controller),
                            mode=int(msg.mode), rejected_samples=int(msg.rejected_samples),
                            **arrays)


# ---------------------------------------------------------------- GCS -> autopilot
def decode_attitude_target(msg: MavlinkMessage) -> AttitudeTarget | None:
    """The attitude target of a ``COMMAND_LONG``, if it carries one.

    Parameters
    ----------
    msg : MAVLink_message
        Any message.

    Returns
    -------
    AttitudeTarget or None
        For ``COMMAND_LONG`` with command ``MAV_CMD_F16_ATTITUDE_TARGET`` or
        ``MAV_CMD_USER_1``: params 1-3 (alpha, beta, phi, deg) in rad, unchecked (NaN stays
        NaN; the envelope check is the flight computer's). ``None`` for anything else.
    """
    mav = _mav()
    if msg.get_msgId() != mav.MAVLINK_MSG_ID_COMMAND_LONG or msg.command not in (
            mav.MAV_CMD_F16_ATTITUDE_TARGET, mav.MAV_CMD_USER_1):
        return None
    return AttitudeTarget(alpha_rad=math.radians(msg.param1), beta_rad=math.radians(msg.param2),
                          phi_rad=math.radians(msg.param3))


def encode_attitude_target(target: AttitudeTarget, target_system: int, target_component: int,
                           *, stock_command: bool = False) -> MavlinkMessage:
    """An attitude target as the ``COMMAND_LONG`` a ground station sends.

    Parameters
    ----------
    target : AttitudeTarget
        The target, rad.
    target_system, target_component : int
        The vehicle's MAVLink identity.
    stock_command : bool, optional
        Send as ``MAV_CMD_USER_1`` (what stock ground stations can send) instead of
        ``MAV_CMD_F16_ATTITUDE_TARGET``.

    Returns
    -------
    MAVLink_command_long_message
        Params 1-3 = alpha, beta, phi in deg; params 4-7 zero; confirmation 0.
    """
    mav = _mav()
    command = mav.MAV_CMD_USER_1 if stock_command else mav.MAV_CMD_F16_ATTITUDE_TARGET
    return mav.MAVLink_command_long_message(
        target_system=int(target_system), target_component=int(target_component),
        command=command, confirmation=0, param1=math.degrees(target.alpha_rad),
        param2=math.degrees(target.beta_rad), param3=math.degrees(target.phi_rad),
        param4=0.0, param5=0.0, param6=0.0, param7=0.0)
