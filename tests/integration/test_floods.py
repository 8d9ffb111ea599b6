"""Floods cannot starve the control loop: lockstep under each flood is the clean run.

Each flood comes from its own sockets on loopback, sent between polls of the launcher-like
ground station (about 50 rounds a second, so a round of ``n`` datagrams is ``50 n`` a
second), for the whole of a short lockstep run pinned and signed as ``f16-sitl run``
starts it (``--insecure`` where the flood must be valid to be a flood). The actuator stream
must be the clean run's, bit for bit, and the counters must show what was dropped.
Real-time timing under the same floods is ``benchmarks/flood_realtime.py``'s.
"""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest
from sitl_helpers import LOOPBACK, RawPeer, SitlPair
from sitl_runs import actuator_payloads
from test_link_attacks import _fly

pytestmark = pytest.mark.integration

BIG_DATAGRAM = 60_000  #: bytes: a datagram no burst of MAVLink frames can be
MEMORY_GROWTH_MB = 60.0  #: the most either process may grow while flooded


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> dict[int, bytes]:
    """The actuator stream of the clean run (seed 1)."""
    run_dir = tmp_path_factory.mktemp("clean") / "run"
    _fly(run_dir)
    stream = actuator_payloads(run_dir)
    assert len(stream) == 750
    return stream


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise LookupError(f"no VmRSS for pid {pid}")


class _Memory:
    """Resident size of both processes, first and largest seen while flooded, MB."""

    def __init__(self) -> None:
        self.first: dict[str, float] = {}
        self.peak: dict[str, float] = {}

    def sample(self, pair: SitlPair) -> None:
        for name, child in (("plant", pair.plant), ("autopilot", pair.autopilot)):
            try:
                mb = _rss_mb(child.process.pid)
            except (OSError, LookupError):
                continue  # it just ended
            self.first.setdefault(name, mb)
            self.peak[name] = max(self.peak.get(name, 0.0), mb)

    def growth(self) -> dict[str, float]:
        return {k: self.peak[k] - self.first[k] for k in self.first}


class _Flood:
    """One kind of flood: ``per_round`` datagrams to the ground-station port each round."""

    def __init__(self, per_round: int) -> None:
        self.per_round = per_round
        self.sent = 0
        self.memory = _Memory()
        self.peers: list[RawPeer] = []

    def datagrams(self, pair: SitlPair, round_: int) -> list[tuple[bytes, tuple[str, int]]]:
        raise NotImplementedError

    def __call__(self, pair: SitlPair, round_: int) -> None:
        self.memory.sample(pair)
        datagrams = self.datagrams(pair, round_)  # makes the peers on the first round
        sock = self.peers[0].sock
        for data, to in datagrams:
            try:
                sock.sendto(data, to)
            except BlockingIOError:
                continue  # our own send buffer is full: that datagram was not sent
            self.sent += 1

    def close(self) -> None:
        for peer in self.peers:
            peer.close()


class _ParamLists(_Flood):
    """PARAM_REQUEST_LIST, signed with the link's key, from a second ground station."""

    def __init__(self) -> None:
        super().__init__(per_round=40)  # ~2 k/s
        self.frames: list[bytes] = []

    def datagrams(self, pair, round_):
        if not self.peers:
            # System 254: its own signing stream, not the launcher's ground station's.
            self.peers.append(RawPeer(pair.gcs_address, system_id=254, key=pair.signing_key))
        peer = self.peers[0]
        msg = peer.dialect.MAVLink_param_request_list_message(1, 1)
        return [(peer.pack(msg), pair.gcs_address) for _ in range(self.per_round)]


class _Junk(_Flood):
    """Random bytes, 1..300 per datagram, and every 20th a 60 KB datagram."""

    def __init__(self) -> None:
        super().__init__(per_round=400)  # ~20 k/s
        self.rng = np.random.default_rng(20240613)

    def datagrams(self, pair, round_):
        if not self.peers:
            self.peers.append(RawPeer(pair.gcs_address))
        out = []
        for k in range(self.per_round):
            n = BIG_DATAGRAM if k % 20 == 0 else int(self.rng.integers(1, 301))
            out.append((self.rng.integers(0, 256, n, dtype=np.uint8).tobytes(), pair.gcs_address))
        return out


