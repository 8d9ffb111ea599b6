"""Telemetry of the flight computer to the ground station: attitude, HUD, controller status.

Also the heartbeat and system status, and packing a message for a telemetry log.

The encoders are total: no value makes them raise, so no estimate or controller signal,
however wild, can crash the process that sends or logs it. A float field (float32 on the
wire) carries NaN and infinities as they are and saturates a finite value beyond float32's
range at +-:data:`FLOAT32_MAX` (:func:`wire_float`); integer fields saturate at their
type's limits (NaN gives 0).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from autopilot.mavlink.codec.wire import (
    MavlinkMessage,
    as_vector,
    dialect,
)
from autopilot.messages import FloatArray, StateEstimate
from simlink.wire import (
    SEA_LEVEL_DENSITY_KG_M3,
    clip_int,
    expect_message,
)

FLOAT32_MAX = 3.4028234663852886e38  #: largest finite float32
UINT64_MAX = 2**64 - 1  #: largest ``time_usec``


def wire_float(value: float) -> float:
    """A value a float32 field can carry: itself, or saturated at +-:data:`FLOAT32_MAX`.

    Parameters
    ----------
    value : float
        Any number.

    Returns
    -------
    float
        ``value`` if NaN, infinite or within float32's range (so every ordinary value
        travels unchanged); else the float32 limit of its sign (``struct`` refuses to pack
        a finite value beyond it).
    """
    v = float(value)
    if math.isfinite(v) and abs(v) > FLOAT32_MAX:
        return math.copysign(FLOAT32_MAX, v)
    return v


def wire_time_us(time_us: int) -> int:
    """A time that a ``uint64`` ``time_usec`` field can carry (saturated to 0..2^64-1).

    Parameters
    ----------
    time_us : int
        Time, us.

    Returns
    -------
    int
        The value to put in the field.
    """
    return min(max(int(time_us), 0), UINT64_MAX)


def int_field(value: float, low: int, high: int) -> int:
    """Nearest integer saturated to [low, high]; NaN gives 0, infinities saturate."""
    if math.isinf(value):
        return high if value > 0 else low
    return clip_int(value, low, high)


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
        Roll, pitch, yaw rad (yaw wrapped to [-pi, pi]; NaN if not finite); body rates
        rad/s.
    """
    omega = estimate.omega_b_rad_s
    psi = float(estimate.psi_rad)
    return dialect().MAVLink_attitude_message(
        time_boot_ms=int(time_boot_ms) % 2**32,
        roll=wire_float(estimate.phi_rad),
        pitch=wire_float(estimate.theta_rad),
        yaw=math.remainder(psi, math.tau) if math.isfinite(psi) else math.nan,
        rollspeed=wire_float(omega[0]),
        pitchspeed=wire_float(omega[1]),
        yawspeed=wire_float(omega[2]),
    )


def climb_rate_m_s(estimate: StateEstimate) -> float:
    """Rate of climb implied by airspeed, flow angles and attitude in still air.

    Parameters
    ----------
    estimate : StateEstimate
        The estimate.

    Returns
    -------
    float
        dh/dt = V (cos a cos b sin th - sin b sin ph cos th - sin a cos b cos ph cos th), m/s;
        NaN if an angle is not finite.

    Notes
    -----
    The h-dot row of the flat-earth navigation equations, dh/dt = U sin th - V sin ph cos th
    - W cos ph cos th, with the body velocity (U, V, W) = V (cos a cos b, sin b, sin a cos b).
    """
    angles = (estimate.alpha_rad, estimate.beta_rad, estimate.phi_rad, estimate.theta_rad)
    if not all(math.isfinite(a) for a in angles):
        return math.nan  # math.cos refuses infinities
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
    return dialect().MAVLink_vfr_hud_message(
        airspeed=wire_float(math.sqrt(max(2.0 * estimate.qbar_pa / SEA_LEVEL_DENSITY_KG_M3, 0.0))),
        groundspeed=wire_float(math.sqrt(max(true_airspeed * true_airspeed - climb * climb, 0.0))),
        heading=int_field(math.degrees(estimate.psi_rad) % 360.0, 0, 359),
        throttle=int_field(100.0 * min(max(throttle_frac, 0.0), 1.0), 0, 100),
        alt=wire_float(estimate.altitude_m),
        climb=wire_float(climb),
    )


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
    return dialect().MAVLink_aoa_ssa_message(
        time_usec=wire_time_us(time_us),
        AOA=wire_float(math.degrees(estimate.alpha_rad)),
        SSA=wire_float(math.degrees(estimate.beta_rad)),
    )


