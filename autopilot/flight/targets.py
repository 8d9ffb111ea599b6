"""The attitude target in force: immediate and time-tagged targets, the envelope check.

A ground station may send a target for now or for a later simulated time (a whole
schedule is uploaded before a lockstep run starts, so the run does not depend on when
the messages happened to arrive). Pure functions of their inputs; the shell and log
replay share them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.messages import AttitudeTarget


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

    A target for now also cancels the targets that were waiting.
    """
    if effective_us is None or effective_us <= now_us:
        return TargetSchedule(target, ())
    pending = tuple(sorted((*sched.pending, (int(effective_us), target)), key=lambda p: p[0]))
    return TargetSchedule(sched.current, pending)


def target_at(sched: TargetSchedule, time_us: int) -> TargetSchedule:
    """The schedule at ``time_us``: every pending target that is due is now in force."""
    current, pending = sched.current, sched.pending
    while pending and pending[0][0] <= time_us:
        current, pending = pending[0][1], pending[1:]
    return TargetSchedule(current, pending)
