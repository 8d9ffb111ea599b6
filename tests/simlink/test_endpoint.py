"""The shared UDP endpoint on loopback: frames round-trip; bad and foreign ones are counted.

A pinned endpoint hears one peer only; a signed one only frames signed with its key; a
reply can go to one peer (the ground station that asked).
"""

import select
import socket

import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from simlink.endpoint import LOOPBACK, MavlinkEndpoint, Peer
from simlink.signing import generate_key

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


# --- pinning ------------------------------------------------------------------------------
def _drain(endpoint, datagrams):
    """Receive until ``datagrams`` datagrams in all have arrived; the messages passed on."""
    got = []
    while endpoint.counters.datagrams < datagrams:
        _wait_readable(endpoint)
        got.extend(endpoint.receive_from())
    return got


def test_a_pinned_link_pairs_on_the_first_handshake_and_hears_no_one_else():
    # GIVEN a plant-like endpoint pinned to system 1 component 1, address not given
    ep = MavlinkEndpoint(stock, (LOOPBACK, 0), None, 1, 51, pin=Peer(1, 1))
    first = MavlinkEndpoint(stock, (LOOPBACK, 0), ep.address, system_id=1, component_id=1)
    second = MavlinkEndpoint(stock, (LOOPBACK, 0), ep.address, system_id=1, component_id=1)
    wrong_comp = MavlinkEndpoint(stock, (LOOPBACK, 0), ep.address, system_id=1, component_id=2)
    try:
        assert not ep.has_peer
        # WHEN the first peer says hello, then an impostor with the same identity, then one
        # with another component
        first.send(_heartbeat())
        assert [a for _, a in _drain(ep, 1)] == [first.address]
        second.send(_heartbeat())
        wrong_comp.send(_heartbeat())
        assert _drain(ep, 3) == []
        # THEN the link paired with the first; once paired, a datagram from any other
        # address is refused by its address, unparsed (whatever identity it claims)
        assert ep.has_peer and ep.paired == first.address
        assert (ep.counters.wrong_address, ep.counters.wrong_component) == (2, 0)
        # AND it sends to the first only, even when asked to send elsewhere
        ep.send(_heartbeat(), to=second.address)
        ep.send(_heartbeat())
        assert len(_receive(first, 2)) == 2
        assert select.select([second, wrong_comp], [], [], 0.05)[0] == []
    finally:
        for e in (ep, first, second, wrong_comp):
            e.close()


def test_a_pinned_address_refuses_even_the_first_frame_from_elsewhere():
    # GIVEN an endpoint pinned to a given address (as the launcher pins the plant)
    real = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    real.bind((LOOPBACK, 0))
    ep = MavlinkEndpoint(stock, (LOOPBACK, 0), None, 1, 51, pin=Peer(1, 1, real.getsockname()))
    impostor = MavlinkEndpoint(stock, (LOOPBACK, 0), ep.address, system_id=1, component_id=1)
    try:
        # WHEN an impostor with the right identity speaks first
        impostor.send(_heartbeat())
        assert _drain(ep, 1) == [] and not ep.has_peer
        # THEN it is refused and counted, and the real peer is heard
        real.sendto(bytes(_heartbeat().pack(stock.MAVLink(None, 1, 1))), ep.address)
        assert len(_drain(ep, 2)) == 1 and ep.has_peer
        assert ep.counters.wrong_address == 1
    finally:
        real.close()
        impostor.close()
        ep.close()


# --- signing ------------------------------------------------------------------------------
def test_a_signed_pair_talks_and_unsigned_or_foreign_keys_are_refused_and_counted():
    # GIVEN a signed server and a client with the same key, and one without a key
    key = generate_key()
    notice = stock.MAVLink_statustext_message(4, b"signed link: unsigned frames refused")
    server = MavlinkEndpoint(
        stock, (LOOPBACK, 0), None, 1, 1, signing_key=key, refusal_notice=notice
    )
    good = MavlinkEndpoint(stock, (LOOPBACK, 0), server.address, 255, 190, signing_key=key)
    plain = MavlinkEndpoint(stock, (LOOPBACK, 0), server.address, 254, 190)
    other = MavlinkEndpoint(
        stock, (LOOPBACK, 0), server.address, 253, 190, signing_key=generate_key()
    )
    try:
        # WHEN each sends a heartbeat
        frame = good.send(_heartbeat())
        plain.send(_heartbeat())
        plain.send(_heartbeat())
        other.send(_heartbeat())
        got = _drain(server, 4)
        # THEN only the keyed one is passed on (and it was sent signed)
        assert frame[2] & 0x01 and len(frame) == 12 + 9 + 13
        assert [(m.get_srcSystem(), a) for m, a in got] == [(255, good.address)]
        signing = server.report()["signing"]
        assert (signing["accepted"], signing["unsigned"], signing["bad_signature"]) == (1, 2, 1)
        # AND the unsigned sender is told why, once (a second within the second is not)
        (told,) = _receive(plain)
        assert told.get_type() == "STATUSTEXT" and b"refused" in bytes(told.text, "ascii")
        # AND the server's answers reach the keyed client only, signed
        server.send(_heartbeat())
        (reply,) = _receive(good)
        assert reply.get_srcSystem() == 1
        assert good.report()["signing"]["accepted"] == 1
        assert select.select([plain, other], [], [], 0.05)[0] == []
    finally:
        for e in (server, good, plain, other):
            e.close()


def test_a_reply_goes_to_the_ground_station_that_asked():
    # GIVEN a server heard from by two clients
    server = MavlinkEndpoint(stock, (LOOPBACK, 0), None, 1, 1)
    a = MavlinkEndpoint(stock, (LOOPBACK, 0), server.address, 254, 190)
    b = MavlinkEndpoint(stock, (LOOPBACK, 0), server.address, 255, 190)
    try:
        a.send(_heartbeat())
        b.send(_heartbeat())
        _drain(server, 2)
        # WHEN it answers b alone, then sends to everyone
        server.send(_heartbeat(), to=b.address)
        server.send(_heartbeat())
        # THEN b gets both, a only the broadcast
        assert len(_receive(b, 2)) == 2
        assert len(_receive(a, 1)) == 1
        assert select.select([a], [], [], 0.05)[0] == []
        # AND an address never heard from gets nothing
        server.send(_heartbeat(), to=(LOOPBACK, 9))
        assert server.counters.sent == 3
    finally:
        for e in (server, a, b):
            e.close()
