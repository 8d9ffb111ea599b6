"""What stock ground stations and SDKs ask of a vehicle: position, home, state, version.

QGroundControl's map and instruments and MAVSDK's telemetry read these standard messages
(``GLOBAL_POSITION_INT``, ``HOME_POSITION``, ``EXTENDED_SYS_STATE``, ``ATTITUDE_QUATERNION``,
``AUTOPILOT_VERSION``). The flight computer estimates attitude and air data, not position:
the position is the newest GPS fix it accepted (latitude, longitude, altitude MSL,
velocity NED), the home the first one (its latitude and longitude; its altitude the fix's
altitude when the home was first reported). Encoders are total, as in
:mod:`autopilot.mavlink.codec.telemetry`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.estimation.quaternion import quat_from_euler
from autopilot.mavlink.codec.telemetry import int_field, wire_float
from autopilot.mavlink.codec.wire import MavlinkMessage, dialect
from autopilot.messages import StateEstimate

INT32 = 2**31 - 1
INT16 = 2**15 - 1
#: honest capability bits: float parameters, COMMAND_INT, MAVLink 2 (common.xml
#: MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | _COMMAND_INT | _MAVLINK2)
CAPABILITIES = 2 | 8 | 8192
FLIGHT_SW_VERSION = (0 << 24) | (1 << 16) | (0 << 8) | 255  #: 0.1.0, FIRMWARE_VERSION_TYPE_OFFICIAL


@dataclass(frozen=True, slots=True)
class GpsFix:
    """A fix as the plant link carried it (``HIL_GPS`` units)."""

    time_us: int  #: its time, us
    lat_e7: int  #: latitude, 1e-7 deg
    lon_e7: int  #: longitude, 1e-7 deg
    alt_mm: int  #: altitude MSL, mm
    velocity_cm_s: tuple[float, float, float]  #: north, east, down, cm/s


def encode_attitude_quaternion(time_boot_ms: int, estimate: StateEstimate) -> MavlinkMessage:
    """The estimate's attitude as ``ATTITUDE_QUATERNION`` (q1..q4 = w, x, y, z)."""
    w, x, y, z = quat_from_euler(estimate.phi_rad, estimate.theta_rad, estimate.psi_rad)
    p, q, r = (wire_float(v) for v in estimate.omega_b_rad_s)
    return dialect().MAVLink_attitude_quaternion_message(
        time_boot_ms=int_field(time_boot_ms, 0, 2**32 - 1),
        q1=wire_float(w), q2=wire_float(x), q3=wire_float(y), q4=wire_float(z),
        rollspeed=p, pitchspeed=q, yawspeed=r,
    )  # fmt: skip


def encode_global_position_int(
    time_boot_ms: int, fix: GpsFix, home_alt_mm: int, estimate: StateEstimate
) -> MavlinkMessage:
    """The newest fix as ``GLOBAL_POSITION_INT``; heading from the estimate (cdeg 0..35999)."""
    vn, ve, vd = fix.velocity_cm_s
    return dialect().MAVLink_global_position_int_message(
        time_boot_ms=int_field(time_boot_ms, 0, 2**32 - 1),
        lat=int_field(fix.lat_e7, -INT32, INT32),
        lon=int_field(fix.lon_e7, -INT32, INT32),
        alt=int_field(fix.alt_mm, -INT32, INT32),
        relative_alt=int_field(fix.alt_mm - home_alt_mm, -INT32, INT32),
        vx=int_field(vn, -INT16, INT16),
        vy=int_field(ve, -INT16, INT16),
        vz=int_field(vd, -INT16, INT16),
        hdg=int_field(100.0 * (math.degrees(estimate.psi_rad) % 360.0), 0, 35999),
    )


def encode_home_position(lat_deg: float, lon_deg: float, alt_mm: int) -> MavlinkMessage:
    """``HOME_POSITION`` at the first fix (local position 0, identity orientation)."""
    return dialect().MAVLink_home_position_message(
        latitude=int_field(lat_deg * 1e7, -INT32, INT32),
        longitude=int_field(lon_deg * 1e7, -INT32, INT32),
        altitude=int_field(alt_mm, -INT32, INT32),
        x=0.0, y=0.0, z=0.0, q=(1.0, 0.0, 0.0, 0.0),
        approach_x=0.0, approach_y=0.0, approach_z=0.0,
    )  # fmt: skip


def encode_extended_sys_state() -> MavlinkMessage:
    """``EXTENDED_SYS_STATE``: not a VTOL, in the air (the simulated flight starts airborne)."""
    d = dialect()
    return d.MAVLink_extended_sys_state_message(
        vtol_state=d.MAV_VTOL_STATE_UNDEFINED, landed_state=d.MAV_LANDED_STATE_IN_AIR
    )


def encode_autopilot_version(system_id: int) -> MavlinkMessage:
    """``AUTOPILOT_VERSION`` with :data:`CAPABILITIES` and the project's version 0.1.0."""
    return dialect().MAVLink_autopilot_version_message(
        capabilities=CAPABILITIES,
        flight_sw_version=FLIGHT_SW_VERSION,
        middleware_sw_version=0,
        os_sw_version=0,
        board_version=0,
        flight_custom_version=[0] * 8,
        middleware_custom_version=[0] * 8,
        os_custom_version=[0] * 8,
        vendor_id=0,
        product_id=0,
        uid=system_id,
    )
