"""Parameter lists answered one at a time per ground station, paced (simulated time)."""

from __future__ import annotations

from autopilot.runtime.gcs_flow import GcsLinkLimits, ParamListPacer

LIST = list(range(21))  #: one parameter list (21 values)


def test_the_first_list_goes_out_at_once_then_requests_while_it_is_sent_are_coalesced():
    # GIVEN 500 values/s per station, burst one list
    pacer: ParamListPacer[str, int] = ParamListPacer(16, 500.0, 21.0, 15.0)
    # WHEN a station asks for the list
    assert pacer.offer("a", LIST)
    # THEN all 21 go out now, as without pacing
    assert [v for _, v in pacer.due(0.0)] == LIST and not pacer.busy("a")
    # WHEN it asks again at once, and 2000 times more while that list goes out
    assert pacer.offer("a", LIST)
    sent = pacer.due(0.0)
    assert sent == []  # the bucket is empty
    for _ in range(2000):
        assert pacer.busy("a")
        assert not pacer.offer("a", LIST)
    # THEN those 2000 were merged into it, and it takes 21 / 500 s = 42 ms
    assert pacer.coalesced == 2000
    assert len(pacer.due(0.020)) == 10  # 500/s x 20 ms
    assert len(pacer.due(0.042)) == 11 and not pacer.busy("a")


def test_stations_are_paced_separately_and_their_number_is_bounded():
    pacer: ParamListPacer[str, int] = ParamListPacer(2, 500.0, 21.0, 15.0)
    assert pacer.offer("a", LIST) and pacer.offer("b", LIST)
    assert not pacer.offer("c", LIST)  # two lists going out already
    assert pacer.refused == 1
    sent = pacer.due(0.0)
    assert [k for k, _ in sent] == ["a"] * 21 + ["b"] * 21
    assert pacer.report() == {
        "param_lists_coalesced": 0,
        "param_lists_refused": 1,
        "param_lists_pending": 0,
    }


def test_the_section_defaults_give_the_endpoint_its_limits():
    limits = GcsLinkLimits()
    inbound = limits.inbound()
    assert (inbound.rate_msgs_s, inbound.burst_msgs, inbound.max_peers) == (200.0, 400.0, 16)
    assert inbound.max_datagram_bytes == 2048 and inbound.peer_timeout_s == 15.0


def test_the_config_section_is_read_and_a_value_out_of_range_names_its_key():
    import pytest

    from autopilot.config import load_autopilot_config
    from simlink.config import ConfigError

    assert load_autopilot_config().gcs_link == GcsLinkLimits()
    with pytest.raises(ConfigError, match="'gcs_link.max_peers'"):
        load_autopilot_config(overrides={"gcs_link.max_peers": 0})
