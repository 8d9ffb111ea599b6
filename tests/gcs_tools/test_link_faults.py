"""Link fault injection: the spec, the per-datagram decision, and the proxy on loopback."""

from __future__ import annotations

import math
import random
import socket

import pytest

from gcs_tools.link_faults import (
    FaultProxy,
    LinkFaults,
    LinkFaultsError,
    decide,
    parse_link_faults,
)


def test_a_full_spec_parses_and_prints_back():
    spec = "drop=0.05,dup=0.01,delay_ms=5-50,reorder=0.05,blackout=3@5,seed=7"
    faults = parse_link_faults(spec)
    assert faults == LinkFaults(0.05, 0.01, 5.0, 50.0, 0.05, 5.0, 3.0, 7)
    assert parse_link_faults(faults.to_spec()) == faults
    assert parse_link_faults("delay_ms=40") == LinkFaults(delay_min_ms=40.0, delay_max_ms=40.0)
    assert parse_link_faults("") == LinkFaults()


@pytest.mark.parametrize(
    ("spec", "named"),
    [
        ("drop=1.5", "'drop'"),
        ("dup=-0.1", "'dup'"),
        ("reorder=nan", "'reorder'"),
        ("delay_ms=50-5", "'delay_ms'"),
        ("delay_ms=inf", "'delay_ms'"),
        ("blackout=3", "'blackout'"),
        ("seed=-1", "'seed'"),
        ("seed=1.5", "'seed'"),
        ("loss=0.1", "'loss'"),
        ("drop=0.1,drop=0.2", "'drop'"),
        ("drop", "'drop'"),
    ],
)
def test_a_bad_spec_names_the_key(spec, named):
    with pytest.raises(LinkFaultsError, match=named):
        parse_link_faults(spec)


def test_drop_and_dup_rates_follow_the_spec_within_binomial_bounds():
    # GIVEN 20 000 decisions at drop = 0.2, dup = 0.1, from one seeded generator
    faults, rng, n = LinkFaults(drop=0.2, dup=0.1), random.Random(3), 20_000
    decisions = [decide(faults, rng, 0.0) for _ in range(n)]
    lost = sum(d.copies == 0 for d in decisions)
    doubled = sum(d.copies == 2 for d in decisions)
    # THEN each rate is within 4 standard deviations of its binomial mean
    assert abs(lost - 0.2 * n) < 4 * math.sqrt(n * 0.2 * 0.8)
    kept = n - lost
    assert abs(doubled - 0.1 * kept) < 4 * math.sqrt(kept * 0.1 * 0.9)


def test_the_blackout_window_loses_everything_inside_and_nothing_outside():
    faults, rng = LinkFaults(blackout_start_s=5.0, blackout_s=3.0), random.Random(0)
    for t, lost in [(0.0, False), (4.999, False), (5.0, True), (7.999, True), (8.0, False)]:
        d = decide(faults, rng, t)
        assert (d.copies == 0) == lost and d.blackout == lost, t


def test_delays_lie_in_the_range_and_the_same_seed_draws_the_same_faults():
    faults = parse_link_faults("drop=0.1,dup=0.1,reorder=0.1,delay_ms=5-50,seed=9")
    r1, r2 = random.Random(9), random.Random(9)
    a = [decide(faults, r1, 0.0) for _ in range(500)]
    b = [decide(faults, r2, 0.0) for _ in range(500)]
    assert a == b
    assert all(5e-3 <= d.delay_s <= 50e-3 for d in a if d.copies)


def _echo_server():
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(5.0)
    return sock


def test_the_proxy_duplicates_every_datagram_both_ways_on_loopback():
    # GIVEN a server socket behind a proxy that sends every datagram twice
    server = _echo_server()
    proxy = FaultProxy(server.getsockname(), parse_link_faults("dup=1,seed=1"))
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.bind(("127.0.0.1", 0))
    client.settimeout(5.0)
    try:
        # WHEN the client sends one datagram and the server answers each copy it gets
        client.sendto(b"ping", proxy.address)
        proxy.serve(until=_deadline(0.3))
        got = [server.recvfrom(100) for _ in range(2)]
        assert [g[0] for g in got] == [b"ping", b"ping"]
        server.sendto(b"pong", got[0][1])
        proxy.serve(until=_deadline(0.3))
        # THEN the client gets two copies of the answer, and the counts say so
        assert [client.recv(100) for _ in range(2)] == [b"pong", b"pong"]
        rep = proxy.report()
        assert rep["to_server"]["received"] == 1 and rep["to_server"]["sent"] == 2
        assert rep["to_client"]["duplicated"] == 1 and rep["to_client"]["sent"] == 2
    finally:
        proxy.close()
        server.close()
        client.close()


def _deadline(seconds: float) -> float:
    import time

    return time.monotonic() + seconds
