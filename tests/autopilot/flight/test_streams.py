"""The telemetry streams: MAVLink's message interval protocol, decided purely.

References: the message ids are pymavlink's (common.xml and the project's dialect); the
protocol's param 2 meanings (> 0 an interval in us, 0 the default, -1 off) are MAVLink's
(https://mavlink.io/en/services/telemetry.html).
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from autopilot.flight import streams as st
from autopilot.flight.gcs_messages import CommandAck, CommandResult, StreamCommand
from autopilot.mavlink.dialect import load_dialect

SET, REQUEST = 511, 512  # MAV_CMD_SET_MESSAGE_INTERVAL, MAV_CMD_REQUEST_MESSAGE


def test_the_ids_are_the_dialects():
    names = ("ATTITUDE", "ATTITUDE_QUATERNION", "GLOBAL_POSITION_INT", "VFR_HUD",
             "AUTOPILOT_VERSION", "AOA_SSA", "EXTENDED_SYS_STATE", "HOME_POSITION")  # fmt: skip
    for name in names:
        assert getattr(st, name) == getattr(stock, f"MAVLINK_MSG_ID_{name}"), name
    assert st.F16_CONTROLLER_STATUS == load_dialect().MAVLINK_MSG_ID_F16_CONTROLLER_STATUS
    assert (SET, REQUEST) == (stock.MAV_CMD_SET_MESSAGE_INTERVAL, stock.MAV_CMD_REQUEST_MESSAGE)


def test_by_default_the_fast_streams_go_at_the_telemetry_rate_and_the_rest_slower():
    streams = st.new_streams(25.0)
    streams, ids = st.due(streams, 100.0)
    assert ids == sorted(streams.intervals_s)  # nothing sent yet: every stream is due
    streams, ids = st.due(streams, 100.039)
    assert ids == []
    streams, ids = st.due(streams, 100.04)
    assert ids == sorted(st.FAST)
    streams, ids = st.due(streams, 100.2)
    assert st.GLOBAL_POSITION_INT in ids and st.HOME_POSITION not in ids


@pytest.mark.parametrize(
    ("interval_us", "expected_s"),
    [(500_000.0, 0.5), (0.0, 0.2), (-1.0, math.inf), (1.0, st.MIN_INTERVAL_S)],
)
def test_set_message_interval_follows_the_protocol(interval_us, expected_s):
    streams = st.new_streams(25.0)
    request = StreamCommand(SET, float(st.GLOBAL_POSITION_INT), interval_us)
    after, replies, once = st.stream_request(streams, request)
    assert replies == [CommandAck(SET, CommandResult.ACCEPTED)] and once is None
    assert after.intervals_s[st.GLOBAL_POSITION_INT] == expected_s


def test_a_stream_turned_off_is_never_due_and_comes_back_at_its_default():
    streams = st.new_streams(25.0)
    off, _, _ = st.stream_request(streams, StreamCommand(SET, float(st.ATTITUDE), -1.0))
    _, ids = st.due(off, 1e6)
    assert st.ATTITUDE not in ids and st.VFR_HUD in ids
    back, _, _ = st.stream_request(off, StreamCommand(SET, float(st.ATTITUDE), 0.0))
    assert back.intervals_s[st.ATTITUDE] == pytest.approx(1 / 25.0)


@pytest.mark.parametrize(
    "request_",
    [
        StreamCommand(SET, 999.0, 1000.0),  # not one of the streams
        StreamCommand(SET, float(st.ATTITUDE), -5.0),  # not > 0, 0 or -1
        StreamCommand(SET, float(st.ATTITUDE), math.nan),
        StreamCommand(SET, 30.5, 1000.0),  # not an id
        StreamCommand(REQUEST, 999.0, None),
    ],
)
def test_what_is_not_a_stream_or_an_interval_is_denied_and_changes_nothing(request_):
    streams = st.new_streams(25.0)
    after, replies, once = st.stream_request(streams, request_)
    assert replies == [CommandAck(request_.command, CommandResult.DENIED)]
    assert after == streams and once is None


def test_request_message_sends_one_message_once():
    streams = st.new_streams(25.0)
    request = StreamCommand(REQUEST, float(st.AUTOPILOT_VERSION), None)
    after, replies, once = st.stream_request(streams, request)
    assert replies == [CommandAck(REQUEST, CommandResult.ACCEPTED)]
    assert once == st.AUTOPILOT_VERSION and after == streams
