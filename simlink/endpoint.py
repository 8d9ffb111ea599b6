"""A UDP MAVLink 2 endpoint: one socket, one dialect, counters of what it refused.

Transport only: it packs and parses frames and never looks inside a message (the codec
does). A datagram that does not parse, a frame with a bad checksum and a frame from a
system id it does not accept are dropped and counted, never raised.

Messages are packed and parsed by pymavlink. The frames of the plant link go around it:
the process's frame path (below) takes them as bytes, in compiled code.

Two optional protections, both below the parser:

Signing
    Given a key, every frame sent is signed (MAVLink 2 message signing) and every datagram
    received is checked by a :class:`~simlink.signing.SignatureVerifier` *before* it is
    parsed: unsigned, MAVLink 1, wrongly signed, replayed and implausibly timed frames never
    reach the parser, and a sender is heard (becomes a peer) only through a signed frame.
    The key goes to the transmit side only; the parsing side has none (see
    :mod:`simlink.signing` for why).
Pinning
    A :class:`Peer` names the one peer of a point-to-point link: its system id, component
    id and, when known, its address. Without an address the endpoint pairs with the sender
    of the first valid frame from that system and component (the handshake) and from then
    on hears that address only. Everything else is dropped and counted by reason, and
    nothing is ever sent to anyone else. Once the address is known, a datagram from any
    other address is dropped before it is parsed (one ``wrong_address`` per datagram).

Flow control (:class:`~simlink.flow.InboundLimits`), so that no sender can starve the
loop that reads the link: one :meth:`MavlinkEndpoint.receive_from` reads at most a budget
of datagrams and of time, and leaves the rest in the kernel's buffer for the next call; a
datagram larger than the size cap is dropped unread (``oversized``); every source that
sent a valid message has a token bucket in a bounded table of peers (the least recently
heard evicted for a newcomer), and its messages past the bucket are dropped
(``rate_limited``; datagrams from a source whose bucket is empty are dropped unparsed,
``rate_limited_datagrams``). The kernel's own drops (receive buffer full) are read from
``/proc/net/udp`` into the report.

A frame path (:attr:`MavlinkEndpoint.lane`) may take whole datagrams of a pinned link's
peer before the parser does: a process's compiled frame step
(``autopilot/runtime/flight_computer.py``, ``sitl_plant/runtime/server.py``), which sends
what it packs with :meth:`MavlinkEndpoint.send_packed` (signed here on a signed link).
Every transport check above runs first (a signed link's signatures too), and a datagram
the lane leaves goes to the parser as before.
"""

from __future__ import annotations

import argparse
import os
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, fields
from types import ModuleType
from typing import Any

from simlink.flow import InboundLimits, PeerTable
from simlink.signing import SignatureVerifier, advance_timestamp, enable_signing, sign_packed

LOOPBACK = "127.0.0.1"
_NOTICE_PERIOD_S = 1.0  #: at most one refusal notice per address per this, s

Address = tuple[str, int]
#: a frame path: (datagram, sender, read time s) -> messages it took, or None to leave it
Lane = Callable[[bytes, Address, float], int | None]


@dataclass(slots=True)
class LinkCounters:
    """What an endpoint has seen since it opened."""

    datagrams: int = 0  #: datagrams received (read from the socket)
    messages: int = 0  #: valid messages passed on
    malformed: int = 0  #: frames that did not parse or failed their checksum
    foreign: int = 0  #: valid frames from a system id this link does not accept
    wrong_component: int = 0  #: pinned: valid frames from the peer's system, another component
    wrong_address: int = 0  #: pinned: valid frames, or once paired datagrams, from elsewhere
    oversized: int = 0  #: datagrams over the size cap, dropped unparsed
    rate_limited: int = 0  #: valid messages past their source's token bucket, dropped
    rate_limited_datagrams: int = 0  #: datagrams of a source with no token, dropped unparsed
    budget_exhausted: int = 0  #: receive calls that stopped at the budget (data left waiting)
    sent: int = 0  #: messages sent


@dataclass(frozen=True, slots=True)
class Peer:
    """The one peer of a pinned link.

    Attributes
    ----------
    system_id, component_id : int
        Its MAVLink identity.
    address : tuple of (str, int), optional
        Its UDP address; ``None`` pairs with the first sender of a valid frame of that
        identity.
    """

    system_id: int
    component_id: int
    address: Address | None = None


