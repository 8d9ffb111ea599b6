"""Flow control of a receiving link: how much it reads per loop turn and from whom.

Pure pieces (simulated time is passed in, nothing here reads a clock):

:class:`TokenBucket`
    A per-source rate limit: ``rate`` tokens a second up to ``burst``; a message takes one.
:class:`PeerTable`
    The sources a server answers, bounded: at most ``capacity`` entries, the least recently
    heard one evicted for a newcomer; a peer is live only while heard within ``ttl_s``.
    Each entry carries the source's :class:`TokenBucket`.
:class:`InboundLimits`
    The limits of one endpoint's receive side (budget per turn, datagram size, rates,
    table size, socket buffer), with their ranges checked.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable, Iterator
from dataclasses import dataclass
from typing import Generic, TypeVar

K = TypeVar("K", bound=Hashable)


class TokenBucket:
    """``rate`` tokens per second, at most ``burst`` held; full at ``now_s``.

    Parameters
    ----------
    rate : float
        Tokens added per second, > 0.
    burst : float
        Largest number of tokens held (the largest burst let through), >= 1.
    now_s : float
        Time of creation, s (any monotonic time base).
    """

    __slots__ = ("rate", "burst", "tokens", "_at_s")

    def __init__(self, rate: float, burst: float, now_s: float) -> None:
        if not (rate > 0.0 and burst >= 1.0):
            raise ValueError(f"a token bucket needs rate > 0 and burst >= 1, got {rate}, {burst}")
        self.rate, self.burst = float(rate), float(burst)
        self.tokens = float(burst)
        self._at_s = now_s

    def _refill(self, now_s: float) -> None:
        if now_s > self._at_s:
            self.tokens = min(self.burst, self.tokens + (now_s - self._at_s) * self.rate)
            self._at_s = now_s

    def available(self, now_s: float) -> float:
        """Tokens held at ``now_s`` (a clock stepped back adds none).

        Parameters
        ----------
        now_s : float
            The time now, s (a monotonic clock).

        Returns
        -------
        float
            The tokens held.
        """
        self._refill(now_s)
        return self.tokens

    def take(self, now_s: float, n: float = 1.0) -> bool:
        """Take ``n`` tokens if held at ``now_s``.

        Parameters
        ----------
        now_s : float
            The time now, s (a monotonic clock).
        n : float
            Tokens to take (messages).

        Returns
        -------
        bool
            True if taken; False, and nothing taken, if fewer are held.
        """
        self._refill(now_s)
        if self.tokens >= n:
            self.tokens -= n
            return True
        return False


@dataclass(slots=True)
class PeerEntry:
    """One source of a :class:`PeerTable`."""

    heard_s: float  #: when it was last heard, s
    bucket: TokenBucket  #: its rate limit


class PeerTable(Generic[K]):
    """At most ``capacity`` sources, least recently heard first out.

    Parameters
    ----------
    capacity : int
        Largest number of entries, >= 1.
    ttl_s : float
        A peer is live while heard within this, s.
    rate, burst : float
        Each new entry's :class:`TokenBucket`.
    """

    def __init__(self, capacity: int, ttl_s: float, rate: float, burst: float) -> None:
        if capacity < 1 or not ttl_s > 0.0:
            raise ValueError(
                f"a peer table needs capacity >= 1 and ttl > 0, got {capacity}, {ttl_s}"
            )
        self.capacity, self.ttl_s, self.rate, self.burst = capacity, ttl_s, rate, burst
        self._entries: OrderedDict[K, PeerEntry] = OrderedDict()
        self.evicted = 0  #: entries pushed out by a newcomer

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key: object) -> bool:
        return key in self._entries

    def get(self, key: K) -> PeerEntry | None:
        """The entry of ``key``, or None (a look-up changes nothing).

        Parameters
        ----------
        key : hashable
            The source (e.g. its UDP address).

        Returns
        -------
        PeerEntry or None
            Its entry, if in the table.
        """
        return self._entries.get(key)

    def entry(self, key: K, now_s: float) -> PeerEntry:
        """The entry of ``key``, created (evicting the least recently heard) if new.

        Looking a source up does not make it heard (see :meth:`heard`).

        Parameters
        ----------
        key : hashable
            The source (e.g. its UDP address).
        now_s : float
            The time now, s (a monotonic clock).

        Returns
        -------
        PeerEntry
            The entry found or created.
        """
        found = self._entries.get(key)
        if found is not None:
            return found
        if len(self._entries) >= self.capacity:
            self._entries.popitem(last=False)
            self.evicted += 1
        # A new entry counts as heard now: it must not be the next one out at once.
        created = PeerEntry(now_s, TokenBucket(self.rate, self.burst, now_s))
        self._entries[key] = created
        return created

    def heard(self, key: K, now_s: float) -> None:
        """``key`` was heard at ``now_s``: it becomes the most recent (created if new).

        Parameters
        ----------
        key : hashable
            The source (e.g. its UDP address).
        now_s : float
            The time now, s (a monotonic clock).
        """
        self.entry(key, now_s).heard_s = now_s
        self._entries.move_to_end(key)

    def is_live(self, key: K, now_s: float) -> bool:
        """Whether ``key`` is in the table and was heard within ``ttl_s`` of ``now_s``.

        Parameters
        ----------
        key : hashable
            The source (e.g. its UDP address).
        now_s : float
            The time now, s (a monotonic clock).

        Returns
        -------
        bool
            True if live.
        """
        found = self._entries.get(key)
        return found is not None and now_s - found.heard_s < self.ttl_s

    def live(self, now_s: float) -> Iterator[K]:
        """The live peers, least recently heard first.

        Parameters
        ----------
        now_s : float
            The time now, s (a monotonic clock).

        Returns
        -------
        Iterator
            Their keys.
        """
        return (k for k, e in self._entries.items() if now_s - e.heard_s < self.ttl_s)


@dataclass(frozen=True, slots=True)
class InboundLimits:
    """What one endpoint reads per loop turn and from whom.

    The defaults are those of a point-to-point link (the plant link): a budget per turn
    and a datagram size cap, no per-source rate limit worth the name.
    """

    max_datagrams_per_turn: int = 256  #: datagrams read per receive call, [1, 100000]
    max_turn_s: float = 0.002  #: stop reading after this, s, (0, 1]
    max_datagram_bytes: int = 8192  #: larger datagrams are dropped unparsed, [300, 65507]
    rate_msgs_s: float = 1e6  #: messages per second per source, > 0
    burst_msgs: float = 1e6  #: messages a source may send at once, >= 1
    max_peers: int = 16  #: sources tracked (rate limits, replies), [1, 4096]
    peer_timeout_s: float = 10.0  #: a peer is answered while heard within this, s, > 0
    rcvbuf_bytes: int = 1 << 20  #: SO_RCVBUF asked for, bytes, [4096, 2**27]

    def __post_init__(self) -> None:
        checks = (
            ("max_datagrams_per_turn", 1 <= self.max_datagrams_per_turn <= 100_000),
            ("max_turn_s", 0.0 < self.max_turn_s <= 1.0),
            ("max_datagram_bytes", 300 <= self.max_datagram_bytes <= 65507),
            ("rate_msgs_s", self.rate_msgs_s > 0.0),
            ("burst_msgs", self.burst_msgs >= 1.0),
            ("max_peers", 1 <= self.max_peers <= 4096),
            ("peer_timeout_s", 0.0 < self.peer_timeout_s < float("inf")),
            ("rcvbuf_bytes", 4096 <= self.rcvbuf_bytes <= 1 << 27),
        )
        for name, ok in checks:
            if not ok:
                raise ValueError(f"InboundLimits.{name} out of range: {getattr(self, name)!r}")
