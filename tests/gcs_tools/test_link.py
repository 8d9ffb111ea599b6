"""GcsLink: framing, waiting, backlog, heartbeat, decoding and the .tlog it records."""

from __future__ import annotations

import math
import socket
import struct
import time

import pytest

from gcs_tools import link as link_module
from gcs_tools.link import (
    GcsLink,
    LinkTimeout,
    Telemetry,
    decode_ack,
    decode_param_value,
    decode_statustext,
    update_telemetry,
)

WAIT_S = 2.0  # generous: only reached when something is broken


@pytest.fixture(scope="module")
def dialect():
    from autopilot.mavlink.dialect import load_dialect

    return load_dialect()


class FakeVehicle:
    """A bare loopback peer with the vehicle's identity: the test drives both directions."""

    def __init__(self, dialect):
        self.d = dialect
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(WAIT_S)
        self.address = self.sock.getsockname()
        self.tx = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
        self.rx = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
        self.rx.robust_parsing = True
        self.peer = None

    def receive(self, kind):
        """The next message of ``kind`` (waiting on the socket, at most WAIT_S)."""
        while True:
            data, self.peer = self.sock.recvfrom(65535)
            for msg in self.rx.parse_buffer(data) or []:
                if msg.get_type() == kind:
                    return msg, data

    def send(self, *msgs, to=None):
        """Send each message as its own datagram, then all of them are queued at the peer."""
        for msg in msgs:
            self.sock.sendto(msg.pack(self.tx), to or self.peer)

    def controller_status(self, time_us):
        return self.d.MAVLink_f16_controller_status_message(
            time_us,
            0,
            1,
            [math.radians(10.0), 0.0, math.radians(50.0)],
            [math.radians(9.0), 0.0, math.radians(45.0)],
            [math.radians(-1.0), 0.0, 0.0],
            [0.0] * 3,
            [0.0] * 3,
            [0.0] * 3,
            [0.0] * 3,
            [0.0] * 3,
            [math.radians(-5.0), math.radians(2.0), 0.0],
            7,
        )

    def close(self):
        self.sock.close()


@pytest.fixture
def vehicle(dialect):
    v = FakeVehicle(dialect)
    yield v
    v.close()


def test_send_writes_mavlink2_frames_with_the_gcs_identity(vehicle, dialect):
    # GIVEN a link to the vehicle
    with GcsLink(vehicle.address, dialect) as link:
        # WHEN a target command is sent
        link.send(link.target_command(5.0, -1.0, 20.0, effective_s=2.5))
        msg, data = vehicle.receive("COMMAND_LONG")
        local = link.local_address
    # THEN it is a MAVLink 2 frame from 255/190 to 1/1 with the dialect's command
    assert data[0] == 0xFD
    assert (msg.get_srcSystem(), msg.get_srcComponent()) == (255, 190)
    assert (msg.target_system, msg.target_component) == (1, 1)
    assert msg.command == dialect.MAV_CMD_F16_ATTITUDE_TARGET == 52100
    assert (msg.param1, msg.param2, msg.param3, msg.param4) == (5.0, -1.0, 20.0, 2.5)
    assert local[0] == "127.0.0.1" and local[1] > 0