class _Commands(_Flood):
    """COMMAND_LONG MAV_CMD_REQUEST_MESSAGE to the vehicle (answered UNSUPPORTED), unsigned."""

    def __init__(self) -> None:
        super().__init__(per_round=400)  # ~20 k/s

    def datagrams(self, pair, round_):
        if not self.peers:
            self.peers.append(RawPeer(pair.gcs_address, system_id=254))
        peer = self.peers[0]
        d = peer.dialect
        msg = d.MAVLink_command_long_message(1, 1, 512, 0, 33.0, 0, 0, 0, 0, 0, 0)
        return [(peer.pack(msg), pair.gcs_address) for _ in range(self.per_round)]


class _Heartbeats(_Flood):
    """One heartbeat from each of 5000 source ports (a new socket each), 100 a round."""

    TOTAL = 5000

    def __init__(self) -> None:
        super().__init__(per_round=100)
        self.template: RawPeer | None = None
        self.ports: set[int] = set()  #: distinct source ports (the OS may hand one out twice)

    def __call__(self, pair, round_):
        self.memory.sample(pair)
        if self.template is None:
            self.template = RawPeer(pair.gcs_address, system_id=254)
            self.peers.append(self.template)
        d = self.template.dialect
        frame = self.template.pack(
            d.MAVLink_heartbeat_message(d.MAV_TYPE_GCS, d.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3)
        )
        for _ in range(min(self.per_round, self.TOTAL - self.sent)):
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.bind((LOOPBACK, 0))
                self.ports.add(s.getsockname()[1])
                s.sendto(frame, pair.gcs_address)
            self.sent += 1


class _ValidCrcJunk(_Flood):
    """Frames with random payloads and a correct checksum to all three ports, each claiming
    the identity that port listens for; on the ground-station port no message it acts on."""

    ACTED_ON = {"COMMAND_LONG", "COMMAND_INT", "PARAM_SET"}

    def __init__(self) -> None:
        super().__init__(per_round=300)  # ~15 k/s to each port
        self.rng = np.random.default_rng(7)
        self.kinds: list[type] = []

    def _frame(self, peer: RawPeer, system: int, component: int, kinds: list[type]) -> bytes:
        d = peer.dialect
        cls = kinds[int(self.rng.integers(len(kinds)))]
        payload = self.rng.integers(0, 256, cls.unpacker.size, dtype=np.uint8).tobytes()
        msgid = cls.id
        header = bytes([0xFD, len(payload), 0, 0, self.sent % 256, system, component])
        header += msgid.to_bytes(3, "little")
        crc = d.x25crc(header[1:] + payload)
        crc.accumulate(bytes([cls.crc_extra]))
        return header + payload + crc.crc.to_bytes(2, "little")

    def datagrams(self, pair, round_):
        if not self.peers:
            self.peers.append(RawPeer(pair.gcs_address))
            self.kinds = sorted(
                (c for c in self.peers[0].dialect.mavlink_map.values() if c.unpacker.size <= 255),
                key=lambda c: c.id,
            )
        peer = self.peers[0]
        gcs_kinds = [c for c in self.kinds if c.msgname not in self.ACTED_ON]
        fc_plant = (LOOPBACK, pair.autopilot_plant_port)
        out = []
        for _ in range(self.per_round):
            out.append((self._frame(peer, 255, 190, gcs_kinds), pair.gcs_address))
            out.append((self._frame(peer, 1, 1, self.kinds), pair.plant_address))
            out.append((self._frame(peer, 1, 51, self.kinds), fc_plant))
        return out


def _flooded(tmp_path: Path, flood: _Flood, *, sign_gcs: bool = True) -> tuple[SitlPair, dict]:
    try:
        pair = _fly(tmp_path / "run", attack=flood, sign_gcs=sign_gcs)
    finally:
        flood.close()
    return pair, pair.autopilot_report()["gcs_link"]


def _assert_memory_flat(flood: _Flood) -> None:
    growth = flood.memory.growth()
    assert growth and all(g < MEMORY_GROWTH_MB for g in growth.values()), growth


