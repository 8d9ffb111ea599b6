"""Flow control of the ground-station side: its limits, and paced parameter lists.

:class:`GcsLinkLimits` is the ``[gcs_link]`` section of ``configs/autopilot.toml``: the
receive budget per loop turn, the datagram size cap, the per-source rate limit, the peer
table, the socket buffer (all applied by :class:`simlink.endpoint.MavlinkEndpoint`) and the
pace of parameter lists.

:class:`ParamListPacer` sends one ``PARAM_REQUEST_LIST`` answer at a time per ground station:
a request while that station's list is still going out is coalesced into it (counted),
and the values go out through a token bucket per station, the first list at once. Pure:
the caller passes the time.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Hashable
from dataclasses import dataclass
from typing import Generic, TypeVar

from simlink.flow import InboundLimits, PeerTable

K = TypeVar("K", bound=Hashable)
R = TypeVar("R")


@dataclass(frozen=True, slots=True)
class GcsLinkLimits:
    """The ``[gcs_link]`` section (ranges checked by :mod:`autopilot.config`)."""

    max_datagrams_per_turn: int = 64  #: datagrams read per loop turn
    max_turn_s: float = 0.001  #: s of reading per loop turn
    max_datagram_bytes: int = 2048  #: a larger datagram is dropped unread, bytes
    rate_msgs_s: float = 200.0  #: messages per second per source address
    burst_msgs: float = 400.0  #: messages a source may send at once
    max_peers: int = 16  #: ground stations tracked and answered
    peer_timeout_s: float = 15.0  #: a ground station is answered while heard within this, s
    rcvbuf_bytes: int = 262144  #: SO_RCVBUF asked for, bytes
    param_values_per_s: float = 500.0  #: PARAM_VALUE per second per ground station

    def inbound(self) -> InboundLimits:
        """The endpoint's share of these limits."""
        return InboundLimits(
            max_datagrams_per_turn=self.max_datagrams_per_turn,
            max_turn_s=self.max_turn_s,
            max_datagram_bytes=self.max_datagram_bytes,
            rate_msgs_s=self.rate_msgs_s,
            burst_msgs=self.burst_msgs,
            max_peers=self.max_peers,
            peer_timeout_s=self.peer_timeout_s,
            rcvbuf_bytes=self.rcvbuf_bytes,
        )


class ParamListPacer(Generic[K, R]):
    """Parameter lists being sent, at most one per ground station, paced.

    Parameters
    ----------
    max_lists : int
        Ground stations with a list going out at once; a request past it is refused.
    rate : float
        Values per second per ground station.
    burst : float
        Values a ground station may be sent at once (one whole list: the first request is
        answered in one turn, as without pacing).
    ttl_s : float
        Pace state of a station not asking for this long is forgotten, s.
    """

    def __init__(self, max_lists: int, rate: float, burst: float, ttl_s: float) -> None:
        self.max_lists = max_lists
        self._queues: dict[K, deque[R]] = {}
        self._buckets: PeerTable[K] = PeerTable(max_lists, ttl_s, rate, burst)
        self.coalesced = 0  #: requests merged into a list already going out
        self.refused = 0  #: requests refused: max_lists stations already being answered

    def busy(self, key: K) -> bool:
        """True while ``key``'s list is still going out (a new request is coalesced)."""
        return key in self._queues

    def offer(self, key: K, values: list[R]) -> bool:
        """Queue ``values`` as ``key``'s list; False (counted) if coalesced or refused."""
        if key in self._queues:
            self.coalesced += 1
            return False
        if len(self._queues) >= self.max_lists:
            self.refused += 1
            return False
        self._queues[key] = deque(values)
        return True

    def due(self, now_s: float) -> list[tuple[K, R]]:
        """The values to send now, each with its station, in order; finished lists end."""
        out: list[tuple[K, R]] = []
        for key in list(self._queues):
            queue = self._queues[key]
            bucket = self._buckets.entry(key, now_s).bucket
            self._buckets.heard(key, now_s)
            while queue and bucket.take(now_s):
                out.append((key, queue.popleft()))
            if not queue:
                del self._queues[key]
        return out

    def report(self) -> dict[str, int]:
        """Requests coalesced and refused, lists still going out."""
        return {
            "param_lists_coalesced": self.coalesced,
            "param_lists_refused": self.refused,
            "param_lists_pending": len(self._queues),
        }
