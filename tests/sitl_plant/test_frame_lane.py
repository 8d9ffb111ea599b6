"""The plant's compiled frame lane sends what the Python path sends, byte for byte.

Two plant servers built alike (the same model, trim, sensors and seed), one with the lane
and one without, fly lockstep in threads against the same scripted flight computer over
loopback: it answers every frame with a command that moves every surface and the throttle,
and now and then does what a real link does (answers a frame late, so the plant resends;
answers with a control out of range, then a good one; sends an answer for another frame
first; sends its answer twice). Every datagram the two plants send must be the same bytes;
at the end their states, their noise generators and their reports must be equal, and the
lane must have flown most periods and left each oddity to the Python path. The flight
computer waits on the sockets (select); heartbeats are made deterministic (every 200th
period) so the sequence numbers do not depend on the wall clock.
"""

from __future__ import annotations

import math
import select
import threading

import numpy as np
import pytest

from simlink.endpoint import LOOPBACK, MavlinkEndpoint
from sitl_plant.config import build_model, load_plant_config, trim_model
from sitl_plant.mavlink import codec
from sitl_plant.runtime.server import ServerSettings, build_server
from sitl_plant.sensor_config import load_sensor_config
from sitl_plant.simulation import compiled_frame as cf
from sitl_plant.trim.solver import TrimRequest, trim

from ..conftest import CONFIGS  # noqa: TID252

WAIT_S = 10.0  #: an upper bound for a loopback datagram, never slept
DURATION_S = 3.0  #: 750 frames at 250 Hz
PERIOD_US = 4000  #: the sensor frame period of configs/sensors.toml
LATE, REFUSED, OTHER_FRAME, TWICE = 200, 300, 400, 500  #: frames answered oddly


def _deterministic_heartbeat(server):
    """The 1 Hz heartbeat made a function of the frames sent (every 200th period)."""
    sent = set()

    def due():
        k = server.stats.frames
        return k % 200 == 1 and k not in sent

    def heartbeat():
        if due():
            sent.add(server.stats.frames)
            server.link.send(codec.encode_heartbeat())

    server._heartbeat_due = due  # noqa: SLF001 - the wall clock out of the comparison
    server._heartbeat = heartbeat  # noqa: SLF001


def _command(t_us: int, mav) -> object:
    """A command that moves every control (deterministic in the frame time)."""
    s = math.sin(2 * math.pi * 0.7 * t_us * 1e-6)
    controls = [0.05 * s - 0.1, 0.08 * s, -0.04 * s, 0.6 + 0.05 * s] + [0.0] * 12
    return mav.MAVLink_hil_actuator_controls_message(t_us, controls, 0, 0)


