"""Which plant frames to fly: each ``time_usec`` once, in order.

In lockstep the plant resends a frame whose answer it has not received after a short
timeout. The flight computer must answer the resend from its cache, never fly the frame
twice (the estimator and the controller would advance one step too many), and must drop
a frame older than the newest it flew. A frame far ahead of the newest accepted one is
refused: one forged ``time_usec`` (say 2^62) must not make every real frame "old" and
wedge the loop. Log replay makes the same decision on the recorded frames.
"""

from __future__ import annotations

from enum import Enum

#: Largest step a frame's ``time_usec`` may take past the newest accepted frame, us. The
#: plant steps 4 ms per frame; 10 s covers any pause of a real-time plant, and a restarted
#: plant (time back to 0) is dropped as old anyway.
MAX_FRAME_STEP_US = 10_000_000


class FrameAction(Enum):
    """What to do with an arriving sensor frame."""

    FLY = "fly"  #: a new frame: fly it
    RESEND = "resend"  #: the frame answered last, again: resend the cached answer
    DROP = "drop"  #: older than the frame answered last: ignore it
    REFUSE = "refuse"  #: implausible time (far ahead, or negative): refuse and count it


def frame_action(
    time_us: int,
    answered_us: int | None,
    accepted_us: int | None = None,
    max_step_us: int = MAX_FRAME_STEP_US,
) -> FrameAction:
    """Decide on a sensor frame from its time and the times of the frames before it.

    Parameters
    ----------
    time_us : int
        The arriving frame's ``time_usec``, us.
    answered_us : int or None
        ``time_usec`` of the newest frame flown (and answered), us; None before any.
    accepted_us : int or None, optional
        ``time_usec`` of the newest frame accepted (flown or, while disarmed, only
        seen), us; None: ``answered_us``.
    max_step_us : int, optional
        Largest accepted step past the newest accepted (or answered) frame, us.

    Returns
    -------
    FrameAction
        REFUSE for a negative time or one more than ``max_step_us`` past the newest
        accepted frame (the first frame of a run is accepted at any time >= 0); else FLY
        for a frame newer than ``answered_us`` (or the first), RESEND for the same time,
        DROP for an older one.
    """
    newest_us = accepted_us if accepted_us is not None else answered_us
    if time_us < 0 or (newest_us is not None and time_us - newest_us > max_step_us):
        return FrameAction.REFUSE
    if answered_us is None or time_us > answered_us:
        return FrameAction.FLY
    return FrameAction.RESEND if time_us == answered_us else FrameAction.DROP
