"""Failsafes of the flight computer process: stale sensors, a silent ground station, junk.

Each test starts its own lockstep pair. The failsafe thresholds are wall-clock seconds,
so the tests wait for the messages announcing each stage (with generous timeouts), never
for a fixed time.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest
from sitl_helpers import (
    LINK_TIMEOUT_S,
    RawPeer,
    TelemetryWatch,
    from_vehicle,
    is_type,
    udp_queue,
    wait_sim_time,
    watch,
)

from gcs_tools.link import decode_statustext
from gcs_tools.replay.flight_series import load_flight_series

pytestmark = pytest.mark.integration

NORMAL, HOLD, WINGS_LEVEL = 0, 1, 2  # F16_FLIGHT_MODE / HEARTBEAT custom_mode
CRITICAL = 2  # MAV_SEVERITY_CRITICAL
# SYS_STATUS bits of the sensors fed by the plant's frames
SENSOR_BITS = 0x01 | 0x02 | 0x04 | 0x08 | 0x10 | 0x20  # gyro accel mag baro pitot gps


def _modes_in_order(seq: list[int]) -> bool:
    """True if ``seq`` never steps back to a milder mode."""
    return all(b >= a for a, b in zip(seq, seq[1:], strict=False))


class _Recorder:
    """Arrival-ordered record of modes, texts and SYS_STATUS health from the vehicle."""

    def __init__(self) -> None:
        self.heartbeat_modes: list[int] = []
        self.status_modes: list[int] = []
        self.status_times: list[int] = []
        self.status_targets: list[tuple[int, tuple[float, float, float]]] = []
        self.texts: list[tuple[int, str]] = []
        self.health: list[tuple[int, int]] = []  # (enabled, health)

    def __call__(self, msg) -> None:
        if not from_vehicle(msg):
            return
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.heartbeat_modes.append(int(msg.custom_mode))
        elif kind == "F16_CONTROLLER_STATUS":
            self.status_modes.append(int(msg.mode))
            self.status_times.append(int(msg.time_usec))
            self.status_targets.append((int(msg.mode), tuple(math.degrees(v) for v in msg.target)))
        elif kind == "STATUSTEXT":
            t = decode_statustext(msg)
            self.texts.append((t.severity, t.text))
        elif kind == "SYS_STATUS":
            self.health.append(
                (int(msg.onboard_control_sensors_enabled), int(msg.onboard_control_sensors_health))
            )


def test_stale_sensor_frames_hold_then_wings_level(sitl_pair):
    # GIVEN a flying pair with short sensor failsafes. The hold stage lasts 1.7 s here,
    # longer than the 1 Hz heartbeat period, so a heartbeat is sure to show it.
    pair = sitl_pair(
        autopilot_sets=("failsafe.sensor_hold_s=0.3", "failsafe.sensor_wings_level_s=2.0")
    )
    link = pair.link
    tele = TelemetryWatch()
    wait_sim_time(link, tele, 1.0)
    status = watch(link, is_type("SYS_STATUS"))
    assert status.onboard_control_sensors_enabled & SENSOR_BITS == SENSOR_BITS
    assert status.onboard_control_sensors_health & SENSOR_BITS == SENSOR_BITS
    assert watch(link, is_type("HEARTBEAT")).custom_mode == NORMAL
    # WHEN the plant dies without a word
    pair.plant.process.kill()
    pair.plant.process.wait(LINK_TIMEOUT_S)
    rec = _Recorder()
    watch(link, is_type("HEARTBEAT", lambda m: m.custom_mode == WINGS_LEVEL), on_message=rec)
    watch(link, is_type("SYS_STATUS"), on_message=rec)
    # THEN the flight computer lives on, announces both stages critically, clears the
    # sensor health bits, and its heartbeat goes NORMAL -> HOLD -> WINGS_LEVEL
    assert pair.autopilot.alive()
    critical = [text for sev, text in rec.texts if sev == CRITICAL]
    stale = [i for i, t in enumerate(critical) if "stale" in t and "holding" in t]
    lost = [i for i, t in enumerate(critical) if "wings level" in t]
    assert stale and lost and stale[0] < lost[0], rec.texts
    enabled, health = rec.health[-1]
    assert enabled & SENSOR_BITS == SENSOR_BITS, hex(enabled)
    assert health & SENSOR_BITS == 0, hex(health)
    assert HOLD in rec.heartbeat_modes and rec.heartbeat_modes[-1] == WINGS_LEVEL
    assert _modes_in_order(rec.heartbeat_modes), rec.heartbeat_modes
    # (no frame comes, so no step is flown: the controller status repeats the last step,
    # flown in NORMAL, with its own time; the heartbeat says the mode in force)
    assert set(rec.status_modes) == {NORMAL}, rec.status_modes
    assert len(set(rec.status_times)) <= 2, rec.status_times  # (one frame may be in flight)
    # and it still shuts down cleanly, with its report
    pair.stop()
    assert pair.autopilot.process.returncode == 0
    assert pair.autopilot_report()["frames"] > 250


def test_silent_ground_station_hold_then_wings_level_then_back(sitl_pair):
    # GIVEN a flying pair whose only ground station is a plain socket that talks when told
    pair = sitl_pair(
        link=False, autopilot_sets=("failsafe.gcs_hold_s=1.0", "failsafe.gcs_wings_level_s=2.0")
    )
    gcs = RawPeer(pair.gcs_address, key=pair.signing_key)
    try:
        d = gcs.dialect
        gcs.heartbeat()
        gcs.wait(is_type("F16_CONTROLLER_STATUS", lambda m: m.time_usec > 500_000))
        # WHEN it sends a target (acknowledged) and then nothing at all; everything from
        # the vehicle is recorded from then on (a late ACK must not hide the hold's notice)
        rec = _Recorder()
        gcs.send(
            d.MAVLink_command_long_message(
                1, 1, d.MAV_CMD_USER_1, 0, 6.0, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0
            )
        )
        silent_from = time.monotonic()
        ack = gcs.wait(
            is_type("COMMAND_ACK", lambda m: m.command == d.MAV_CMD_USER_1), on_message=rec
        )
        assert ack.result == d.MAV_RESULT_ACCEPTED
        gcs.wait(is_type("HEARTBEAT", lambda m: m.custom_mode == WINGS_LEVEL), on_message=rec)
        gcs.wait(is_type("F16_CONTROLLER_STATUS", lambda m: m.mode == WINGS_LEVEL), on_message=rec)
        silent_s = time.monotonic() - silent_from
        # THEN it held the last target, then flew wings level, announcing each critically
        assert silent_s >= 2.0, silent_s
        critical = [text for sev, text in rec.texts if sev == CRITICAL]
        assert any("GCS silent" in t and "holding" in t for t in critical), rec.texts
        assert any("GCS lost" in t and "wings level" in t for t in critical), rec.texts
        assert HOLD in rec.status_modes and _modes_in_order(rec.status_modes), rec.status_modes
        assert _modes_in_order(rec.heartbeat_modes), rec.heartbeat_modes
        held = [tgt for mode, tgt in rec.status_targets if mode == HOLD]
        assert held and all(t == pytest.approx((6.0, 0.0, 10.0)) for t in held), held
        level = [tgt for mode, tgt in rec.status_targets if mode == WINGS_LEVEL]
        assert level and all(t[1:] == (0.0, 0.0) for t in level), level
        # WHEN the ground station talks again
        rec = _Recorder()
        gcs.heartbeat()
        gcs.wait(
            is_type("STATUSTEXT", lambda m: "GCS link back" in decode_statustext(m).text),
            on_message=rec,
        )
        # THEN the mode is NORMAL again, in the status and in the heartbeat
        gcs.wait(is_type("F16_CONTROLLER_STATUS", lambda m: m.mode == NORMAL))
        gcs.heartbeat()
        gcs.wait(is_type("HEARTBEAT", lambda m: m.custom_mode == NORMAL))
    finally:
        gcs.close()


# ------------------------------------------------------------------------------ junk
N_RANDOM = 2000  #: random datagrams per port, 1..300 bytes
N_BAD_CRC = 100  #: valid-looking frames with a broken checksum, per port
N_WRONG_SYSTEM = 100  #: well-formed frames from (or for) another system id, per port
BATCH = 100  #: datagrams sent before waiting for the receiver to drain its queue
QUEUE_LOW_BYTES = 32 * 1024  #: "drained enough" for the next batch
JUNK_ALPHA_DEG = 20.0  #: the alpha the junk commands ask for (must never be flown)
RUN_S = 30.0  #: simulated length of the run


def _junk(rng: np.random.Generator, bad_crc: bytes, wrong_system: bytes) -> list[bytes]:
    """Random datagrams and frames, shuffled by ``rng``."""
    out = [
        rng.integers(0, 256, int(rng.integers(1, 301)), dtype=np.uint8).tobytes()
        for _ in range(N_RANDOM)
    ]
    out += [bad_crc] * N_BAD_CRC + [wrong_system] * N_WRONG_SYSTEM
    order = rng.permutation(len(out))
    return [out[i] for i in order]


def _broken_crc(frame: bytes) -> bytes:
    b = bytearray(frame)
    b[-1] ^= 0x5A
    return bytes(b)


def _blast(sock, port: int, datagrams: list[bytes]) -> None:
    """Send in batches, each after the receiver's queue drained (so nothing is dropped)."""
    for start in range(0, len(datagrams), BATCH):
        deadline = time.monotonic() + LINK_TIMEOUT_S
        while udp_queue(port)[0] > QUEUE_LOW_BYTES:
            assert time.monotonic() < deadline, f"port {port} stopped reading its socket"
            time.sleep(0.001)  # polling the queue length with a deadline
        for data in datagrams[start : start + BATCH]:
            sock.sendto(data, ("127.0.0.1", port))