@dataclass(frozen=True, slots=True)
class ControllerStatus:
    """What ``F16_CONTROLLER_STATUS`` carries; the keywords of :func:`encode_controller_status`.

    Arrays are (3,): x1 order (alpha, beta, phi) for the target, y_c, e1 and m1_hat; x2 order
    (p, q, r) for s and m2_hat; surfaces (elevator, aileron, rudder) for u1, u2 and the command.
    """

    time_us: int  #: time_us of the sensor frame the step answered, us
    controller: int  #: F16_CONTROLLER_* value (TSMC 0, BASELINE 1)
    mode: int  #: F16_FLIGHT_MODE_* value (NORMAL 0, HOLD 1, WINGS_LEVEL 2, TRUTH_FEEDBACK 3)
    target_rad: FloatArray  #: target y_d, rad
    y_c_rad: FloatArray  #: command-filter output, rad
    e1_rad: FloatArray  #: outer tracking error, rad
    s: FloatArray  #: sliding surface S, rad/s
    m1_hat: FloatArray  #: outer NDO estimate, rad/s
    m2_hat: FloatArray  #: inner NDO estimate, rad/s^2
    u1_rad: FloatArray  #: equivalent-control part of the command, rad
    u2_rad: FloatArray  #: reaching-law part of the command, rad
    surface_cmd_rad: FloatArray  #: saturated surface command, rad
    rejected_samples: int  #: sensor samples refused since start (sent saturated at 65535)


_STATUS_ARRAYS = (
    ("target", "target_rad"),
    ("y_c", "y_c_rad"),
    ("e1", "e1_rad"),
    ("s", "s"),
    ("m1_hat", "m1_hat"),
    ("m2_hat", "m2_hat"),
    ("u1", "u1_rad"),
    ("u2", "u2_rad"),
    ("surface_cmd", "surface_cmd_rad"),
)


