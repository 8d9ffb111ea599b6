"""Which plant frames to fly: each ``time_usec`` once, in order.

In lockstep the plant resends a frame whose answer it has not received after a short
timeout. The flight computer must answer the resend from its cache, never fly the frame
twice (the estimator and the controller would advance one step too many), and must drop
a frame older than the newest it flew. A frame far ahead of the newest accepted one is
refused: one forged ``time_usec`` (say 2^62) must not make every real frame "old" and
wedge the loop. Log replay makes the same decision on the recorded frames.

The decision is compiled with the frame's messages
(:func:`autopilot.mavlink.codec.frame_messages.frame_action`); here are its names.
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
