"""Which plant frames are flown: each time once, resends answered, old frames dropped.

The decision is the compiled one the flight computer and replay make
(``autopilot.mavlink.codec.frame_messages.frame_action``), on the link record's times.
"""

from __future__ import annotations

import numpy as np

from autopilot.flight.lockstep import FrameAction
from autopilot.mavlink import codec
from autopilot.mavlink.codec import frame_messages as fm

#: the compiled codes, by name
ACTIONS = {fm.FLY: FrameAction.FLY, fm.RESEND: FrameAction.RESEND, fm.DROP: FrameAction.DROP}
ACTIONS[fm.REFUSE] = FrameAction.REFUSE
STEP_US = 10_000_000  #: 10 s, the largest plausible step past the newest accepted frame


def frame_action(
    time_us: int, answered_us: int | None, accepted_us: int | None = None
) -> FrameAction:
    """The decision on a frame, after the newest frame answered and the newest accepted."""
    link = fm.new_link(codec.load_dialect(), np.radians([25.0, 21.5, 30.0]), (1, 1, 1, 2))
    k = link[0]
    if answered_us is not None:
        k.has_stepped, k.stepped_us = True, answered_us
    if accepted_us is not None:
        k.has_accepted, k.accepted_us = True, accepted_us
    return ACTIONS[fm.frame_action(time_us, k)]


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


def test_the_first_frame_of_a_run_is_accepted_at_any_time():
    assert frame_action(2**62, None) == FrameAction.FLY
    assert frame_action(0, None, None) == FrameAction.FLY


def test_a_frame_far_ahead_of_the_newest_accepted_one_is_refused():
    # GIVEN frames flown up to 4 ms; WHEN one claims 2^62 us THEN it is refused
    assert frame_action(2**62, 4_000) == FrameAction.REFUSE
    # and the bound is 10 s, inclusive
    assert frame_action(4_000 + STEP_US, 4_000) == FrameAction.FLY
    assert frame_action(4_000 + STEP_US + 1, 4_000) == FrameAction.REFUSE
    # a negative time is never a frame
    assert frame_action(-1, None) == FrameAction.REFUSE


def test_the_step_is_measured_from_the_newest_accepted_frame_not_the_newest_flown():
    # GIVEN a flight computer disarmed for a minute: frames accepted up to 64 s, the last
    # one flown at 4 s; WHEN the next frame comes THEN it flies (it is 4 ms after 64 s)
    assert frame_action(64_004_000, 4_000_000, 64_000_000) == FrameAction.FLY
    assert frame_action(64_000_000 + STEP_US + 1, 4_000_000, 64_000_000) == FrameAction.REFUSE


def test_one_forged_far_future_frame_does_not_wedge_the_loop():
    # GIVEN the plant's frames every 4 ms, and a forged frame at 2^62 among them
    arrivals = [0, 4_000, 2**62, 8_000, 12_000]
    flown, answered_us = [], None
    # WHEN the flight computer decides on each arrival
    for t in arrivals:
        action = frame_action(t, answered_us, answered_us)
        if action == FrameAction.FLY:
            flown.append(t)
            answered_us = t
    # THEN every real frame is flown, the forged one is not
    assert flown == [0, 4_000, 8_000, 12_000]
