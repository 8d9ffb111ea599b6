"""The real-time turn of the flight computer: what is timed where, and what waits.

No timing is asserted: clocks are injected or the stamps are given, and the arrival
intervals follow from them by hand.
"""

from __future__ import annotations

import gc
import select
import socket

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from autopilot.config import flight_law, load_autopilot_config
from autopilot.control import layout as ct
from autopilot.flight.step import initial_flight_state
from autopilot.runtime import flight_computer as fcm
from autopilot.runtime.flight_computer import FlightComputer, LinkSettings
from simlink.endpoint import LOOPBACK, MavlinkEndpoint

WAIT_S = 5.0  # an upper bound for a loopback datagram, never slept


@pytest.fixture
def computer():
    """A real-time flight computer that is not armed (frames are judged, not flown)."""
    config = load_autopilot_config()
    settings = LinkSettings(
        plant_address=(LOOPBACK, 9), gcs_bind=(LOOPBACK, 0), realtime=True, wait_arm=True
    )
    fc = FlightComputer(
        flight_law(config),
        initial_flight_state(config.estimator),
        settings,
        np.array(config.tsmc.packed[ct.GN_LIMIT]),
    )
    yield fc
    fc.close()


def test_the_endpoint_stamps_a_datagram_when_read_before_it_is_parsed():
    # GIVEN an endpoint on a clock that moves only by hand, and a parse that takes 7 s of it
    now = [100.0]
    rx = MavlinkEndpoint(stock, (LOOPBACK, 0), None, 1, 1, monotonic=lambda: now[0])
    tx = MavlinkEndpoint(stock, (LOOPBACK, 0), rx.address, 2, 1)
    parse = rx._parse

    def slow_parse(data, address):
        now[0] += 7.0
        return parse(data, address)

    rx._parse = slow_parse
    try:
        tx.send(stock.MAVLink_heartbeat_message(0, 0, 0, 0, 0, 3))
        assert select.select([rx], [], [], WAIT_S)[0]
        # WHEN it is read
        got = rx.receive_stamped()
        # THEN the message carries the clock of the read, not of the parse's end
        assert [(m.get_type(), t) for m, t in got] == [("HEARTBEAT", 100.0)]
        assert now[0] == 107.0
    finally:
        rx.close()
        tx.close()


def test_arrival_intervals_are_the_socket_stamps_not_the_time_of_handling(computer):
    # GIVEN frames read at 10.0 s and 10.0045 s (a period of 4 ms, 500 us late)
    # WHEN they are handled (at whatever time)
    computer._arrived(10.0, 0)
    computer._arrived(10.0045, 4000)
    # THEN one interval is recorded, 4500 - 4000 = 500 us off the period
    t = computer.timing.summary()
    assert t["ticks"] == 1 and t["overruns"] == 0
    assert t["max_us"] == pytest.approx(500.0, abs=1e-6)
    assert computer.last_frame_wall == 10.0045


def test_a_turn_hands_each_message_its_datagram_stamp(computer, monkeypatch):
    # GIVEN the plant link yields two messages read at 3.0 and 3.25 s
    monkeypatch.setattr(computer.plant, "receive_stamped", lambda: [("a", 3.0), ("b", 3.25)])
    seen = []
    monkeypatch.setattr(computer, "_on_plant", lambda msg, arrived_s: seen.append((msg, arrived_s)))
    # WHEN the turn reads the links
    computer._drain()
    # THEN each message is handled with its own stamp
    assert seen == [("a", 3.0), ("b", 3.25)]


def test_housekeeping_waits_while_a_frame_waits_for_at_most_the_bound(computer, monkeypatch):
    # GIVEN housekeeping ran at 50.0 s and a plant datagram is waiting
    computer._last_housekeeping = 50.0
    waiting = [True]
    monkeypatch.setattr(computer, "_frame_waiting", lambda: waiting[0])
    # THEN it waits just inside the bound, and runs past it
    assert computer._defer_housekeeping(50.0 + fcm.DEFER_MAX_S * 0.99)
    assert not computer._defer_housekeeping(50.0 + fcm.DEFER_MAX_S * 1.01)
    # AND with nothing waiting it runs at once
    waiting[0] = False
    assert not computer._defer_housekeeping(50.001)


