"""The standard messages stock clients read, packed and parsed back by pymavlink."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from autopilot.flight.gcs_messages import StreamCommand
from autopilot.mavlink.codec import decode_gcs_request
from autopilot.mavlink.codec import vehicle_info as vi
from autopilot.messages import StateEstimate


def _estimate(phi=0.3, theta=-0.2, psi=4.0) -> StateEstimate:
    return StateEstimate(
        4_000_000, 0.05, 0.01, phi, theta, psi, np.array([0.1, -0.2, 0.03]), 200.0, 4000.0,
        18000.0, np.zeros(11),
    )  # fmt: skip


def _round_trip(msg):
    mav = stock.MAVLink(None, srcSystem=1, srcComponent=1)
    (back,) = stock.MAVLink(None).parse_buffer(bytes(msg.pack(mav)))
    return back


def test_the_attitude_quaternion_is_the_rotation_of_the_euler_angles():
    # GIVEN roll 0.3, pitch -0.2, yaw 4.0 rad THEN q rotates like R = Rz(psi) Ry(theta) Rx(phi)
    est = _estimate()
    back = _round_trip(vi.encode_attitude_quaternion(4000, est))
    w, x, y, z = back.q1, back.q2, back.q3, back.q4
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    c, s = np.cos, np.sin
    rx = np.array([[1, 0, 0], [0, c(0.3), -s(0.3)], [0, s(0.3), c(0.3)]])
    ry = np.array([[c(-0.2), 0, s(-0.2)], [0, 1, 0], [-s(-0.2), 0, c(-0.2)]])
    rz = np.array([[c(4.0), -s(4.0), 0], [s(4.0), c(4.0), 0], [0, 0, 1]])
    np.testing.assert_allclose(r, rz @ ry @ rx, atol=1e-6)
    assert back.rollspeed == pytest.approx(0.1) and back.yawspeed == pytest.approx(0.03)


def test_global_position_int_is_the_fix_with_the_estimates_heading():
    fix = vi.GpsFix(4_000_000, 473_977_420, 85_455_940, 4_012_345, (20000.0, -150.0, 310.0))
    back = _round_trip(vi.encode_global_position_int(4000, fix, 4_000_000, _estimate()))
    assert (back.lat, back.lon, back.alt) == (473_977_420, 85_455_940, 4_012_345)
    assert back.relative_alt == 12_345 and (back.vx, back.vy, back.vz) == (20000, -150, 310)
    assert back.hdg == round(100 * math.degrees(4.0)) % 36000


def test_a_velocity_beyond_int16_saturates_and_nothing_raises():
    fix = vi.GpsFix(0, 0, 0, 0, (1e9, -1e9, math.nan))
    back = _round_trip(vi.encode_global_position_int(0, fix, 0, _estimate(psi=math.nan)))
    assert (back.vx, back.vy, back.vz, back.hdg) == (32767, -32767, 0, 0)


def test_home_extended_state_and_version_say_what_the_vehicle_is():
    home = _round_trip(vi.encode_home_position(47.397742, 8.545594, 4_000_000))
    assert (home.latitude, home.longitude, home.altitude) == (473_977_420, 85_455_940, 4_000_000)
    state = _round_trip(vi.encode_extended_sys_state())
    assert state.landed_state == stock.MAV_LANDED_STATE_IN_AIR
    assert state.vtol_state == stock.MAV_VTOL_STATE_UNDEFINED
    version = _round_trip(vi.encode_autopilot_version(1))
    caps = (
        stock.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
        | stock.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | stock.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    )
    assert version.capabilities == caps
    assert version.flight_sw_version >> 24 == 0 and (version.flight_sw_version >> 16) & 0xFF == 1


@pytest.mark.parametrize("kind", ["COMMAND_LONG", "COMMAND_INT"])
def test_the_stream_commands_decode_from_long_and_int(kind):
    d = stock
    if kind == "COMMAND_LONG":

        def make(cmd, p1, p2):
            return d.MAVLink_command_long_message(1, 1, cmd, 0, p1, p2, 0, 0, 0, 0, 0)
    else:

        def make(cmd, p1, p2):
            return d.MAVLink_command_int_message(1, 1, 0, cmd, 0, 0, p1, p2, 0, 0, 0, 0, 0)

    assert decode_gcs_request(make(511, 33.0, 200000.0), 1) == StreamCommand(511, 33.0, 200000.0)
    assert decode_gcs_request(make(512, 148.0, 0.0), 1) == StreamCommand(512, 148.0, None)
    assert decode_gcs_request(make(520, 1.0, 0.0), 1) == StreamCommand(520, 148.0, None)
