"""A frame whose step raises does not end the flight: the surfaces are held, it is named.

A lockstep flight computer (armed from the start) is handed the plant's datagrams directly,
as its plant endpoint hands them over; one frame's step is made to raise (a stand-in for a
fault in a core). The frame is answered with the surfaces of the step before, the failure
is counted with its frame's time and announced, and the next frame flies as usual.
"""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from autopilot.config import flight_law, load_autopilot_config
from autopilot.control import layout as ct
from autopilot.flight.step import initial_flight_state
from autopilot.runtime.flight_computer import FlightComputer, LinkSettings
from simlink.endpoint import LOOPBACK
from tests.autopilot.mavlink.test_bounds_digestible import FRAME_US, packed
from tests.autopilot.mavlink.test_field_bounds import T_US, plant_sent

FAIL_AT = 20  #: the frame whose step raises


def parsed(answer):
    """The ``HIL_ACTUATOR_CONTROLS`` of an answer's bytes."""
    (msg,) = stock.MAVLink(None).parse_buffer(answer)
    return msg


@pytest.fixture
def computer():
    config = load_autopilot_config()
    settings = LinkSettings(plant_address=(LOOPBACK, 9), gcs_bind=(LOOPBACK, 0))
    fc = FlightComputer(
        flight_law(config),
        initial_flight_state(config.estimator),
        settings,
        np.array(config.tsmc.packed[ct.GN_LIMIT]),
    )
    yield fc
    fc.close()


def test_a_failing_step_holds_the_surfaces_and_the_flight_goes_on(computer, monkeypatch):
    # GIVEN a flight computer whose frame step raises once, at frame FAIL_AT
    answers, notes = [], []
    monkeypatch.setattr(computer, "_send_plant", lambda frame: answers.append(frame))
    monkeypatch.setattr(computer, "_reply", lambda replies, to=None: notes.extend(replies))
    take = computer.onboard.take

    def failing_take(data, mode, seq):
        if len(answers) != FAIL_AT:
            return take(data, mode, seq)
        take(data, None, seq)  # the frame taken, then its step fails
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(computer.onboard, "take", failing_take)
    # WHEN 30 frames arrive
    for k in range(30):
        computer._on_plant_datagram(packed(plant_sent(T_US + FRAME_US * k)), None, 0.0)
        if k == FAIL_AT - 1:
            before = computer.onboard.last_out.command
    # THEN every frame was answered, the failed one with the surfaces of the step before
    assert len(answers) == 30
    failed_us = T_US + FRAME_US * FAIL_AT
    held = computer.onboard.last_out  # (the flight went on: this is the last frame's)
    assert held.command.time_us == T_US + FRAME_US * 29
    assert computer.step_failures == {"ZeroDivisionError: float division by zero": [failed_us]}
    assert computer.report()["step_failures"] == computer.step_failures
    # AND it was announced once, naming the frame's time
    texts = [n.text for n in notes if "step failed" in getattr(n, "text", "")]
    assert texts == [
        f"step failed at {failed_us * 1e-6:.3f} s (ZeroDivisionError: float division by zero)"
    ]
    held_answer, previous = parsed(answers[FAIL_AT]), parsed(answers[FAIL_AT - 1])
    assert held_answer.time_usec == failed_us
    assert list(held_answer.controls) == list(previous.controls)
    assert previous.time_usec == before.time_us


def test_a_refused_plant_field_is_announced_once_with_its_bound(computer, monkeypatch, capsys):
    # GIVEN frames whose accelerometer reads 200 m/s^2 (beyond the 16-g bound) from frame 5
    answers, notes = [], []
    monkeypatch.setattr(computer, "_send_plant", lambda frame: answers.append(frame))
    monkeypatch.setattr(computer, "_reply", lambda replies, to=None: notes.extend(replies))
    for k in range(10):
        messages = plant_sent(T_US + FRAME_US * k)
        if k >= 5:
            messages[-1].zacc = 200.0
        computer._on_plant_datagram(packed(messages), None, 0.0)
    # THEN the refused frames are not flown, counted, and the refusal said once, with the
    # bound from autopilot/mavlink/codec/field_bounds.py
    assert len(answers) == 5
    assert computer.onboard.refused["HIL_SENSOR.zacc"] == 5
    texts = [n.text for n in notes if "refused" in getattr(n, "text", "")]
    assert texts == ["plant HIL_SENSOR.zacc refused after 4.016 s"]  # the last flown frame
    err = capsys.readouterr().err
    assert err.count("HIL_SENSOR.zacc outside its bound [-160, 160] m/s^2 refused") == 1
