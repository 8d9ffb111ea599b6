"""The attitude target in force: the envelope refusal and the time-tagged schedule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.flight.targets import (
    MAX_PENDING_TARGETS,
    TargetSchedule,
    refusal,
    schedule_full,
    schedule_target,
    target_at,
)
from autopilot.messages import AttitudeTarget

ENVELOPE_DEG = (25.0, 10.0, 80.0)  #: |alpha|, |beta|, |phi| limits, deg (configs/autopilot.toml)
ENVELOPE_RAD = tuple(math.radians(v) for v in ENVELOPE_DEG)
AXES = ("alpha", "beta", "phi")


def _target_with(axis: int, value_rad: float) -> AttitudeTarget:
    values = [0.0, 0.0, 0.0]
    values[axis] = value_rad
    return AttitudeTarget(*values)


@pytest.mark.parametrize("axis", range(3), ids=AXES)
@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["positive", "negative"])
def test_a_target_on_the_envelope_boundary_is_accepted(axis, sign):
    # GIVEN a target exactly on the limit of one axis, either side
    target = _target_with(axis, sign * ENVELOPE_RAD[axis])
    # WHEN it is checked THEN it is accepted (the limit is inclusive)
    assert refusal(target, ENVELOPE_RAD) is None


@pytest.mark.parametrize("axis", range(3), ids=AXES)
@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["positive", "negative"])
def test_a_target_one_ulp_beyond_the_boundary_is_refused(axis, sign):
    # GIVEN a target the smallest float step beyond the limit of one axis, either side
    value = math.nextafter(sign * ENVELOPE_RAD[axis], sign * math.inf)
    # WHEN it is checked THEN it is refused, naming the axis
    why = refusal(_target_with(axis, value), ENVELOPE_RAD)
    assert why is not None and why.startswith(AXES[axis])


@pytest.mark.parametrize(
    ("axis", "value_deg", "expected"),
    [
        (0, -30.0, "alpha -30.0 deg outside +-25"),
        (1, -12.5, "beta -12.5 deg outside +-10"),
        (2, -95.0, "phi -95.0 deg outside +-80"),
        (0, 30.0, "alpha 30.0 deg outside +-25"),
        (1, 12.5, "beta 12.5 deg outside +-10"),
        (2, 95.0, "phi 95.0 deg outside +-80"),
    ],
)
def test_an_out_of_range_target_is_refused_with_its_value_and_limit(axis, value_deg, expected):
    # GIVEN a target beyond the envelope on one axis (negative or positive)
    target = _target_with(axis, math.radians(value_deg))
    # WHEN it is checked THEN the reason names the axis, the value and the limit in deg
    assert refusal(target, ENVELOPE_RAD) == expected


@pytest.mark.parametrize("axis", range(3), ids=AXES)
@pytest.mark.parametrize(
    ("value", "shown"), [(math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf")]
)
def test_a_target_that_is_not_finite_is_refused(axis, value, shown):
    # GIVEN a NaN or infinite target on one axis
    why = refusal(_target_with(axis, value), ENVELOPE_RAD)
    # THEN it is refused as not a number, whatever the limit
    assert why == f"{AXES[axis]} is {shown}"


def test_the_first_offending_axis_is_named():
    # GIVEN a target outside on beta and phi
    target = AttitudeTarget(0.0, math.radians(-20.0), math.nan)
    # THEN beta (checked before phi) is named
    assert refusal(target, ENVELOPE_RAD) == "beta -20.0 deg outside +-10"


A = AttitudeTarget(0.1, 0.0, 0.0)
B = AttitudeTarget(0.2, 0.0, 0.3)
C = AttitudeTarget(-0.05, 0.0, 0.0)


def test_a_target_for_now_is_in_force_at_once_and_cancels_the_waiting_ones():
    # GIVEN a schedule with a target waiting for t = 5 s
    sched = schedule_target(TargetSchedule(A, ()), B, 5_000_000, now_us=1_000)
    assert sched == TargetSchedule(A, ((5_000_000, B),))
    # WHEN a target for now arrives (no time, or a time already past)
    for effective_us in (None, 1_000, 0):
        # THEN it is in force and nothing waits any more
        assert schedule_target(sched, C, effective_us, now_us=1_000) == TargetSchedule(C, ())


def test_time_tagged_targets_come_into_force_in_time_order_at_their_time():
    # GIVEN two targets sent out of order for t = 10 s and t = 1 s
    sched = schedule_target(TargetSchedule(), B, 10_000_000, now_us=0)
    sched = schedule_target(sched, A, 1_000_000, now_us=0)
    # THEN none is in force before 1 s, A from 1 s, B from 10 s exactly
    assert target_at(sched, 999_999).current is None
    assert target_at(sched, 1_000_000) == TargetSchedule(A, ((10_000_000, B),))
    assert target_at(sched, 9_999_999).current == A
    assert target_at(sched, 10_000_000) == TargetSchedule(B, ())


def _sorted_insert(pending, time_us, target):
    """The schedule's order by definition: stable sort on the time, newest last."""
    return tuple(sorted((*pending, (time_us, target)), key=lambda p: p[0]))


def test_insertion_keeps_the_order_of_a_stable_sort_with_ties_in_arrival_order():
    # GIVEN 400 targets for later, many at the same times, in a seeded random order
    rng = np.random.default_rng(12)
    times = rng.integers(1_001, 1_060, size=400)
    sched, expected = TargetSchedule(), ()
    # WHEN each is scheduled
    for k, t in enumerate(times):
        target = AttitudeTarget(k * 1e-4, 0.0, 0.0)  # tells equal-time targets apart
        sched = schedule_target(sched, target, int(t), now_us=1_000)
        expected = _sorted_insert(expected, int(t), target)
    # THEN the list is what a stable sort gives: by time, equal times in arrival order
    assert sched.pending == expected


def test_schedule_full_only_for_a_target_for_later_past_the_bound():
    target = AttitudeTarget(0.0, 0.0, 0.0)
    pending = tuple((2_000 + k, target) for k in range(MAX_PENDING_TARGETS))
    full = TargetSchedule(None, pending)
    assert schedule_full(full, 5_000, now_us=1_000)
    assert not schedule_full(full, None, now_us=1_000)  # now: clears the list
    assert not schedule_full(full, 1_000, now_us=1_000)  # its time has come: now
    assert not schedule_full(TargetSchedule(None, pending[:-1]), 5_000, now_us=1_000)
