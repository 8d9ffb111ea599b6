"""The compiled frame lane flies as the Python path does: the same answers, logs and state.

Two flight computers, one with the lane and one without, are fed the same plant datagrams
over loopback: the frames of the paper scenario flown by the real plant model (its own
encoder and a plant endpoint, so the bytes are the SITL's), with what a real link brings in
between (a resent frame, a frame with a field out of bounds, a frame from another
component, a message twice in one datagram, a target change at a set time). Every answer
must be the same bytes, and at the end the logs, the flight state, the refusal counts and
the link counters must be equal; the lane must have flown most frames and declined each
oddity. Tests wait on the sockets (select), never sleep.
"""

from __future__ import annotations

import dataclasses
import select

import numpy as np
import pytest

from autopilot.config import flight_law, load_autopilot_config
from autopilot.control import layout as ct
from autopilot.flight import compiled_frame as cf
from autopilot.flight.step import initial_flight_state
from autopilot.flight.targets import schedule_target
from autopilot.mavlink.dialect import load_dialect
from autopilot.messages import AttitudeTarget
from autopilot.runtime.flight_computer import FlightComputer, LinkSettings, warm_up_kernels
from gcs_tools.closed_loop import prepare
from gcs_tools.estimated_loop import wire_schedule
from gcs_tools.scenario import load_scenario
from simlink.endpoint import LOOPBACK, MavlinkEndpoint
from sitl_plant.config import load_plant_config
from sitl_plant.mavlink import codec as plant_codec
from sitl_plant.sensor_config import load_sensor_config
from sitl_plant.simulation.frame import advance_frame, initial_frame

from ...conftest import CONFIGS  # noqa: TID252

WAIT_S = 5.0  #: an upper bound for a loopback datagram, never slept
FRAMES = 1500  #: 6 s of the paper scenario at 250 Hz
ORIGIN = plant_codec.GeoOrigin(0.0, 0.0)


def _answers(link: MavlinkEndpoint) -> list[bytes]:
    """The answers waiting on a fake plant endpoint (waits for the first)."""
    assert select.select([link], [], [], WAIT_S)[0], "no answer from the flight computer"
    return [m.get_msgbuf() for m in link.receive() if m.get_type() == "HIL_ACTUATOR_CONTROLS"]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """Fly both computers on the same datagrams; their answers, reports and states."""
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(True)
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml", overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    setup = prepare(scenario, "tsmc", load_plant_config(CONFIGS / "plant.toml"), autopilot)
    sensors = load_sensor_config(CONFIGS / "sensors.toml").params
    law = flight_law(setup.autopilot, "tsmc")
    limits = np.array(setup.autopilot.tsmc.packed[ct.GN_LIMIT])
    dialect = load_dialect()
    plants, computers = [], []
    for name, lane in (("lane", True), ("python", False)):
        plant = MavlinkEndpoint(plant_codec.DIALECT, (LOOPBACK, 0), None, 1, 51)
        settings = LinkSettings(
            plant_address=plant.address,
            gcs_bind=(LOOPBACK, 0),
            log_dir=tmp_path_factory.mktemp(name),
            frame_lane=lane,
        )
        fc = FlightComputer(law, initial_flight_state(law.estimator), settings, limits)
        fc.commanded = dataclasses.replace(
            fc.commanded, schedule=wire_schedule(scenario, setup.trim.condition.alpha_rad)
        )
        plant._remote = fc.plant.address  # noqa: SLF001 - the fake plant answers its computer
        plants.append(plant)
        computers.append(fc)
    engaged = warm_up_kernels(law, initial_flight_state(law.estimator))
    assert engaged is not None and computers[0].lane is not None
    computers[0].lane.warm_up(engaged)
    assert computers[1].lane is None
    p = setup.plant
    plant_limits = np.array(
        [p.params.elevator_limit_rad, p.params.aileron_limit_rad, p.params.rudder_limit_rad]
    )
    rng = np.random.default_rng(1)
    frame, samples, truth = initial_frame(p, setup.trim, sensors, rng)
    command = setup.trim.command
    n_steps = int(round(law.dt_s * 1e6)) // p.step_us
    answers: list[list[bytes]] = [[], []]
    oddities = 0

    def exchange(msgs: list, expect_answer: bool = True) -> list[bytes]:
        for plant, fc in zip(plants, computers, strict=True):
            plant.send_many(msgs)
            assert select.select([fc.plant], [], [], WAIT_S)[0]
            fc._drain()  # noqa: SLF001 - one loop turn, without the wall-clock housekeeping
        if not expect_answer:
            return []
        got = [_answers(plant) for plant in plants]
        for mine, theirs in zip(answers, got, strict=True):
            mine.extend(theirs)
        assert got[0] == got[1]
        return got[0]

    for k in range(FRAMES):
        msgs = plant_codec.encode_frame_messages(
            samples, truth, frame.aircraft.surfaces_rad, plant_limits, command.throttle_frac, ORIGIN
        )
        if k == 700:  # a field out of bounds: refused and counted, the real frame follows
            fields = {f: getattr(msgs[-1], f) for f in msgs[-1].fieldnames}
            bad = dialect.MAVLink_hil_sensor_message(**(fields | {"xacc": 1e4}))
            exchange([*msgs[:-1], bad], expect_answer=False)
            oddities += 1
        if k == 800:  # the same message twice in one datagram
            exchange([msgs[0], *msgs])
            oddities += 1
        elif k == 900:  # a frame from another component, from the plant's own address
            other = dialect.MAVLink(None, srcSystem=1, srcComponent=77)
            datagram = b"".join(bytes(m.pack(other)) for m in msgs)
            for plant, fc in zip(plants, computers, strict=True):
                plant._sock.sendto(datagram, fc.plant.address)  # noqa: SLF001
                assert select.select([fc.plant], [], [], WAIT_S)[0]
                fc._drain()  # noqa: SLF001
            strangers = len(msgs)
            got = exchange(msgs)
            oddities += 1
        else:
            got = exchange(msgs)
        if k == 1000:  # the frame again, as the plant resends a frame it got no answer to
            assert exchange(msgs)[-1][10:-2] == got[-1][10:-2]  # seq and checksum differ
            oddities += 1
        if k == 1100:  # a target for 0.2 s later, through the ground-station path
            for fc in computers:
                sched = schedule_target(
                    fc.commanded.schedule,
                    AttitudeTarget(0.1, 0.0, 0.2),
                    frame.aircraft.time_us + 200_000,
                    frame.aircraft.time_us,
                )
                fc.commanded = dataclasses.replace(fc.commanded, schedule=sched)
        reply = dialect.MAVLink(None).parse_buffer(got[-1])[0]
        _, command = plant_codec.decode_actuator_controls(reply, plant_limits)
        frame, samples, truth = advance_frame(frame, command, n_steps, p, sensors, rng)
    reports = []
    for plant, fc in zip(plants, computers, strict=True):
        fc.close()
        plant.close()
        reports.append(fc.report())
    yield computers, answers, reports, oddities, strangers
    for fc in computers:
        fc.close()