@pytest.mark.skipif(
    not Path("/proc/net/udp").exists(),
    reason="finds the flight computer's plant-link port and the socket queues in Linux /proc",
)
def test_junk_datagrams_are_counted_and_change_nothing(sitl_pair):
    # GIVEN a flying lockstep pair with a finite run, its ground-station link unsigned,
    # and frames flowing (the plant paired with its flight computer, so junk from another
    # address is refused by address: seen by a socket the vehicle announces its telemetry
    # to, which never sends; without the wait, 100 of 2200 once came before the pairing)
    listener = RawPeer(("127.0.0.1", 9))
    pair = sitl_pair(
        link=False, duration_s=RUN_S, signed=False, announce=listener.sock.getsockname()[:2]
    )  # the parser path
    listener.wait(is_type("F16_CONTROLLER_STATUS", lambda m: m.time_usec > 0))
    listener.close()
    plant_port = pair.plant_address[1]
    gcs_port = pair.gcs_address[1]
    fc_plant_port = pair.autopilot_plant_port
    # and junk for each of the three sockets: the plant's, the flight computer's plant link
    # and its ground-station port
    junk_peer = RawPeer(pair.gcs_address)
    d = junk_peer.dialect
    as_fc = d.MAVLink(None, srcSystem=1, srcComponent=1)
    as_gcs = d.MAVLink(None, srcSystem=255, srcComponent=190)
    as_plant = d.MAVLink(None, srcSystem=1, srcComponent=51)
    stranger = d.MAVLink(None, srcSystem=7, srcComponent=1)
    controls = d.MAVLink_hil_actuator_controls_message(10**12, [1.0] * 16, 0, 0)
    sensor = d.MAVLink_hil_sensor_message(10**12, *([1.0] * 13), 0x1FFF)
    command = d.MAVLink_command_long_message(
        7, 1, d.MAV_CMD_USER_1, 0, JUNK_ALPHA_DEG, 0, 0, 0, 0, 0, 0
    )
    gcs_command = d.MAVLink_command_long_message(
        1, 1, d.MAV_CMD_USER_1, 0, JUNK_ALPHA_DEG, 0, 0, 0, 0, 0, 0
    )
    rng = np.random.default_rng(20240613)
    plan = {
        plant_port: _junk(
            rng, _broken_crc(bytes(controls.pack(as_fc))), bytes(controls.pack(stranger))
        ),
        fc_plant_port: _junk(
            rng, _broken_crc(bytes(sensor.pack(as_plant))), bytes(sensor.pack(stranger))
        ),
        gcs_port: _junk(
            rng, _broken_crc(bytes(gcs_command.pack(as_gcs))), bytes(command.pack(stranger))
        ),
    }
    drops_before = {port: udp_queue(port)[1] for port in plan}
    try:
        # WHEN all of it arrives while they fly
        for port, datagrams in plan.items():
            _blast(junk_peer.sock, port, datagrams)
        assert pair.plant.alive(), "the run ended before the junk was all sent: lengthen it"
        drops = {port: udp_queue(port)[1] - drops_before[port] for port in plan}
        # THEN the run completes, both processes kept running
        assert pair.wait_plant_exit() == 0
        assert pair.autopilot.alive()
        replies = junk_peer.receive(0.0)
    finally:
        junk_peer.close()
    pair.stop()
    assert pair.autopilot.process.returncode == 0
    assert drops == {port: 0 for port in plan}, f"datagrams dropped by the kernel: {drops}"
    # and every piece of junk is counted where it arrived: the plant link is paired, so
    # each datagram from another address is refused by its address, unparsed
    n_bad = N_RANDOM + N_BAD_CRC
    n_junk = n_bad + N_WRONG_SYSTEM
    plant = pair.plant_report()
    assert plant["end_time_us"] == int(RUN_S * 1e6)
    assert plant["frames"] == int(RUN_S * 250)
    assert not plant["envelope_exceeded"]
    assert plant["link"]["wrong_address"] == n_junk, plant["link"]
    fc = pair.autopilot_report()
    assert fc["plant_link"]["wrong_address"] == n_junk, fc["plant_link"]
    assert fc["gcs_link"]["malformed"] >= n_bad, fc["gcs_link"]
    # the ground-station port accepts any ground station: the stranger's commands are
    # valid messages, but addressed to system 7, so never acknowledged nor flown
    assert fc["gcs_link"]["messages"] >= N_WRONG_SYSTEM, fc["gcs_link"]
    assert not [m for m in replies if m.get_type() == "COMMAND_ACK"]
    series = load_flight_series(pair.run_dir)
    assert len(series.time_s) == int(RUN_S * 250)
    assert np.isfinite(series.command_rad).all()
    assert np.all(np.abs(np.degrees(series.target_rad[:, 0]) - JUNK_ALPHA_DEG) > 1.0)