def test_a_param_list_flood_is_coalesced_and_paced(clean, tmp_path):
    # GIVEN a second ground station with the key asking for the parameter list ~2 k/s
    flood = _ParamLists()
    # WHEN the pair flies through it
    pair, gcs = _flooded(tmp_path, flood)
    # THEN the run is the clean one, bit for bit
    assert actuator_payloads(pair.run_dir) == clean
    # AND past its burst the station was rate limited, and the requests it got through
    # while a list was going out were merged into that list
    assert flood.sent > 400
    assert gcs["rate_limited"] + gcs["rate_limited_datagrams"] > 0, gcs
    assert gcs["param_lists_coalesced"] > 0, gcs
    assert gcs["signing"]["replayed"] == 0
    _assert_memory_flat(flood)


@pytest.mark.parametrize("sign_gcs", [True, False], ids=["signed", "insecure"])
def test_a_junk_flood_with_60_kb_datagrams_is_dropped_and_counted(clean, tmp_path, sign_gcs):
    # GIVEN ~20 k random datagrams a second, one in 20 of 60 KB
    flood = _Junk()
    pair, gcs = _flooded(tmp_path, flood, sign_gcs=sign_gcs)
    # THEN the run is the clean one
    assert actuator_payloads(pair.run_dir) == clean
    # AND every 60 KB datagram read was dropped unparsed, the rest refused as junk
    assert gcs["oversized"] > 0, gcs
    refused = gcs["signing"]["malformed"] if sign_gcs else gcs["malformed"]
    assert refused > 0, gcs
    assert gcs["oversized"] <= flood.sent // 20 + 1, gcs
    _assert_memory_flat(flood)


@pytest.mark.parametrize("sign_gcs", [True, False], ids=["unsigned-on-signed", "insecure"])
def test_a_command_flood_is_refused_or_rate_limited(clean, tmp_path, sign_gcs):
    # GIVEN ~20 k COMMAND_LONG a second from one socket, unsigned
    flood = _Commands()
    pair, gcs = _flooded(tmp_path, flood, sign_gcs=sign_gcs)
    # THEN the run is the clean one
    assert actuator_payloads(pair.run_dir) == clean
    # AND the signed link refused them as unsigned; the insecure one let the burst through,
    # then dropped the rest by the source's token bucket
    if sign_gcs:
        assert gcs["signing"]["unsigned"] > 400, gcs
    else:
        assert gcs["rate_limited"] + gcs["rate_limited_datagrams"] > 0, gcs
    assert gcs["kernel_drops"] is not None and gcs["rcvbuf_bytes"] >= 262144, gcs
    _assert_memory_flat(flood)


def test_heartbeats_from_5000_ports_keep_the_peer_table_bounded(clean, tmp_path):
    # GIVEN one heartbeat from each of 5000 source ports, on an insecure link
    flood = _Heartbeats()
    pair, gcs = _flooded(tmp_path, flood, sign_gcs=False)
    # THEN the run is the clean one
    assert actuator_payloads(pair.run_dir) == clean
    # AND the table of 16 evicted one peer per newcomer past it (per distinct source port:
    # a closed socket's port may be handed out again, and is then no newcomer)
    assert flood.sent > 1000
    newcomers = len(flood.ports)
    assert gcs["peers_evicted"] >= newcomers - 16 - gcs["kernel_drops"], (gcs, newcomers)
    _assert_memory_flat(flood)


def test_valid_crc_junk_to_every_port_changes_nothing_and_memory_stays_flat(clean, tmp_path):
    # GIVEN valid-checksum frames of random content to the plant, the flight computer's
    # plant link and its ground-station port (insecure, so they are parsed there)
    flood = _ValidCrcJunk()
    pair, gcs = _flooded(tmp_path, flood, sign_gcs=False)
    # THEN the run is the clean one
    assert actuator_payloads(pair.run_dir) == clean
    # AND the paired plant links refused every datagram from elsewhere by its address
    assert pair.plant_report()["link"]["wrong_address"] > 0
    assert pair.autopilot_report()["plant_link"]["wrong_address"] > 0
    assert gcs["messages"] > 0
    # AND neither process grew
    _assert_memory_flat(flood)