def test_every_answer_is_the_same_bytes(flown):
    computers, answers, _, _, _ = flown
    assert len(answers[0]) >= FRAMES
    assert answers[0] == answers[1]


def test_the_lane_flew_the_steady_frames_and_left_each_oddity(flown):
    computers, _, _, oddities, _ = flown
    lane = computers[0].lane
    assert lane.flown > 0.8 * FRAMES
    assert lane.declined >= oddities
    assert lane.flown + lane.declined <= FRAMES + oddities + 1
    # the warm-up compiled the one signature the flight called (no compile in flight)
    assert len(cf.fly_datagram.signatures) == 1


def test_the_logs_are_the_same_bytes(flown):
    computers, _, _, _, _ = flown
    for name in ("plant_link.tlog", "flight.tlog"):
        a, b = (fc.settings.log_dir / name for fc in computers)
        assert a.read_bytes() == b.read_bytes(), name


def test_the_state_and_the_counts_are_the_same(flown):
    computers, _, reports, _, strangers = flown
    a, b = computers
    for name in ("nominal", "covariance", "last_imu", "history", "air"):
        assert np.array_equal(getattr(a.state.estimator, name), getattr(b.state.estimator, name))
    assert a.state.estimator.rejections == b.state.estimator.rejections
    assert np.array_equal(a.state.controller, b.state.controller)
    assert np.array_equal(a.state.surfaces_rad, b.state.surfaces_rad)
    assert a.state.held_steps == b.state.held_steps
    assert np.array_equal(a.assembler.positions_rad, b.assembler.positions_rad)
    assert a.last_out.command == b.last_out.command
    ra, rb = reports
    for key in ("frames", "repeated_frames", "refused_fields", "estimator_rejections"):
        assert ra[key] == rb[key], key
    assert ra["refused_fields"] == {"HIL_SENSOR.xacc": 1}
    assert ra["repeated_frames"] == 1
    for key in ("datagrams", "messages", "malformed", "wrong_component", "sent"):
        assert ra["plant_link"][key] == rb["plant_link"][key], key
    assert ra["plant_link"]["wrong_component"] == strangers
