"""The shared UDP endpoint on loopback: frames round-trip; bad and foreign ones are counted."""

import select
import socket

import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from simlink.endpoint import LOOPBACK, MavlinkEndpoint

WAIT_S = 5.0  # an upper bound for a loopback datagram, never slept


def _wait_readable(endpoint):
    ready, _, _ = select.select([endpoint], [], [], WAIT_S)
    assert ready, "nothing arrived on loopback"


def _receive(endpoint, count=1):
    got = []
    while len(got) < count:
        _wait_readable(endpoint)
        got.extend(endpoint.receive())
    return got


def _heartbeat():
    return stock.MAVLink_heartbeat_message(
        type=stock.MAV_TYPE_GENERIC,
        autopilot=stock.MAV_AUTOPILOT_INVALID,
        base_mode=0,
        custom_mode=0,
        system_status=stock.MAV_STATE_ACTIVE,
        mavlink_version=3,
    )


@pytest.fixture
def pair():
    """A server (answers whoever spoke) and a client sending to it, ephemeral ports."""
    server = MavlinkEndpoint(stock, (LOOPBACK, 0), None, system_id=1, component_id=1)
    client = MavlinkEndpoint(stock, (LOOPBACK, 0), server.address, system_id=2, component_id=1)
    yield server, client
    server.close()
    client.close()


def test_a_message_round_trips_and_the_server_answers_its_peer(pair):
    server, client = pair
    # GIVEN a server that has heard from no one
    assert not server.has_peer and client.has_peer
    assert server.address[0] == LOOPBACK and server.address[1] != 0
    # WHEN the client sends a heartbeat
    frame = client.send(_heartbeat())
    # THEN it went as one MAVLink 2 frame and arrives from system 2
    assert frame[0] == 0xFD
    (msg,) = _receive(server)
    assert msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 2
    # AND the server now answers the client
    assert server.has_peer
    server.send(_heartbeat())
    (reply,) = _receive(client)
    assert reply.get_srcSystem() == 1
    assert (server.counters.datagrams, server.counters.messages, server.counters.sent) == (1, 1, 1)


def test_send_many_packs_frames_back_to_back_with_increasing_sequence(pair):
    server, client = pair
    frames = client.send_many([_heartbeat(), _heartbeat(), _heartbeat()])
    msgs = _receive(server, 3)
    assert [m.get_seq() for m in msgs] == [0, 1, 2]
    assert server.counters.datagrams == 1  # one datagram
    assert client.counters.sent == 3 and len(frames) == 3


def test_garbage_and_foreign_systems_are_counted_not_raised():
    # GIVEN an endpoint that accepts system 7 only
    ep = MavlinkEndpoint(stock, (LOOPBACK, 0), None, 1, 1, accept_systems={7})
    other = MavlinkEndpoint(stock, (LOOPBACK, 0), ep.address, system_id=2, component_id=1)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        # WHEN a non-MAVLink datagram and a frame from system 2 arrive
        raw.sendto(b"\x00not mavlink", ep.address)
        other.send(_heartbeat())
        while ep.counters.datagrams < 2:
            _wait_readable(ep)
            assert ep.receive() == []
        # THEN neither is passed on; each is counted
        assert ep.counters.messages == 0
        assert ep.counters.foreign == 1
        assert ep.counters.malformed == 1
        assert not ep.has_peer
    finally:
        raw.close()
        other.close()
        ep.close()