def test_lockstep_never_defers_housekeeping(computer, monkeypatch):
    # GIVEN a lockstep flight computer with a frame waiting
    computer.settings = LinkSettings(realtime=False)
    computer._last_housekeeping = 50.0
    monkeypatch.setattr(computer, "_frame_waiting", lambda: True)
    # THEN its housekeeping is never put off (lockstep turns stay as they were)
    assert not computer._defer_housekeeping(50.0)


def test_a_datagram_on_the_plant_link_counts_as_a_frame_waiting(computer):
    # GIVEN nothing sent: no frame is waiting
    assert not computer._frame_waiting()
    # WHEN a datagram reaches the plant link's socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(b"x", computer.plant.address)
        assert select.select([computer.plant], [], [], WAIT_S)[0]
    # THEN it is seen as waiting (without being read)
    assert computer._frame_waiting() and computer._frame_waiting()


def test_the_run_freezes_the_start_up_heap_before_the_first_turn(computer, monkeypatch):
    # GIVEN nothing frozen, and a run told to stop at its first turn
    gc.unfreeze()
    turns = []
    monkeypatch.setattr(computer, "_drain", lambda: turns.append("drain"))
    try:
        # WHEN it runs
        computer.run(stop=lambda: True)
        # THEN the heap it started with is in the permanent generation, and no turn ran
        assert gc.get_freeze_count() > 0 and turns == []
    finally:
        gc.unfreeze()


def _plant_socket() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((LOOPBACK, 0))
    return sock


def _pointed_at(plant: socket.socket, **settings) -> FlightComputer:
    """A flight computer of the shipped config whose plant link goes to ``plant``."""
    config = load_autopilot_config()
    return FlightComputer(
        flight_law(config),
        initial_flight_state(config.estimator),
        LinkSettings(plant_address=plant.getsockname(), gcs_bind=(LOOPBACK, 0), **settings),
        np.array(config.tsmc.packed[ct.GN_LIMIT]),
    )


@pytest.mark.parametrize("realtime", [False, True])
def test_with_wait_arm_the_plant_hears_nothing_until_a_ground_station_arms(realtime):
    # GIVEN a flight computer started with --wait-arm, pointed at a plant socket
    plant = _plant_socket()
    fc = _pointed_at(plant, realtime=realtime, wait_arm=True)
    try:
        # WHEN it opens, and its housekeeping passes a heartbeat's second and a latency probe
        fc._open_plant_link()
        fc._next_second = fc._next_timesync = 0.0
        fc._housekeeping()
        # THEN it has sent nothing on the plant link (the plant's clock has not started)
        assert fc.plant.counters.sent == 0 and not fc.plant_link_open
        # WHEN a ground station arms
        fc._on_gcs(
            stock.MAVLink_command_long_message(
                1, 1, stock.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
            )
        )
        fc._open_plant_link()
        # THEN its first word to the plant goes out: a heartbeat from system 1, component 1
        assert select.select([plant], [], [], WAIT_S)[0]
        (msg,) = stock.MAVLink(None).parse_buffer(plant.recv(65535))
        assert msg.get_type() == "HEARTBEAT"
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (1, 1)
        assert fc.plant.counters.sent == 1 and fc.plant_link_open
    finally:
        fc.close()
        plant.close()


def test_without_wait_arm_the_plant_is_spoken_to_at_once():
    # GIVEN a flight computer armed from the start (no --wait-arm)
    plant = _plant_socket()
    fc = _pointed_at(plant)
    try:
        # WHEN it opens
        fc._open_plant_link()
        # THEN the plant hears it
        assert select.select([plant], [], [], WAIT_S)[0]
        assert fc.plant_link_open
    finally:
        fc.close()
        plant.close()


def test_the_heap_is_frozen_before_the_first_word_to_the_plant(monkeypatch):
    # GIVEN a flight computer armed from the start, its heap freeze and plant sends recorded
    plant = _plant_socket()
    fc = _pointed_at(plant)
    events = []
    monkeypatch.setattr(fcm, "settle_heap", lambda: events.append("freeze"))
    send = fc.plant.send
    monkeypatch.setattr(fc.plant, "send", lambda msg: events.append(msg.get_type()) or send(msg))
    try:
        # WHEN it runs (and is told to stop at once)
        fc.run(stop=lambda: True)
        # THEN the collection ran before the heartbeat that starts the plant's clock (a
        # collection after it would hold up the first frames of a real-time run)
        assert events == ["freeze", "HEARTBEAT"]
    finally:
        plant.close()
