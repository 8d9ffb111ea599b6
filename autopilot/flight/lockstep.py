"""Which plant frames to fly: each ``time_usec`` once, in order.

In lockstep the plant resends a frame whose answer it has not received after a short
timeout. The flight computer must answer the resend from its cache, never fly the frame
twice (the estimator and the controller would advance one step too many), and must drop
a frame older than the newest it flew. Log replay makes the same decision on the
recorded frames.
"""

from __future__ import annotations

from enum import Enum


class FrameAction(Enum):
    """What to do with an arriving sensor frame."""

    FLY = "fly"  #: a new frame: fly it
    RESEND = "resend"  #: the frame answered last, again: resend the cached answer
    DROP = "drop"  #: older than the frame answered last: ignore it


def frame_action(time_us: int, answered_us: int | None) -> FrameAction:
    """Decide on a sensor frame from its time and the time of the frame answered last.

    Parameters
    ----------
    time_us : int
        The arriving frame's ``time_usec``, us.
    answered_us : int or None
        ``time_usec`` of the newest frame flown (and answered), us; None before any.

    Returns
    -------
    FrameAction
        FLY for a frame newer than ``answered_us`` (or the first), RESEND for the same
        time, DROP for an older one.
    """
    if answered_us is None or time_us > answered_us:
        return FrameAction.FLY
    return FrameAction.RESEND if time_us == answered_us else FrameAction.DROP
