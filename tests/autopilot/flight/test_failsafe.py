"""The failsafe decision: each threshold of each link, the announcements, the target."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from autopilot.flight.failsafe import (
    FailsafeState,
    FailsafeTimes,
    FlightMode,
    LinkTiming,
    engagement_alpha,
    failsafe_target,
    frame_arrived,
    link_mode,
    update_failsafe,
    update_link_timing,
)
from autopilot.flight.gcs_messages import Severity, StatusText
from autopilot.messages import AttitudeTarget

#: the shipped thresholds (configs/autopilot.toml [failsafe])
TIMES = FailsafeTimes(sensor_hold_s=0.5, sensor_wings_level_s=2.0, gcs_hold_s=5.0,
                      gcs_wings_level_s=15.0, frame_age_limit_s=0.1, latency_limit_s=0.02,
                      late_wings_level_s=1.0)  # fmt: skip
NORMAL, HOLD, WINGS_LEVEL = FlightMode.NORMAL, FlightMode.HOLD, FlightMode.WINGS_LEVEL


def _below(threshold_s: float) -> float:
    return math.nextafter(threshold_s, 0.0)


# (threshold, mode just below it, mode at it)
SENSOR_STAGES = [(0.5, NORMAL, HOLD), (2.0, HOLD, WINGS_LEVEL)]
GCS_STAGES = [(5.0, NORMAL, HOLD), (15.0, HOLD, WINGS_LEVEL)]


@pytest.mark.parametrize(("threshold_s", "below", "at"), SENSOR_STAGES, ids=["hold", "wings"])
def test_sensor_frame_age_switches_mode_exactly_at_its_own_thresholds(threshold_s, below, at):
    # GIVEN a ground station heard just now
    # WHEN the last sensor frame is just younger than a sensor threshold, then exactly as old
    just_below, _ = update_failsafe(FailsafeState(), _below(threshold_s), 0.0, TIMES)
    at_it, _ = update_failsafe(FailsafeState(), threshold_s, 0.0, TIMES)
    # THEN the sensor decision is the milder mode below and the stricter one at it
    assert (just_below.sensor_mode, at_it.sensor_mode) == (below, at)
    assert (just_below.gcs_mode, at_it.gcs_mode) == (NORMAL, NORMAL)
    assert at_it.mode == at


@pytest.mark.parametrize(("threshold_s", "below", "at"), GCS_STAGES, ids=["hold", "wings"])
def test_gcs_silence_switches_mode_exactly_at_its_own_thresholds(threshold_s, below, at):
    # GIVEN fresh sensor frames
    # WHEN the ground station is silent just under a GCS threshold, then exactly as long
    just_below, _ = update_failsafe(FailsafeState(), 0.0, _below(threshold_s), TIMES)
    at_it, _ = update_failsafe(FailsafeState(), 0.0, threshold_s, TIMES)
    # THEN the GCS decision is the milder mode below and the stricter one at it
    assert (just_below.gcs_mode, at_it.gcs_mode) == (below, at)
    assert (just_below.sensor_mode, at_it.sensor_mode) == (NORMAL, NORMAL)
    assert at_it.mode == at


def test_no_message_yet_is_no_failsafe():
    # GIVEN neither link heard yet (ages None) THEN both decisions are NORMAL
    state, notes = update_failsafe(FailsafeState(), None, None, TIMES)
    assert state == FailsafeState(NORMAL, NORMAL) and notes == []
    assert link_mode(None, 0.5, 2.0) == NORMAL


def test_the_mode_is_the_stricter_of_the_two_links():
    assert FailsafeState(HOLD, WINGS_LEVEL).mode == WINGS_LEVEL
    assert FailsafeState(WINGS_LEVEL, NORMAL).mode == WINGS_LEVEL
    assert FailsafeState(NORMAL, HOLD).mode == HOLD


def test_each_change_is_announced_once_sensor_link_first():
    # GIVEN both links healthy
    state = FailsafeState()
    # WHEN frames are 0.75 s old and the GCS 6.25 s silent
    state, notes = update_failsafe(state, 0.75, 6.25, TIMES)
    # THEN both holds are announced critically, with the age to 0.1 s
    assert notes == [
        StatusText(Severity.CRITICAL, "sensor frames stale 0.8 s: holding"),
        StatusText(Severity.CRITICAL, "GCS silent 6.2 s: holding last target"),
    ]
    # WHEN nothing changes THEN nothing is announced
    assert update_failsafe(state, 1.0, 7.0, TIMES) == (state, [])
    # WHEN both pass their wings-level thresholds
    state, notes = update_failsafe(state, 2.0, 15.0, TIMES)
    assert notes == [
        StatusText(Severity.CRITICAL, "sensor frames lost: wings level at trim alpha"),
        StatusText(Severity.CRITICAL, "GCS lost: wings level at trim alpha"),
    ]
    # WHEN both come back THEN that is a notice each
    state, notes = update_failsafe(state, 0.0, 0.0, TIMES)
    assert state == FailsafeState()
    assert notes == [
        StatusText(Severity.NOTICE, "sensor frames back"),
        StatusText(Severity.NOTICE, "GCS link back"),
    ]


def test_only_wings_level_imposes_a_target_and_only_once_engaged():
    # GIVEN a trim alpha of 0.05 rad at engagement
    assert failsafe_target(WINGS_LEVEL, 0.05) == AttitudeTarget(0.05, 0.0, 0.0)
    # THEN hold and normal fly the schedule, and before engagement nothing is imposed
    assert failsafe_target(HOLD, 0.05) is None
    assert failsafe_target(NORMAL, 0.05) is None
    assert failsafe_target(WINGS_LEVEL, None) is None


def test_the_wings_level_alpha_is_the_estimate_at_the_first_engaged_step_and_then_kept():
    # GIVEN steps before engagement, the first engaged step (alpha 0.052) and later ones
    kept = None
    for engaged, alpha in [(False, 0.01), (False, 0.02), (True, 0.052), (True, 0.2), (True, -0.1)]:
        kept = engagement_alpha(kept, engaged, alpha)
        # THEN nothing is kept before engagement
        if not engaged:
            assert kept is None
    # AND the first engaged step's estimate is kept, whatever later steps estimate
    assert kept == 0.052


# ------------------------------------------------------------------ lockstep frames, real time
def test_a_lockstep_frame_clears_the_sensor_failsafe_with_one_notice():
    # GIVEN the plant's wall-clock silence has put the sensor failsafe in wings level
    state = FailsafeState(sensor_mode=WINGS_LEVEL)
    # WHEN a frame arrives (lockstep: the plant is the clock, the frame is on time)
    state, notes = frame_arrived(state)
    # THEN the frame is flown NORMAL and the ground station is told once
    assert state.mode == NORMAL
    assert notes == [StatusText(Severity.NOTICE, "sensor frames back")]
    assert frame_arrived(state) == (state, [])


def test_late_link_holds_then_flies_wings_level_then_recovers():
    # GIVEN a 40 ms one-way latency (limit 20 ms) and fresh frames, from t = 10 s
    slow = LinkTiming(frame_age_s=0.0, latency_s=0.040, now_s=10.0)
    # WHEN it is first measured
    state, notes = update_link_timing(FailsafeState(), slow, TIMES)
    # THEN hold, with a warning naming the latency and the limit in ms
    assert state.mode == HOLD
    assert notes == [StatusText(Severity.WARNING, "link latency 40 ms > 20 ms: holding")]
    # WHEN it lasts just under late_wings_level_s (1.0 s), nothing changes
    state, notes = update_link_timing(state, replace(slow, now_s=_below(11.0)), TIMES)
    assert (state.mode, notes) == (HOLD, [])
    # WHEN it has lasted 1.0 s: wings level, critical
    state, notes = update_link_timing(state, replace(slow, now_s=11.0), TIMES)
    assert state.mode == WINGS_LEVEL
    assert [n.severity for n in notes] == [Severity.CRITICAL]
    assert "wings level" in notes[0].text and "1.0 s" in notes[0].text
    assert failsafe_target(state.mode, 0.05) == AttitudeTarget(0.05, 0.0, 0.0)
    # WHEN latency is back to 1 ms: NORMAL, a notice, and the timer starts afresh
    fine = LinkTiming(frame_age_s=0.0, latency_s=0.001, now_s=12.0)
    state, notes = update_link_timing(state, fine, TIMES)
    assert state.mode == NORMAL and state.late_since_s is None
    assert notes == [StatusText(Severity.NOTICE, "link timing back within limits")]


def test_old_frames_hold_at_the_frame_age_limit_not_below():
    # GIVEN latency not measured yet and frames just at the 100 ms limit: still NORMAL
    at_limit = LinkTiming(frame_age_s=0.1, latency_s=None, now_s=0.0)
    assert update_link_timing(FailsafeState(), at_limit, TIMES) == (FailsafeState(), [])
    # WHEN they are 150 ms old: hold, the text naming the frame age
    old = replace(at_limit, frame_age_s=0.15)
    state, notes = update_link_timing(FailsafeState(), old, TIMES)
    assert state.mode == HOLD
    assert notes == [StatusText(Severity.WARNING, "frame age 150 ms > 100 ms: holding")]