@pytest.fixture(scope="module")
def flown():
    config = load_plant_config(CONFIGS / "plant.toml")
    sensors = load_sensor_config(CONFIGS / "sensors.toml")
    model = build_model(config)
    trimmed = trim(TrimRequest(153.0, 4572.0), trim_model(config))
    dialect = codec.DIALECT
    computers, servers = [], []
    for lane in (True, False):
        fc = MavlinkEndpoint(dialect, (LOOPBACK, 0), None, 1, 1)
        settings = ServerSettings(
            bind=(LOOPBACK, 0),
            duration_s=DURATION_S,
            autopilot_address=fc.address,
            frame_lane=lane,
            resend_timeout_s=0.05,
        )
        server = build_server(
            model, trimmed, sensors.params, 5, settings, frame_period_us=sensors.frame_period_us
        )
        _deterministic_heartbeat(server)
        fc._remote = server.address  # noqa: SLF001 - the scripted computer answers its plant
        computers.append(fc)
        servers.append(server)
    assert servers[0].lane is not None and servers[1].lane is None
    assert sensors.frame_period_us == PERIOD_US
    threads = [threading.Thread(target=s.run_lockstep) for s in servers]
    for fc in computers:
        fc.send(codec.encode_heartbeat())  # the plant waits for its computer to speak
    for th in threads:
        th.start()
    datagrams: list[list[bytes]] = [[], []]
    frame_msgs = ("HIL_SENSOR", "AOA_SSA", "HIL_GPS", "HIL_STATE_QUATERNION")
    oddities = 0

    def next_frame(i: int) -> int:
        """Read plant ``i``'s next sensor frame; its time."""
        fc = computers[i]
        while True:
            assert select.select([fc], [], [], WAIT_S)[0], "the plant sent nothing"
            raw = fc._sock.recv(65536)  # noqa: SLF001 - the datagram itself is compared
            msgs = fc._rx.parse_buffer(raw) or []  # noqa: SLF001
            if any(m.get_type() in frame_msgs for m in msgs):
                datagrams[i].append(raw)
                return int(next(m for m in msgs if m.get_type() == "HIL_SENSOR").time_usec)

    n = 0
    while True:
        times = [next_frame(0), next_frame(1)]
        assert times[0] == times[1]
        t = times[0]
        n += 1
        answers = [_command(t, dialect)]
        if n == LATE:  # no answer: the plant resends the frame, then the answer comes
            assert next_frame(0) == next_frame(1) == t
            oddities += 1
        elif n == REFUSED:
            bad = _command(t, dialect)
            bad.controls[0] = 1.5
            answers = [bad, *answers]
            oddities += 1
        elif n == OTHER_FRAME:
            answers = [_command(t + 4000, dialect), *answers]
            oddities += 1
        elif n == TWICE:
            answers = [*answers, _command(t, dialect)]
            oddities += 1
        for fc in computers:
            for msg in answers:
                fc.send(msg)
        if t + PERIOD_US >= int(DURATION_S * 1e6):
            break  # the plants stop at the duration: that was their last frame
    for th in threads:
        th.join(WAIT_S)
    reports = [s.report() for s in servers]
    yield servers, datagrams, reports, oddities
    for s, fc in zip(servers, computers, strict=True):
        s.close()
        fc.close()


def test_every_datagram_is_the_same_bytes(flown):
    _, datagrams, _, _ = flown
    assert len(datagrams[0]) > 0.9 * DURATION_S * 250
    assert len(datagrams[0]) == len(datagrams[1])
    for k, (a, b) in enumerate(zip(*datagrams, strict=True)):
        assert a == b, f"datagram {k} differs"


def test_the_state_the_noise_and_the_reports_are_the_same(flown):
    servers, _, reports, _ = flown
    a, b = servers
    assert np.array_equal(a.frame.aircraft.x, b.frame.aircraft.x)
    assert a.frame.aircraft.time_us == b.frame.aircraft.time_us
    fixes = [s.frame.sensors.gps_pending for s in servers]
    assert [f.time_us for f in fixes[0]] == [f.time_us for f in fixes[1]]
    for x, y in zip(*fixes, strict=True):
        assert np.array_equal(x.position_ned_m, y.position_ned_m)
        assert np.array_equal(x.velocity_ned_m_s, y.velocity_ned_m_s)
    assert np.array_equal(a.frame.sensors.gyro_bias_b_rad_s, b.frame.sensors.gyro_bias_b_rad_s)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    assert a.command == b.command
    for key in ("frames", "resends", "invalid_commands", "refused_controls", "end_time_us"):
        assert reports[0][key] == reports[1][key], key
    assert reports[0]["resends"] >= 1
    assert reports[0]["refused_controls"]["elevator"] == 1


def test_the_lane_flew_and_left_each_oddity(flown):
    servers, _, _, oddities = flown
    lane = servers[0].lane
    assert lane.flown > 0.8 * DURATION_S * 250
    # the answer with a control out of range and the one for another frame, at least (a
    # late frame is resent, not declined; a second copy read with the first is not offered)
    assert oddities == 4
    assert lane.declined >= 2
    # the warm-up compiled the one signature the flight called (no compile in flight)
    assert len(cf.answer_and_advance.signatures) == 1