def port_argument(text: str) -> int:
    """Argparse type: a UDP port number, 0 (any free) to 65535.

    Parameters
    ----------
    text : str
        The argument as typed.

    Returns
    -------
    int
        The port.
    """
    if not text.isdigit() or int(text) > 65535:
        raise argparse.ArgumentTypeError(f"must be a port in [0, 65535], got {text!r}")
    return int(text)


def address_argument(text: str) -> Address:
    """Argparse type: ``HOST:PORT`` (an empty host is loopback).

    Parameters
    ----------
    text : str
        The argument as typed.

    Returns
    -------
    tuple of (str, int)
        Host and port.
    """
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or int(port) > 65535:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT (port 0-65535), got {text!r}")
    return host or LOOPBACK, int(port)


def announce_argument(text: str) -> Address | None:
    """Argparse type: ``HOST:PORT`` as :func:`address_argument`, or ``none``.

    Parameters
    ----------
    text : str
        The argument as typed.

    Returns
    -------
    tuple of (str, int) or None
        Host and port; None for ``none``.
    """
    return None if text == "none" else address_argument(text)


def resolve(address: Address) -> Address:
    """``address`` with its host as a dotted IPv4 address (as ``recvfrom`` reports it).

    Parameters
    ----------
    address : tuple of (str, int)
        Host name or address, and UDP port.

    Returns
    -------
    tuple of (str, int)
        The dotted IPv4 address and the port.
    """
    return socket.gethostbyname(address[0]), int(address[1])


