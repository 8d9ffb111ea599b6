"""Which plant frames are flown: each time once, resends answered, old frames dropped."""

from __future__ import annotations

from autopilot.flight.lockstep import FrameAction, frame_action


def test_the_first_frame_and_every_newer_one_are_flown():
    assert frame_action(0, None) == FrameAction.FLY
    assert frame_action(4_000, 0) == FrameAction.FLY
    assert frame_action(4_001, 4_000) == FrameAction.FLY


def test_the_frame_answered_last_is_a_resend_and_an_older_one_is_dropped():
    assert frame_action(4_000, 4_000) == FrameAction.RESEND
    assert frame_action(3_999, 4_000) == FrameAction.DROP
    assert frame_action(0, 4_000) == FrameAction.DROP


def test_a_lost_answer_is_answered_from_the_cache_and_the_frame_flown_once():
    # GIVEN the plant's lockstep: frames every 4 ms; the answer to t = 8 ms is lost, so the
    # plant sends t = 8 ms twice more before moving on; a late copy of 4 ms arrives too
    arrivals = [0, 4_000, 8_000, 8_000, 8_000, 4_000, 12_000]
    flown: list[int] = []
    resent: list[int] = []
    answered_us = None
    # WHEN the flight computer decides on each arrival
    for t in arrivals:
        action = frame_action(t, answered_us)
        if action == FrameAction.FLY:
            flown.append(t)
            answered_us = t
        elif action == FrameAction.RESEND:
            resent.append(t)
    # THEN every time is flown once, in order, and the two resends are answered from cache
    assert flown == [0, 4_000, 8_000, 12_000]
    assert resent == [8_000, 8_000]
