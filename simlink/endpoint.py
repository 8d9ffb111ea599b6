"""A UDP MAVLink 2 endpoint: one socket, one dialect, counters of what it refused.

Transport only: it packs and parses frames and never looks inside a message (the codec
does). A datagram that does not parse, a frame with a bad checksum and a frame from a
system id it does not accept are dropped and counted, never raised.
"""

from __future__ import annotations

import socket
import time
from dataclasses import dataclass
from types import ModuleType
from typing import Any

LOOPBACK = "127.0.0.1"
_MAX_DATAGRAM = 65535
_PEER_TTL_S = 10.0


@dataclass(slots=True)
class LinkCounters:
    """What an endpoint has seen since it opened."""

    datagrams: int = 0  #: datagrams received
    messages: int = 0  #: valid messages passed on
    malformed: int = 0  #: frames that did not parse or failed their checksum
    foreign: int = 0  #: valid frames from a system id this link does not accept
    sent: int = 0  #: messages sent


class MavlinkEndpoint:
    """UDP socket speaking MAVLink 2 with ``dialect`` (a generated pymavlink module).

    Parameters
    ----------
    dialect : module
        pymavlink dialect module (``MAVLink`` class and message types).
    bind : tuple of (str, int)
        Local address; port 0 picks a free one (see :attr:`address`).
    remote : tuple of (str, int), optional
        Where to send. Without it the endpoint answers every peer heard from in the last
        10 s (a server).
    system_id, component_id : int
        Our MAVLink identity.
    accept_systems : set of int, optional
        Source system ids to accept; ``None`` accepts any.
    """

    def __init__(
        self,
        dialect: ModuleType,
        bind: tuple[str, int],
        remote: tuple[str, int] | None,
        system_id: int,
        component_id: int,
        accept_systems: set[int] | None = None,
    ) -> None:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self._sock.bind(bind)
        self._sock.setblocking(False)
        self._dialect = dialect
        self._tx = dialect.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._rx = dialect.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._rx.robust_parsing = True
        self._remote = remote
        self._peers: dict[tuple[str, int], float] = {}
        self._accept = accept_systems
        self.counters = LinkCounters()

    @property
    def address(self) -> tuple[str, int]:
        """The bound local address."""
        host, port = self._sock.getsockname()[:2]
        return host, port

    def fileno(self) -> int:
        """Socket descriptor, for ``select``."""
        return self._sock.fileno()

    @property
    def has_peer(self) -> bool:
        """True if there is anyone to send to."""
        return self._remote is not None or bool(self._peers)

    def send(self, msg: Any) -> bytes:
        """Pack ``msg`` as a MAVLink 2 frame and send it; return the frame (for logs)."""
        return self.send_many([msg])[0]

    def send_many(self, msgs: list[Any]) -> list[bytes]:
        """Pack several messages and send them as one datagram (MAVLink frames back to back).

        One datagram per frame group saves a system call and a wake-up of the peer per
        message; MAVLink parsers read any number of frames from one datagram.
        """
        frames = []
        for msg in msgs:
            frames.append(bytes(msg.pack(self._tx)))
            self._tx.seq = (self._tx.seq + 1) % 256
        datagram = b"".join(frames)
        if self._remote is not None:
            targets = [self._remote]
        else:
            now = time.monotonic()
            targets = [a for a, seen in self._peers.items() if now - seen < _PEER_TTL_S]
        for address in targets:
            try:
                self._sock.sendto(datagram, address)
            except OSError:
                # A peer that went away (ICMP port unreachable) is not our failure.
                pass
        self.counters.sent += len(frames)
        return frames

    def receive(self) -> list[Any]:
        """Every valid message waiting on the socket, without blocking."""
        out: list[Any] = []
        while True:
            try:
                data, address = self._sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError:
                continue
            self.counters.datagrams += 1
            out.extend(self._parse(data, address))

    def _parse(self, data: bytes, address: tuple[str, int]) -> list[Any]:
        try:
            msgs = self._rx.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - any parser failure is a malformed datagram
            self.counters.malformed += 1
            self._reset_parser()
            return []
        if self._rx.buf_len() > 0:
            # A datagram holds whole frames: a partial one left over would eat the next.
            self.counters.malformed += 1
            self._reset_parser()
        good = []
        for msg in msgs:
            kind = msg.get_type()
            if kind == "BAD_DATA" or kind.startswith("UNKNOWN_"):
                self.counters.malformed += 1
            elif self._accept is not None and msg.get_srcSystem() not in self._accept:
                self.counters.foreign += 1
            else:
                good.append(msg)
        if good:
            self._peers[address] = time.monotonic()
        self.counters.messages += len(good)
        return good

    def _reset_parser(self) -> None:
        self._rx = self._dialect.MAVLink(None, self._tx.srcSystem, self._tx.srcComponent)
        self._rx.robust_parsing = True

    def close(self) -> None:
        """Close the socket (idempotent)."""
        self._sock.close()