class MavlinkEndpoint:
    """UDP socket speaking MAVLink 2 with ``dialect`` (a generated pymavlink module).

    Parameters
    ----------
    dialect : module
        pymavlink dialect module (``MAVLink`` class and message types).
    bind : tuple of (str, int)
        Local address; port 0 picks a free one (see :attr:`address`).
    remote : tuple of (str, int), optional
        Where to send. Without it the endpoint answers every live peer (heard within
        ``limits.peer_timeout_s``; a server), or only its pinned peer.
    system_id, component_id : int
        Our MAVLink identity.
    accept_systems : set of int, optional
        Source system ids to accept; ``None`` accepts any.
    signing_key : bytes, optional
        Sign everything sent and accept only frames signed with this key.
    link_id : int
        Our signing link id (with our identity it names the stream receivers track).
    pin : Peer, optional
        Talk to this peer only (see the module docstring).
    refusal_notice : message, optional
        Signing only: sent unsigned, at most once a second, to an address whose frames were
        refused as unsigned or MAVLink 1, so that a ground station without the key is told
        why it is not answered.
    clock : callable
        Wall clock for signing timestamps, seconds since 1970.
    limits : InboundLimits, optional
        Receive budget, size cap, per-source rate limit, peer table and socket buffer;
        default :class:`~simlink.flow.InboundLimits` (a point-to-point link's).
    monotonic : callable
        Monotonic clock, s: receive budgets, token buckets and peer ages.
    announce : tuple of (str, int), optional
        A server's standing listener: what goes to every live peer goes here too, heard
        from or not (a vehicle sends to a ground station's port, 14550, before the ground
        station has said anything: PX4 SITL's convention, which QGroundControl relies on).
    """

    def __init__(
        self,
        dialect: ModuleType,
        bind: Address,
        remote: Address | None,
        system_id: int,
        component_id: int,
        accept_systems: set[int] | None = None,
        *,
        signing_key: bytes | None = None,
        link_id: int = 0,
        pin: Peer | None = None,
        refusal_notice: Any | None = None,
        clock: Callable[[], float] = time.time,
        limits: InboundLimits | None = None,
        monotonic: Callable[[], float] = time.monotonic,
        announce: Address | None = None,
    ) -> None:
        self._dialect = dialect
        self._announce = resolve(announce) if announce is not None else None
        self._tx = dialect.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._clock = clock
        self.verifier: SignatureVerifier | None = None
        if signing_key is not None:
            enable_signing(self._tx, signing_key, link_id, clock())
            self.verifier = SignatureVerifier(signing_key, clock)
        self._remote = resolve(remote) if remote is not None else None
        self._pin = pin
        self._paired: Address | None = None
        if pin is not None:
            if accept_systems is not None and pin.system_id not in accept_systems:
                raise ValueError(f"pinned system {pin.system_id} is not among {accept_systems}")
            accept_systems = {pin.system_id}
            if pin.address is not None:
                self._paired = resolve(pin.address)
        self._accept = accept_systems
        self._notice = refusal_notice
        self._noticed: dict[Address, float] = {}
        self.limits = limits if limits is not None else InboundLimits()
        self._monotonic = monotonic
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, self.limits.rcvbuf_bytes)
        #: the receive buffer the kernel granted, bytes (Linux doubles the request, up to
        #: net.core.rmem_max)
        self.rcvbuf_bytes = self._sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        self._sock.bind(bind)
        self._sock.setblocking(False)
        self._rx = self._new_parser()
        lim = self.limits
        self._peers: PeerTable[Address] = PeerTable(
            lim.max_peers, lim.peer_timeout_s, lim.rate_msgs_s, lim.burst_msgs
        )
        self.counters = LinkCounters()
        self._drops_at_close: int | None = None
        #: asked first with each datagram of the paired peer on an unsigned pinned link,
        #: while no parsed message of the same read waits to be handed back (the order of
        #: the peer's datagrams is kept); see the module docstring
        self.lane: Lane | None = None

    @property
    def address(self) -> Address:
        """The bound local address."""
        host, port = self._sock.getsockname()[:2]
        return host, port

    @property
    def signed(self) -> bool:
        """True if the link signs and verifies."""
        return self.verifier is not None

    @property
    def paired(self) -> Address | None:
        """Pinned: the peer's address once known (given, or learnt at the handshake)."""
        return self._paired

    def fileno(self) -> int:
        """Socket descriptor, for ``select``."""
        return self._sock.fileno()

    @property
    def has_peer(self) -> bool:
        """True if there is anyone to send to; pinned: once the peer has been heard from."""
        if self._pin is not None:
            return bool(self._peers)
        return self._remote is not None or self._announce is not None or bool(self._peers)

    def is_live(self, address: Address) -> bool:
        """Whether ``address`` is a peer heard within ``limits.peer_timeout_s``.

        Parameters
        ----------
        address : tuple of (str, int)
            The peer's UDP address.

        Returns
        -------
        bool
            True if live.
        """
        return self._peers.is_live(address, self._monotonic())

    def kernel_drops(self) -> int | None:
        """Datagrams the kernel dropped for this socket (buffer full); None if unknown.

        Read from the ``drops`` column of Linux ``/proc/net/udp``, by the socket's inode;
        after :meth:`close`, the count at closing.
        """
        if self._sock.fileno() < 0:
            return self._drops_at_close
        try:
            inode = str(os.fstat(self._sock.fileno()).st_ino)
            with open("/proc/net/udp", encoding="ascii") as f:
                for line in f:
                    cols = line.split()
                    if len(cols) > 12 and cols[9] == inode:
                        return int(cols[12])
        except (OSError, ValueError):
            return None
        return None

    def report(self) -> dict[str, Any]:
        """The counters, the link's state and the signing verifier's counters.

        Beside :class:`LinkCounters`: ``peers_evicted`` (the peer table's), ``rcvbuf_bytes``
        (granted), ``kernel_drops`` (None where unknown) and ``signing`` (None if unsigned).
        """
        out: dict[str, Any] = {f.name: getattr(self.counters, f.name) for f in fields(LinkCounters)}
        out["peers_evicted"] = self._peers.evicted
        out["rcvbuf_bytes"] = self.rcvbuf_bytes
        out["kernel_drops"] = self.kernel_drops()
        v = self.verifier
        out["signing"] = (
            None if v is None else {f.name: getattr(v.counters, f.name) for f in fields(v.counters)}
        )
        return out

    def send(self, msg: Any, to: Address | None = None) -> bytes:
        """Pack ``msg`` as a MAVLink 2 frame and send it.

        Parameters
        ----------
        msg : message
            A message of the dialect.
        to : tuple of (str, int), optional
            Send to this peer only; default as :meth:`send_many`.

        Returns
        -------
        bytes
            The frame sent (for logs).
        """
        return self.send_many([msg], to)[0]

    def send_many(self, msgs: list[Any], to: Address | None = None) -> list[bytes]:
        """Pack several messages and send them as one datagram (MAVLink frames back to back).

        One datagram per frame group saves a system call and a wake-up of the peer per
        message; MAVLink parsers read any number of frames from one datagram.

        Parameters
        ----------
        msgs : list of message
            Messages of the dialect.
        to : tuple of (str, int), optional
            Send to this peer only (it must be one heard from, or the remote); default:
            the remote, the pinned peer, or every live peer.

        Returns
        -------
        list of bytes
            The frames sent, one per message (for logs).
        """
        if self.verifier is not None:
            advance_timestamp(self._tx, self._clock())
        frames = []
        tx = self._tx
        for msg in msgs:
            frames.append(bytes(msg.pack(tx)))
            tx.seq = (tx.seq + 1) % 256
        self._sendto(b"".join(frames), self._targets(to))
        self.counters.sent += len(frames)
        return frames

    @property
    def next_seq(self) -> int:
        """The sequence number the next frame sent carries."""
        return int(self._tx.seq)

    def send_packed(self, frames: list[bytes], messages: int | None = None) -> list[bytes]:
        """Send frames packed elsewhere (a compiled frame step's) as one datagram.

        Parameters
        ----------
        frames : list of bytes
            MAVLink 2 frames numbered from :attr:`next_seq` on; on a signed link one frame
            per item, each packed with the signed flag and without its signature, which is
            appended here (the link's id, the next signing timestamp, the first 6 bytes of
            SHA-256(key + frame), as pymavlink signs). Unsigned, an item may hold several.
        messages : int, optional
            How many frames they are (default: one per item); the sequence number and the
            sent count advance by as many.

        Returns
        -------
        list of bytes
            The frames as sent (signed), for logs.
        """
        count = len(frames) if messages is None else messages
        if self.verifier is not None:
            if count != len(frames):
                raise ValueError("send_packed: a signed link signs one frame per item")
            advance_timestamp(self._tx, self._clock())
            frames = [sign_packed(self._tx.signing, f) for f in frames]
        self._tx.seq = (self._tx.seq + count) % 256
        self._sendto(b"".join(frames), self._targets(None))
        self.counters.sent += count
        return frames

    def _targets(self, to: Address | None) -> list[Address]:
        if self._pin is not None:
            return [] if self._paired is None else [self._paired]
        if to is not None:
            known = to == self._remote or to == self._announce or to in self._peers
            return [to] if known else []
        if self._remote is not None:
            return [self._remote]
        live = list(self._peers.live(self._monotonic()))
        if self._announce is not None and self._announce not in live:
            live.append(self._announce)
        return live

    def _sendto(self, datagram: bytes, targets: list[Address]) -> None:
        for address in targets:
            try:
                self._sock.sendto(datagram, address)
            except OSError:
                # A peer that went away (ICMP port unreachable) is not our failure.
                pass

    def receive(self, max_datagrams: int | None = None, max_s: float | None = None) -> list[Any]:
        """The valid messages of what :meth:`receive_from` reads, without blocking.

        Parameters
        ----------
        max_datagrams : int, optional
            At most this many datagrams this call (default: the endpoint's budget).
        max_s : float, optional
            At most this long reading, s (default: the endpoint's budget).

        Returns
        -------
        list
            The messages, in arrival order.
        """
        return [msg for msg, _ in self.receive_from(max_datagrams, max_s)]

    def receive_from(
        self, max_datagrams: int | None = None, max_s: float | None = None
    ) -> list[tuple[Any, Address]]:
        """The valid messages waiting, with the address each came from, without blocking.

        Reads until the socket is empty or the budget is spent, whichever comes first; what
        is left stays in the kernel's buffer for the next call.

        Parameters
        ----------
        max_datagrams : int, optional
            Read at most this many datagrams; default ``limits.max_datagrams_per_turn``.
        max_s : float, optional
            Stop reading once this much time has passed (checked between datagrams, so one
            datagram's parse may run past it); default ``limits.max_turn_s``.

        Returns
        -------
        list of (message, address)
            In the order received.
        """
        return [(msg, address) for msg, address, _ in self._read(max_datagrams, max_s)]

    def receive_stamped(
        self, max_datagrams: int | None = None, max_s: float | None = None
    ) -> list[tuple[Any, float]]:
        """The valid messages waiting, each with the time its datagram was read, no blocking.

        As :meth:`receive`, and each message comes with the ``monotonic`` clock read right
        after its datagram left the socket, before it was checked or parsed (a loop timing
        its arrivals this way does not count the parse as lateness).

        Parameters
        ----------
        max_datagrams : int, optional
            At most this many datagrams this call (default: the endpoint's budget).
        max_s : float, optional
            At most this long reading, s (default: the endpoint's budget).

        Returns
        -------
        list of (message, float)
            The messages in arrival order, with their datagram's read time, s.
        """
        return [(msg, read_s) for msg, _, read_s in self._read(max_datagrams, max_s)]

    def _read(
        self, max_datagrams: int | None, max_s: float | None
    ) -> list[tuple[Any, Address, float]]:
        lim = self.limits
        budget = lim.max_datagrams_per_turn if max_datagrams is None else max_datagrams
        clock = self._monotonic
        deadline = clock() + (lim.max_turn_s if max_s is None else max_s)
        cap = lim.max_datagram_bytes
        out: list[tuple[Any, Address, float]] = []
        for _ in range(budget):
            try:
                # One byte over the cap tells an oversized datagram; the kernel discards the
                # rest of it unread.
                data, address = self._sock.recvfrom(cap + 1)
            except (BlockingIOError, InterruptedError):
                return out
            except OSError:
                continue  # an ICMP error queued on the socket; the next datagram may be fine
            read_s = clock()
            self.counters.datagrams += 1
            if len(data) > cap:
                self.counters.oversized += 1
            elif self._paired is not None and address != self._paired:
                self.counters.wrong_address += 1
            elif self._rate_exhausted(address):
                self.counters.rate_limited_datagrams += 1
            elif (
                (data := self._verified(data, address))
                and not out
                and (taken := self._offer_lane(data, address, read_s)) is not None
            ):
                self.counters.messages += taken
                self._peers.heard(address, self._monotonic())
            elif data:
                out.extend((msg, address, read_s) for msg in self._parse(data, address))
            if clock() >= deadline:
                break
        if self._readable():
            self.counters.budget_exhausted += 1
        return out

    def _offer_lane(self, data: bytes, address: Address, read_s: float) -> int | None:
        """The lane's count of messages taken from ``data``; None if it left it (or none)."""
        # (_read has dropped the datagrams of any other address once paired, and a signed
        # link's unverified frames)
        if self.lane is None or self._paired is None:
            return None
        return self.lane(data, address, read_s)

    def _readable(self) -> bool:
        try:
            self._sock.recvfrom(1, socket.MSG_PEEK)
        except (BlockingIOError, InterruptedError):
            return False
        except OSError:
            return True
        return True

    def _rate_exhausted(self, address: Address) -> bool:
        """A known source with no token left (its datagram is not worth parsing)."""
        entry = None if self._pin is not None else self._peers.get(address)
        return entry is not None and entry.bucket.available(self._monotonic()) < 1.0

    def _verified(self, data: bytes, address: Address) -> bytes:
        """A signed link's frames of ``data`` that pass its verifier (all of it unsigned)."""
        if self.verifier is None:
            return data
        before = self._unsigned_refusals()
        data = self.verifier.filter_datagram(data)
        if self._unsigned_refusals() > before:
            self._tell_refused(address)
        return data

    def _parse(self, data: bytes, address: Address) -> list[Any]:
        try:
            msgs = self._rx.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - any parser failure is a malformed datagram
            self.counters.malformed += 1
            self._rx = self._new_parser()
            return []
        if self._rx.buf_len() > 0:
            # A datagram holds whole frames: a partial one left over would eat the next.
            self.counters.malformed += 1
            self._rx = self._new_parser()
        good = []
        now = self._monotonic()
        for msg in msgs:
            kind = msg.get_type()
            if kind == "BAD_DATA" or kind.startswith("UNKNOWN_"):
                self.counters.malformed += 1
            elif self._accept is not None and msg.get_srcSystem() not in self._accept:
                self.counters.foreign += 1
            elif self._pin is not None and msg.get_srcComponent() != self._pin.component_id:
                self.counters.wrong_component += 1
            elif self._pin is not None and self._paired not in (None, address):
                self.counters.wrong_address += 1
            elif self._pin is not None:
                self._paired = address  # the handshake (a no-op once paired)
                good.append(msg)
            elif self._peers.entry(address, now).bucket.take(now):
                good.append(msg)
            else:
                self.counters.rate_limited += 1
        if good:
            self._peers.heard(address, now)
        self.counters.messages += len(good)
        return good

    def _unsigned_refusals(self) -> int:
        assert self.verifier is not None
        return self.verifier.counters.unsigned + self.verifier.counters.mavlink1

    def _tell_refused(self, address: Address) -> None:
        if self._notice is None:
            return
        now = self._monotonic()
        if now - self._noticed.get(address, -_NOTICE_PERIOD_S) < _NOTICE_PERIOD_S:
            return
        if len(self._noticed) > 1024:
            self._noticed.clear()
        self._noticed[address] = now
        plain = self._dialect.MAVLink(None, self._tx.srcSystem, self._tx.srcComponent)
        self._sendto(bytes(self._notice.pack(plain)), [address])

    def _new_parser(self) -> Any:
        # No key here: the verifier, not pymavlink's parser, checks signatures.
        rx = self._dialect.MAVLink(None, self._tx.srcSystem, self._tx.srcComponent)
        rx.robust_parsing = True
        return rx

    def close(self) -> None:
        """Close the socket (idempotent); its kernel drop count is kept for the report."""
        if self._sock.fileno() >= 0:
            self._drops_at_close = self.kernel_drops()
        self._sock.close()
