"""Link fault injection: a UDP proxy that drops, duplicates, delays, reorders and blacks out.

For robustness studies of the SITL pair. ``f16-sitl run --link-faults SPEC`` puts one proxy
between the flight computer and the plant (``--gcs-link-faults SPEC`` another between the
ground station and the flight computer); the processes themselves are unchanged. A spec is
a comma-separated list of ``key=value``::

    drop=0.05,dup=0.01,delay_ms=5-50,reorder=0.05,blackout=3@5,seed=1

- ``drop``, ``dup``, ``reorder``: probability per datagram, in [0, 1];
- ``delay_ms``: a fixed one-way delay ``D`` or a uniform range ``LO-HI``, ms;
- ``blackout``: ``DURATION@START`` in seconds of wall time since the first datagram; every
  datagram in that window is lost, both ways;
- ``seed``: the generator seed (an integer >= 0), so the same spec draws the same faults.

Each datagram is decided independently, in both directions, from one seeded generator, in
arrival order. The proxy counts what it did per direction and writes the counts as JSON
when it stops.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import random
import select
import signal
import socket
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

LOOPBACK = "127.0.0.1"
_MAX_DATAGRAM = 65535


class LinkFaultsError(ValueError):
    """A link-fault spec that cannot be used; the message names the key."""


@dataclass(frozen=True, slots=True)
class LinkFaults:
    """What a fault proxy does to each datagram."""

    drop: float = 0.0  #: probability a datagram is lost, [0, 1]
    dup: float = 0.0  #: probability a datagram is sent twice, [0, 1]
    delay_min_ms: float = 0.0  #: smallest one-way delay, ms, >= 0
    delay_max_ms: float = 0.0  #: largest one-way delay, ms, >= delay_min_ms
    reorder: float = 0.0  #: probability a datagram is held back behind the next one, [0, 1]
    blackout_start_s: float = 0.0  #: start of the blackout after the first datagram, s
    blackout_s: float = 0.0  #: length of the blackout, s (0: none)
    seed: int = 0  #: generator seed, >= 0

    def to_spec(self) -> str:
        """The spec string that parses back to this record."""
        parts = [f"drop={self.drop:g}", f"dup={self.dup:g}", f"reorder={self.reorder:g}"]
        parts.append(f"delay_ms={self.delay_min_ms:g}-{self.delay_max_ms:g}")
        if self.blackout_s > 0:
            parts.append(f"blackout={self.blackout_s:g}@{self.blackout_start_s:g}")
        parts.append(f"seed={self.seed}")
        return ",".join(parts)


def _probability(key: str, text: str) -> float:
    value = _number(key, text)
    if not 0.0 <= value <= 1.0:
        raise LinkFaultsError(f"link faults: '{key}' must be a probability in [0, 1], got {text}")
    return value


def _number(key: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise LinkFaultsError(f"link faults: '{key}' must be a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise LinkFaultsError(f"link faults: '{key}' must be finite and >= 0, got {text}")
    return value


def parse_link_faults(spec: str) -> LinkFaults:
    """Parse ``drop=..,dup=..,delay_ms=LO-HI,reorder=..,blackout=D@T,seed=N``.

    Parameters
    ----------
    spec : str
        The spec; keys may come in any order and each at most once; an empty spec is no
        fault at all.

    Returns
    -------
    LinkFaults
        The parsed record.

    Raises
    ------
    LinkFaultsError
        Naming the key at fault: unknown, repeated, malformed or out of range.
    """
    values: dict[str, object] = {}
    seen: set[str] = set()
    for item in filter(None, (p.strip() for p in spec.split(","))):
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep:
            raise LinkFaultsError(f"link faults: {item!r} is not KEY=VALUE")
        if key in seen:
            raise LinkFaultsError(f"link faults: '{key}' given twice")
        seen.add(key)
        if key in ("drop", "dup", "reorder"):
            values[key] = _probability(key, text)
        elif key == "delay_ms":
            lo, _, hi = text.partition("-")
            lo_ms = _number(key, lo)
            hi_ms = _number(key, hi) if hi else lo_ms
            if hi_ms < lo_ms:
                raise LinkFaultsError(f"link faults: 'delay_ms' range {text} runs backwards")
            values["delay_min_ms"], values["delay_max_ms"] = lo_ms, hi_ms
        elif key == "blackout":
            length, at, start = text.partition("@")
            if not at:
                raise LinkFaultsError(
                    f"link faults: 'blackout' must be DURATION_S@START_S, got {text!r}"
                )
            values["blackout_s"] = _number(key, length)
            values["blackout_start_s"] = _number(key, start)
        elif key == "seed":
            if not text.strip().isdigit():
                raise LinkFaultsError(f"link faults: 'seed' must be an integer >= 0, got {text!r}")
            values["seed"] = int(text)
        else:
            raise LinkFaultsError(
                f"link faults: unknown key '{key}' (drop, dup, delay_ms, reorder, blackout, seed)"
            )
    return LinkFaults(**values)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class Decision:
    """What happens to one datagram."""

    copies: int  #: 0 (lost), 1 or 2 (duplicated)
    delay_s: float  #: one-way delay of each copy, s
    hold: bool  #: held back until the next datagram in the same direction has gone
    blackout: bool = False  #: lost to the blackout window (not to ``drop``)


def decide(faults: LinkFaults, rng: random.Random, since_first_s: float) -> Decision:
    """The fate of one datagram: a pure function of the spec, the generator and the time.

    Parameters
    ----------
    faults : LinkFaults
        The spec.
    rng : random.Random
        The proxy's seeded generator (advanced by exactly four draws).
    since_first_s : float
        Wall time since the proxy's first datagram, s (for the blackout window).

    Returns
    -------
    Decision
        Copies, delay and whether it is held for reordering.
    """
    lost, twice, held, u = rng.random(), rng.random(), rng.random(), rng.random()
    start = faults.blackout_start_s
    if faults.blackout_s > 0 and start <= since_first_s < start + faults.blackout_s:
        return Decision(0, 0.0, False, blackout=True)
    if lost < faults.drop:
        return Decision(0, 0.0, False)
    delay_ms = faults.delay_min_ms + u * (faults.delay_max_ms - faults.delay_min_ms)
    return Decision(2 if twice < faults.dup else 1, delay_ms * 1e-3, held < faults.reorder)


@dataclass(slots=True)
class DirectionCounts:
    """What the proxy did in one direction."""

    received: int = 0
    sent: int = 0
    dropped: int = 0
    blackout_dropped: int = 0
    duplicated: int = 0
    delayed: int = 0
    reordered: int = 0


@dataclass(slots=True)
class ProxyCounts:
    """Both directions: to the server (the plant, or the flight computer) and back."""

    to_server: DirectionCounts = field(default_factory=DirectionCounts)
    to_client: DirectionCounts = field(default_factory=DirectionCounts)


class FaultProxy:
    """A UDP proxy between one client and one server (a shell object: owns two sockets)."""

    def __init__(self, server: tuple[str, int], faults: LinkFaults, host: str = LOOPBACK):
        self.faults, self.server = faults, server
        self.rng = random.Random(faults.seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind((host, 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind((host, 0))
        self.client: tuple[str, int] | None = None
        self.counts = ProxyCounts()
        self._queue: list[tuple[float, int, int, bytes]] = []  # due, seq, direction, data
        self._held: dict[int, bytes | None] = {0: None, 1: None}
        self._seq = 0
        self._first: float | None = None
        self.stopped = False

    @property
    def address(self) -> tuple[str, int]:
        """Where the client sends (the proxy's front port)."""
        host, port = self.front.getsockname()[:2]
        return host, int(port)

    def _deliver(self, direction: int, data: bytes) -> None:
        if direction == 0:
            self.back.sendto(data, self.server)
            self.counts.to_server.sent += 1
        elif self.client is not None:
            self.front.sendto(data, self.client)
            self.counts.to_client.sent += 1

    def _schedule(self, direction: int, data: bytes, delay_s: float, now: float) -> None:
        self._seq += 1
        heapq.heappush(self._queue, (now + delay_s, self._seq, direction, data))

    def _arrive(self, direction: int, data: bytes, now: float) -> None:
        counts = self.counts.to_server if direction == 0 else self.counts.to_client
        counts.received += 1
        if self._first is None:
            self._first = now
        decision = decide(self.faults, self.rng, now - self._first)
        if decision.copies == 0:
            if decision.blackout:
                counts.blackout_dropped += 1
            else:
                counts.dropped += 1
            return
        counts.duplicated += decision.copies == 2
        counts.delayed += decision.delay_s > 0
        held = self._held[direction]
        if decision.hold and held is None:
            self._held[direction] = data
            counts.reordered += 1
            return
        for _ in range(decision.copies):
            self._schedule(direction, data, decision.delay_s, now)
        if held is not None:  # the held datagram goes right behind the one that passed it
            self._held[direction] = None
            self._schedule(direction, held, decision.delay_s, now)

    def serve(self, until: float | None = None) -> None:
        """Forward until :meth:`stop` (or a signal) or the monotonic time ``until``."""
        while not self.stopped and (until is None or time.monotonic() < until):
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, direction, data = heapq.heappop(self._queue)
                self._deliver(direction, data)
            wait = 0.05 if not self._queue else max(0.0, self._queue[0][0] - now)
            ready, _, _ = select.select([self.front, self.back], [], [], wait)
            now = time.monotonic()
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(_MAX_DATAGRAM)
                except OSError:
                    continue
                if sock is self.front:
                    self.client = (addr[0], int(addr[1]))
                    self._arrive(0, data, now)
                elif (addr[0], int(addr[1])) == self.server:
                    self._arrive(1, data, now)

    def stop(self) -> None:
        """Make :meth:`serve` return at its next turn."""
        self.stopped = True

    def close(self) -> None:
        """Close both sockets (idempotent)."""
        self.front.close()
        self.back.close()

    def report(self) -> dict[str, object]:
        """The spec and the counts, for the run folder."""
        return {"spec": self.faults.to_spec(), **asdict(self.counts)}


def main(argv: list[str] | None = None) -> int:
    """``python -m gcs_tools.link_faults --server HOST:PORT --spec SPEC [--report FILE]``."""
    parser = argparse.ArgumentParser(prog="link-faults", description=__doc__.split("\n")[0])
    parser.add_argument("--server", required=True, help="HOST:PORT the proxy forwards to")
    parser.add_argument("--spec", default="", help="the faults (see the module docstring)")
    parser.add_argument("--name", default="LINK-FAULTS", help="name in the ready line")
    parser.add_argument("--report", help="write the counts here as JSON when stopped")
    args = parser.parse_args(argv)
    try:
        faults = parse_link_faults(args.spec)
        host, _, port = args.server.rpartition(":")
        server = (host or LOOPBACK, int(port))
    except (LinkFaultsError, ValueError) as exc:
        print(f"link-faults: {exc}", file=sys.stderr)
        return 2
    proxy = FaultProxy(server, faults)

    def _stop(signum: int, frame: object) -> None:
        proxy.stop()

    signal.signal(signal.SIGINT, _stop)
    signal.signal(signal.SIGTERM, _stop)
    host, port = proxy.address
    print(f"{args.name} READY udp:{host}:{port}", flush=True)
    try:
        proxy.serve()
    finally:
        proxy.close()
        if args.report:
            Path(args.report).write_text(json.dumps(proxy.report(), indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