def encode_controller_status(
    *,
    time_us: int,
    controller: int,
    mode: int,
    target_rad: Sequence[float],
    y_c_rad: Sequence[float],
    e1_rad: Sequence[float],
    s: Sequence[float],
    m1_hat: Sequence[float],
    m2_hat: Sequence[float],
    u1_rad: Sequence[float],
    u2_rad: Sequence[float],
    surface_cmd_rad: Sequence[float],
    rejected_samples: int,
) -> MavlinkMessage:
    """The controller's internal signals as the dialect's ``F16_CONTROLLER_STATUS``.

    The keywords are the fields of :class:`ControllerStatus`, so
    ``encode_controller_status(**dataclasses.asdict(status))`` sends one. Arrays are
    3-sequences in the axis orders of :class:`ControllerStatus`.

    Parameters
    ----------
    time_us : int
        ``time_us`` of the sensor frame the step answered, us.
    controller : int
        ``F16_CONTROLLER_*`` value.
    mode : int
        ``F16_FLIGHT_MODE_*`` value.
    target_rad, y_c_rad, e1_rad : sequence of float
        Target y_d, command-filter output y_c and tracking error e1 (alpha, beta, phi), rad.
    s : sequence of float
        Sliding surface S (p, q, r), rad/s.
    m1_hat : sequence of float
        Outer disturbance estimate (alpha, beta, phi rates), rad/s.
    m2_hat : sequence of float
        Inner disturbance estimate (p, q, r accelerations), rad/s^2.
    u1_rad, u2_rad, surface_cmd_rad : sequence of float
        Equivalent-control part, reaching-law part and saturated command (elevator, aileron,
        rudder), rad.
    rejected_samples : int
        Sensor samples refused since start.

    Returns
    -------
    MAVLink_f16_controller_status_message
        Same units (float32, :func:`wire_float`: a value beyond float32's range saturates);
        ``rejected_samples`` saturated to 0..65535.

    Raises
    ------
    ValueError
        If an array does not have 3 values (a programming error; no value raises).
    """
    given = {
        "target_rad": target_rad,
        "y_c_rad": y_c_rad,
        "e1_rad": e1_rad,
        "s": s,
        "m1_hat": m1_hat,
        "m2_hat": m2_hat,
        "u1_rad": u1_rad,
        "u2_rad": u2_rad,
        "surface_cmd_rad": surface_cmd_rad,
    }
    arrays = {wire: [wire_float(v) for v in given[name]] for wire, name in _STATUS_ARRAYS}
    for wire, array in arrays.items():
        if len(array) != 3:
            raise ValueError(f"controller status {wire} needs 3 values, got {len(array)}")
    return dialect().MAVLink_f16_controller_status_message(
        time_usec=wire_time_us(time_us),
        controller=int(controller),
        mode=int(mode),
        rejected_samples=int_field(rejected_samples, 0, 65535),
        **arrays,
    )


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
    expect_message(msg, dialect().MAVLINK_MSG_ID_F16_CONTROLLER_STATUS)
    arrays = {name: as_vector(getattr(msg, wire)) for wire, name in _STATUS_ARRAYS}
    return ControllerStatus(
        time_us=int(msg.time_usec),
        controller=int(msg.controller),
        mode=int(msg.mode),
        rejected_samples=int(msg.rejected_samples),
        **arrays,
    )