def test_message_builders(vehicle, dialect):
    link = GcsLink(vehicle.address, dialect)
    with link:
        assert link.target_command(1, 2, 3, use_user_1=True).command == dialect.MAV_CMD_USER_1
        arm = link.arm_command()
        assert (arm.command, arm.param1) == (dialect.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        assert link.arm_command(False).param1 == 0.0
        ps = link.param_set("CTL_K1_AOA", 3.5)
        assert (ps.param_value, ps.param_type) == (3.5, dialect.MAV_PARAM_TYPE_REAL32)
        assert link.param_request_read(index=4).param_index == 4
        assert link.param_request_read("NTD_GAMMA").param_index == -1
        with pytest.raises(ValueError, match="longer than 16"):
            link.param_set("A_NAME_FAR_TOO_LONG", 1.0)


def test_wait_for_returns_the_match_and_keeps_the_rest(vehicle, dialect):
    # GIVEN a vehicle that has heard from the link
    seen = []
    with GcsLink(vehicle.address, dialect, on_message=seen.append) as link:
        link.heartbeat()
        vehicle.receive("HEARTBEAT")
        d = dialect
        # WHEN a STATUSTEXT, a PARAM_VALUE and two acks are waiting
        vehicle.send(
            d.MAVLink_statustext_message(4, b"hello"),
            d.MAVLink_param_value_message(b"NTD_GAMMA", 10.0, 9, 1, 0),
            d.MAVLink_command_ack_message(400, d.MAV_RESULT_DENIED),
            d.MAVLink_command_ack_message(52100, d.MAV_RESULT_ACCEPTED),
        )
        ack = link.wait_for("COMMAND_ACK", WAIT_S, lambda m: decode_ack(m).command == 52100)
        # THEN the matching ack comes back, the others are kept for later, in order
        assert decode_ack(ack).accepted
        assert decode_statustext(link.take("STATUSTEXT")[0]).text == "hello"
        kept = link.wait_for("COMMAND_ACK", 0.0)
        assert decode_ack(kept).result_name == "DENIED"
        rest = link.poll(0.0)
    assert [m.get_type() for m in rest] == ["PARAM_VALUE"]
    # AND the callback saw every message as it arrived
    assert [m.get_type() for m in seen] == [
        "STATUSTEXT",
        "PARAM_VALUE",
        "COMMAND_ACK",
        "COMMAND_ACK",
    ]


def test_wait_for_times_out_naming_what_and_where_and_keeps_heartbeating(
    vehicle, dialect, monkeypatch
):
    # GIVEN a vehicle that never answers and a fast heartbeat period
    monkeypatch.setattr(link_module.transport, "HEARTBEAT_PERIOD_S", 0.05)
    with GcsLink(vehicle.address, dialect) as link:
        # WHEN the link waits for an ack
        t0 = time.monotonic()
        with pytest.raises(LinkTimeout) as err:
            link.wait_for("COMMAND_ACK", 0.3)
        waited = time.monotonic() - t0
    # THEN the error names the message and the address, and heartbeats kept going
    assert f"COMMAND_ACK from 127.0.0.1:{vehicle.address[1]}" in str(err.value)
    assert waited >= 0.3
    beats = [vehicle.receive("HEARTBEAT")[0] for _ in range(3)]
    assert all(b.type == dialect.MAV_TYPE_GCS for b in beats)


def test_poll_waits_for_the_first_datagram_then_drains(vehicle, dialect):
    with GcsLink(vehicle.address, dialect) as link:
        assert link.poll(0.0) == []
        vehicle.receive("HEARTBEAT")  # poll sent the first heartbeat
        vehicle.send(vehicle.controller_status(1_000_000), vehicle.controller_status(1_004_000))
        got = link.poll(WAIT_S)
        while len(got) < 2:
            got += link.poll(WAIT_S)
    assert [m.time_usec for m in got] == [1_000_000, 1_004_000]


def test_garbage_is_counted_not_raised(vehicle, dialect):
    with GcsLink(vehicle.address, dialect) as link:
        link.heartbeat()
        vehicle.receive("HEARTBEAT")
        vehicle.sock.sendto(b"\xfd\x09garbage", vehicle.peer)
        vehicle.send(dialect.MAVLink_statustext_message(6, b"after"))
        msg = link.wait_for("STATUSTEXT", WAIT_S)
    assert decode_statustext(msg).text == "after"


def test_decoders_and_telemetry_in_degrees(vehicle, dialect):
    d = dialect
    rx = d.MAVLink(None)
    rx.robust_parsing = True

    def roundtrip(msg):
        return rx.parse_buffer(msg.pack(vehicle.tx))[0]

    pv = decode_param_value(
        roundtrip(d.MAVLink_param_value_message(b"LIM_ELEV_DEG", 25.0, 9, 12, 3))
    )
    assert (pv.name, pv.value, pv.index, pv.count) == ("LIM_ELEV_DEG", 25.0, 3, 12)
    tel = Telemetry()
    for msg in (
        d.MAVLink_attitude_message(0, math.radians(30.0), math.radians(4.0), 0.5, 0, 0, 0),
        d.MAVLink_aoa_ssa_message(0, 4.5, -0.5),
        d.MAVLink_vfr_hud_message(200.0, 200.0, 90, 40, 4000.0, 1.5),
        vehicle.controller_status(2_500_000),
        d.MAVLink_heartbeat_message(
            d.MAV_TYPE_FIXED_WING,
            d.MAV_AUTOPILOT_GENERIC,
            d.MAV_MODE_FLAG_SAFETY_ARMED,
            2,
            d.MAV_STATE_ACTIVE,
            3,
        ),
    ):
        tel = update_telemetry(tel, roundtrip(msg))
    assert tel.phi_deg == pytest.approx(30.0, abs=1e-4)
    assert (tel.alpha_deg, tel.beta_deg) == pytest.approx((4.5, -0.5))
    assert (tel.airspeed_m_s, tel.altitude_m) == (200.0, 4000.0)
    assert tel.sim_time_s == pytest.approx(2.5)
    assert tel.target_deg == pytest.approx((10.0, 0.0, 50.0), abs=1e-4)
    assert tel.tracked_deg == pytest.approx((8.0, 0.0, 45.0), abs=1e-4)
    assert tel.surface_deg == pytest.approx((-5.0, 2.0, 0.0), abs=1e-4)
    assert tel.controller == "TSMC" and tel.rejected_samples == 7
    # the heartbeat came last: its custom_mode is the flight mode
    assert tel.mode == "WINGS_LEVEL" and tel.armed is True
    assert Telemetry(tracked_deg=(3.0, 0.0, 0.0)).alpha_now_deg == 3.0


def read_tlog(path, dialect):
    """(stamp_us, message) per record: an 8-byte big-endian stamp, then one MAVLink 2 frame."""
    data = path.read_bytes()
    rx = dialect.MAVLink(None)
    out, pos = [], 0
    while pos < len(data):
        (stamp,) = struct.unpack_from(">Q", data, pos)
        assert data[pos + 8] == 0xFD
        length = 12 + data[pos + 9] + (13 if data[pos + 10] & 1 else 0)
        (msg,) = rx.parse_buffer(data[pos + 8 : pos + 8 + length])
        out.append((stamp, msg))
        pos += 8 + length
    return out


def _exchange_with_log(vehicle, dialect, path):
    with GcsLink(vehicle.address, dialect, log_path=path) as link:
        link.send(link.target_command(5.0, 0.0, 10.0))
        vehicle.receive("COMMAND_LONG")
        vehicle.send(
            dialect.MAVLink_command_ack_message(52100, dialect.MAV_RESULT_ACCEPTED),
            vehicle.controller_status(4_000),
        )
        link.wait_for("F16_CONTROLLER_STATUS", WAIT_S)


def test_tlog_reads_back_with_the_link_reader(vehicle, dialect, tmp_path):
    # GIVEN a link recording to a .tlog
    path = tmp_path / "gcs.tlog"
    t0 = int(time.time() * 1e6)
    # WHEN a command goes out and answers come back
    _exchange_with_log(vehicle, dialect, path)
    t1 = int(time.time() * 1e6)
    # THEN the log holds what was sent and received, wall-clock stamped, in order
    records = read_tlog(path, dialect)
    kinds = [m.get_type() for _, m in records]
    assert "HEARTBEAT" in kinds  # the GCS heartbeat sent while waiting
    assert [k for k in kinds if k != "HEARTBEAT"] == [
        "COMMAND_LONG",
        "COMMAND_ACK",
        "F16_CONTROLLER_STATUS",
    ]
    assert all(t0 <= stamp <= t1 for stamp, _ in records)
    assert [s for s, _ in records] == sorted(s for s, _ in records)


def test_tlog_reads_back_with_mavutil(vehicle, dialect, tmp_path, monkeypatch):
    from pymavlink import mavutil

    path = tmp_path / "gcs.tlog"
    _exchange_with_log(vehicle, dialect, path)
    # mavutil picks dialects by name; hand it the vehicle's generated module instead
    monkeypatch.setattr(mavutil, "mavlink", dialect)
    log = mavutil.mavlink_connection(str(path))
    kinds = []
    try:
        while (msg := log.recv_match()) is not None:
            kinds.append(msg.get_type())
            if msg.get_type() == "F16_CONTROLLER_STATUS":
                assert msg.time_usec == 4_000
                assert abs(msg._timestamp - time.time()) < 60.0
    finally:
        log.close()
    assert [k for k in kinds if k != "HEARTBEAT"] == [
        "COMMAND_LONG",
        "COMMAND_ACK",
        "F16_CONTROLLER_STATUS",
    ]
