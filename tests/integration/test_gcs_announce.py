"""A stock ground station's convention: the vehicle sends to the ground station's port first.

PX4 SITL sends its MAVLink telemetry to UDP 14550 on the ground station's host before the
ground station has said a word; QGroundControl binds 14550, waits, and answers from there
(PX4 user guide, "Simulation: ports"; QGroundControl's default UDP link). Here a plain
socket stands in for it on an ephemeral port (``--gcs-announce HOST:PORT``): it hears the
vehicle's heartbeat and telemetry without sending anything, then its own requests are
answered at that port like any ground station's.
"""

from __future__ import annotations

import pytest
from sitl_helpers import RawPeer, is_type

pytestmark = pytest.mark.integration


def test_the_vehicle_announces_itself_to_a_silent_ground_station_port(sitl_pair):
    # GIVEN a ground-station socket that has not sent anything, named by --gcs-announce
    peer = RawPeer(("127.0.0.1", 9))  # (its address to send to is set below)
    try:
        pair = sitl_pair(link=False, signed=False, announce=peer.sock.getsockname()[:2])
        peer.address = pair.gcs_address
        # WHEN it only listens THEN the vehicle's heartbeat and attitude reach it
        heartbeat = peer.wait(is_type("HEARTBEAT"))
        assert heartbeat.type == peer.dialect.MAV_TYPE_FIXED_WING
        peer.wait(is_type("ATTITUDE"))
        # AND when it speaks, it is answered at that same port (one peer, not two)
        d = peer.dialect
        peer.send(d.MAVLink_param_request_read_message(1, 1, b"CTL_K2_Q", -1))
        value = peer.wait(is_type("PARAM_VALUE"))
        assert value.param_id == "CTL_K2_Q"
    finally:
        peer.close()