def encode_heartbeat(
    *, armed: bool = False, mode: int = 0, critical: bool = False
) -> MavlinkMessage:
    """The flight computer's ``HEARTBEAT``: a fixed-wing generic autopilot in HIL.

    Parameters
    ----------
    armed : bool, optional
        Whether the flight computer is driving the surfaces.
    mode : int, optional
        ``F16_FLIGHT_MODE_*`` value, sent as ``custom_mode``.
    critical : bool, optional
        A failsafe is active.

    Returns
    -------
    MAVLink_heartbeat_message
        ``type`` MAV_TYPE_FIXED_WING, ``autopilot`` MAV_AUTOPILOT_GENERIC; ``base_mode``
        custom mode, stabilise and HIL flags, plus SAFETY_ARMED when armed;
        ``system_status`` CRITICAL, ACTIVE (armed) or STANDBY.
    """
    mav = dialect()
    base_mode = (
        mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | mav.MAV_MODE_FLAG_STABILIZE_ENABLED
        | mav.MAV_MODE_FLAG_HIL_ENABLED
        | (mav.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    )
    status = (
        mav.MAV_STATE_CRITICAL
        if critical
        else mav.MAV_STATE_ACTIVE
        if armed
        else mav.MAV_STATE_STANDBY
    )
    return mav.MAVLink_heartbeat_message(
        type=mav.MAV_TYPE_FIXED_WING,
        autopilot=mav.MAV_AUTOPILOT_GENERIC,
        base_mode=base_mode,
        custom_mode=int(mode),
        system_status=status,
        mavlink_version=3,
    )


def encode_sys_status(
    *,
    sensors_fresh: bool,
    estimate_healthy: bool,
    controller_engaged: bool,
    rejections: int,
    malformed: int,
    load_frac: float = 0.0,
    overruns: int = 0,
) -> MavlinkMessage:
    """``SYS_STATUS`` with the health of sensors, estimator and control loops.

    Parameters
    ----------
    sensors_fresh : bool
        Sensor frames arrive on time (gyro, accel, mag, baro, pitot, GPS healthy).
    estimate_healthy : bool
        The estimator trusts its estimate (AHRS healthy).
    controller_engaged : bool
        The attitude controller is flying (rate control and attitude stabilisation enabled
        and healthy).
    rejections : int
        Sensor samples refused by the estimator (``errors_count1``, saturated at 65535).
    malformed : int
        Frames dropped by the links (``errors_comm``, saturated at 65535).
    load_frac : float
        Share of the control period the control step takes (``load``, in 0.1 %).
    overruns : int
        Control-loop overruns so far (``errors_count2``, saturated at 65535).

    Returns
    -------
    MAVLink_sys_status_message
        Present/enabled/health bitmasks; no battery (voltage UINT16_MAX, current and
        remaining -1).
    """
    mav = dialect()
    sensors = (
        mav.MAV_SYS_STATUS_SENSOR_3D_GYRO
        | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | mav.MAV_SYS_STATUS_SENSOR_3D_MAG
        | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | mav.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
        | mav.MAV_SYS_STATUS_SENSOR_GPS
    )
    control = (
        mav.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
        | mav.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    )
    ahrs = mav.MAV_SYS_STATUS_AHRS
    enabled = sensors | ahrs | (control if controller_engaged else 0)
    health = (
        (sensors if sensors_fresh else 0)
        | (ahrs if estimate_healthy else 0)
        | (control if controller_engaged else 0)
    )
    return mav.MAVLink_sys_status_message(
        onboard_control_sensors_present=sensors | ahrs | control,
        onboard_control_sensors_enabled=enabled,
        onboard_control_sensors_health=health,
        load=int_field(load_frac * 1000.0, 0, 1000),
        voltage_battery=65535,
        current_battery=-1,
        battery_remaining=-1,
        drop_rate_comm=0,
        errors_comm=int_field(malformed, 0, 65535),
        errors_count1=int_field(rejections, 0, 65535),
        errors_count2=int_field(overruns, 0, 65535),
        errors_count3=0,
        errors_count4=0,
    )


def pack_for_log(msg: MavlinkMessage, system_id: int = 1, component_id: int = 1) -> bytes:
    """A message as the MAVLink 2 frame it would be sent as (for a telemetry log).

    Parameters
    ----------
    msg : MAVLink_message
        Any message of the dialect.
    system_id, component_id : int, optional
        Source identity written into the frame (the flight computer's by default).

    Returns
    -------
    bytes
        The frame (sequence number 0, unsigned).
    """
    return bytes(msg.pack(_log_packer(system_id, component_id)))


@functools.cache
def _log_packer(system_id: int, component_id: int) -> Any:
    """One unsigned packer per identity: packing never changes its ``seq`` (0) or state."""
    return dialect().MAVLink(None, srcSystem=system_id, srcComponent=component_id)


LINK_TIMING_NAMES = ("FRAME_AGE", "LINK_LAT")  #: NAMED_VALUE_FLOAT names of link timing


def encode_link_timing(
    time_boot_ms: int, frame_age_s: float, latency_s: float | None
) -> list[MavlinkMessage]:
    """Real time: the plant link's timing as ``NAMED_VALUE_FLOAT`` (``value`` in s).

    Parameters
    ----------
    time_boot_ms : int
        Milliseconds since the flight computer started.
    frame_age_s : float
        ``FRAME_AGE``: recent median age of the sensor frames against the plant's clock, s.
    latency_s : float or None
        ``LINK_LAT``: one-way latency to the plant (half the TIMESYNC round trip), s;
        None (not measured yet) sends NaN.

    Returns
    -------
    list of MavlinkMessage
        Two ``NAMED_VALUE_FLOAT`` messages.
    """
    lat = math.nan if latency_s is None else latency_s
    d = dialect()
    return [
        d.MAVLink_named_value_float_message(
            time_boot_ms=int(time_boot_ms) & 0xFFFFFFFF, name=name.encode(), value=float(value)
        )
        for name, value in zip(LINK_TIMING_NAMES, (frame_age_s, lat), strict=True)
    ]
