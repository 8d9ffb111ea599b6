"""The attitude target in force: immediate and time-tagged targets, the envelope check.

A ground station may send a target for now or for a later simulated time (a whole
schedule is uploaded before a lockstep run starts, so the run does not depend on when
the messages happened to arrive). Pure functions of their inputs; the shell and log
replay share them.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from autopilot.messages import AttitudeTarget

#: Most targets that may wait for their time at once. A scenario uploads a few dozen; the
#: bound keeps a flood of far-future targets from growing the list (and each insertion)
#: without end: past it a target for later is refused ("target list full").
MAX_PENDING_TARGETS = 1024


@dataclass(frozen=True, slots=True)
class TargetSchedule:
    """The target in force and those waiting for their time."""

    current: AttitudeTarget | None = None  #: in force; None before any target
    pending: tuple[tuple[int, AttitudeTarget], ...] = ()  #: (effective time us, target), sorted


def refusal(target: AttitudeTarget, envelope_rad: tuple[float, float, float]) -> str | None:
    """Why a target is refused (not finite, or outside the envelope), or None.

    Parameters
    ----------
    target : AttitudeTarget
        The requested target.
    envelope_rad : tuple of float
        Largest accepted |alpha|, |beta|, |phi|, rad.

    Returns
    -------
    str or None
        A reason short enough for a STATUSTEXT, or None if accepted.
    """
    for name, value, limit in zip(
        ("alpha", "beta", "phi"),
        (target.alpha_rad, target.beta_rad, target.phi_rad),
        envelope_rad,
        strict=True,
    ):
        if not math.isfinite(value):
            return f"{name} is {value}"
        if abs(value) > limit:
            return f"{name} {math.degrees(value):.1f} deg outside +-{math.degrees(limit):.0f}"
    return None


def schedule_target(
    sched: TargetSchedule, target: AttitudeTarget, effective_us: int | None, now_us: int
) -> TargetSchedule:
    """Add an accepted target: in force now, or at ``effective_us`` if that is later.

    A target for now also cancels the targets that were waiting. A target for later is
    inserted after those waiting for the same or an earlier time (so targets for the same
    time take effect in the order they came, the last one staying in force: the order a
    stable sort by time gives), its place found by bisection; :func:`schedule_full` says
    when the caller should refuse it instead.

    Parameters
    ----------
    sched : TargetSchedule
        The schedule before.
    target : AttitudeTarget
        An accepted target (see :func:`refusal`).
    effective_us : int or None
        Simulated time it takes effect, us; None: now.
    now_us : int
        Simulated time now, us.

    Returns
    -------
    TargetSchedule
        The schedule after.
    """
    if effective_us is None or effective_us <= now_us:
        return TargetSchedule(target, ())
    time_us = int(effective_us)
    at = bisect.bisect_right(sched.pending, time_us, key=lambda p: p[0])
    pending = (*sched.pending[:at], (time_us, target), *sched.pending[at:])
    return TargetSchedule(sched.current, pending)


def schedule_full(sched: TargetSchedule, effective_us: int | None, now_us: int) -> bool:
    """Whether a target for ``effective_us`` would be one pending target too many.

    Parameters
    ----------
    sched : TargetSchedule
        The schedule now.
    effective_us : int or None
        Simulated time the target would take effect, us; None: now.
    now_us : int
        Simulated time now, us.

    Returns
    -------
    bool
        True if the target would wait (it is for later) and :data:`MAX_PENDING_TARGETS`
        already do. A target for now (which clears the list) is never refused.
    """
    later = effective_us is not None and effective_us > now_us
    return later and len(sched.pending) >= MAX_PENDING_TARGETS


def target_at(sched: TargetSchedule, time_us: int) -> TargetSchedule:
    """The schedule at ``time_us``: every pending target that is due is now in force.

    Parameters
    ----------
    sched : TargetSchedule
        The schedule before.
    time_us : int
        Simulated time of the frame about to be flown, us.

    Returns
    -------
    TargetSchedule
        The last due target in force, the later ones still pending.
    """
    current, pending = sched.current, sched.pending
    if not pending or pending[0][0] > time_us:
        return sched  # nothing due (most frames): the schedule as it is
    while pending and pending[0][0] <= time_us:
        current, pending = pending[0][1], pending[1:]
    return TargetSchedule(current, pending)
