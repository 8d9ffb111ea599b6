"""Token buckets and the bounded peer table, on simulated time (numbers counted by hand)."""

from __future__ import annotations

import pytest

from simlink.flow import InboundLimits, PeerTable, TokenBucket


def test_a_bucket_lets_a_burst_through_then_the_rate():
    # GIVEN 200 tokens/s, burst 400, full at t = 0
    bucket = TokenBucket(200.0, 400.0, 0.0)
    # WHEN 1000 messages arrive at once
    passed = sum(bucket.take(0.0) for _ in range(1000))
    # THEN the burst passes and nothing more
    assert passed == 400
    # AND 0.1 s later 20 more (200/s x 0.1 s), not 21
    assert sum(bucket.take(0.1) for _ in range(100)) == 20


def test_a_bucket_never_holds_more_than_its_burst_and_ignores_a_clock_stepped_back():
    bucket = TokenBucket(10.0, 5.0, 0.0)
    assert bucket.available(1000.0) == 5.0  # 10 000 tokens' worth of waiting, capped at 5
    assert bucket.take(1000.0, 5.0)
    assert bucket.available(999.0) == 0.0  # back in time: nothing added, nothing lost
    assert bucket.available(1000.5) == pytest.approx(5.0)
    assert not bucket.take(1000.5, 6.0) and bucket.available(1000.5) == pytest.approx(5.0)


@pytest.mark.parametrize("rate, burst", [(0.0, 1.0), (-1.0, 5.0), (1.0, 0.5)])
def test_a_bucket_refuses_a_rate_or_burst_that_lets_nothing_through(rate, burst):
    with pytest.raises(ValueError):
        TokenBucket(rate, burst, 0.0)


def test_the_peer_table_keeps_the_most_recently_heard_and_counts_evictions():
    # GIVEN a table of 3 peers
    table: PeerTable[int] = PeerTable(3, ttl_s=5.0, rate=1.0, burst=1.0)
    for k, t in ((1, 0.0), (2, 1.0), (3, 2.0)):
        table.heard(k, t)
    # WHEN peer 1 is heard again, then 5000 one-shot newcomers speak
    table.heard(1, 3.0)
    for k in range(100, 5100):
        table.heard(k, 4.0)
    # THEN the table holds 3, the newest; each newcomer to the full table evicted one
    assert len(table) == 3
    assert list(table.live(4.0)) == [5097, 5098, 5099]
    assert table.evicted == 5000


def test_a_peer_is_live_only_while_heard_within_its_timeout():
    table: PeerTable[str] = PeerTable(16, ttl_s=5.0, rate=1.0, burst=1.0)
    table.heard("a", 0.0)
    table.heard("b", 3.0)
    assert list(table.live(4.9)) == ["a", "b"]
    assert list(table.live(5.0)) == ["b"] and not table.is_live("a", 5.0)
    assert "a" in table  # still known (its bucket), no longer answered
    table.heard("a", 6.0)
    assert list(table.live(6.0)) == ["b", "a"]
    assert not table.is_live("nobody", 0.0)


def test_a_look_up_does_not_make_a_peer_recent():
    # GIVEN a full table of two, "a" heard before "b"
    table: PeerTable[str] = PeerTable(2, ttl_s=5.0, rate=1.0, burst=1.0)
    table.heard("a", 0.0)
    table.heard("b", 1.0)
    # WHEN "a"'s bucket is looked at (get, entry) and a newcomer speaks
    assert table.get("a") is not None
    table.entry("a", 2.0).bucket.take(2.0)
    table.heard("c", 2.0)
    # THEN "a" was still the least recently heard: it is the one out
    assert "a" not in table and list(table.live(2.0)) == ["b", "c"]


def test_each_peer_has_its_own_bucket():
    table: PeerTable[str] = PeerTable(4, ttl_s=5.0, rate=10.0, burst=2.0)
    a, b = table.entry("a", 0.0).bucket, table.entry("b", 0.0).bucket
    assert [a.take(0.0) for _ in range(3)] == [True, True, False]
    assert b.take(0.0)  # b's bucket is untouched by a's flood


@pytest.mark.parametrize(
    "field, value",
    [
        ("max_datagrams_per_turn", 0),
        ("max_turn_s", 0.0),
        ("max_datagram_bytes", 299),
        ("rate_msgs_s", 0.0),
        ("burst_msgs", 0.5),
        ("max_peers", 0),
        ("peer_timeout_s", float("inf")),
        ("rcvbuf_bytes", 1024),
    ],
)
def test_inbound_limits_refuse_values_out_of_range(field, value):
    with pytest.raises(ValueError, match=field):
        InboundLimits(**{field: value})
