"""The compiled frame step, part by part and whole, against references outside it.

``frame_step.step_frame`` takes every decision of a flight-computer frame. Its parts are
checked here one by one on hand-made records (the schedule against
``targets.target_at``, the autothrottle against the Python law of
``control/autothrottle.py``, the actuator following and the command guard against their
stated rules), and the whole step on the TSMC engaged on the EKF (``conftest.engaged``),
through its records and through its typed face (``flight_step``, ``fly_frame``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autopilot.control import layout as ct
from autopilot.control.autothrottle import (
    AutothrottleParams,
    AutothrottleState,
    autothrottle_step,
    engage,
)
from autopilot.estimation import layout as el
from autopilot.estimation.packing import pack_frame
from autopilot.flight import frame_step as fs
from autopilot.flight.step import (
    FlightState,
    flight_step,
    fly_frame,
    give_estimate,
    initial_flight_state,
    schedule_of,
    schedule_record,
)
from autopilot.flight.targets import TargetSchedule, target_at
from autopilot.messages import AttitudeTarget

DEG = math.radians
A = AttitudeTarget(DEG(4.0), 0.0, DEG(20.0))
B = AttitudeTarget(DEG(6.0), DEG(1.0), DEG(-10.0))
C = AttitudeTarget(DEG(3.0), 0.0, DEG(35.0))
D = AttitudeTarget(DEG(5.0), DEG(-1.0), 0.0)
E = AttitudeTarget(DEG(2.0), 0.0, DEG(-45.0))
WINGS = AttitudeTarget(DEG(2.6), 0.0, 0.0)  #: a failsafe's wings-level target
FRAME_US = 4000  #: the shipped control step (250 Hz)


def _vec(target: AttitudeTarget) -> np.ndarray:
    return np.array([target.alpha_rad, target.beta_rad, target.phi_rad])


def _ekf_frame(frame) -> np.recarray:
    """The FRAME record of a sensor frame for an initialised EKF, no actuators reported."""
    f = fs.new_record(fs.FRAME)
    f.time_us = frame.time_us
    f.reported = math.nan
    f[0].meas, f[0].present = pack_frame(frame)
    return f


def _unhealthy_frame(time_us: int) -> np.recarray:
    """A FRAME record whose estimate is given whole and unhealthy (the filter waiting)."""
    f = fs.new_record(fs.FRAME)
    f.time_us = time_us
    f.reported = math.nan
    give_estimate(f[0], None)
    return f


def _same(a: np.recarray, b: np.recarray) -> bool:
    """Whether two records hold the same values, field by field, to the bit (NaN too).

    Not ``tobytes`` of the whole: a copy of an aligned record need not copy its padding.
    """
    return all(np.asarray(a[n]).tobytes() == np.asarray(b[n]).tobytes() for n in a.dtype.names)


def _step(memory, schedule, frame, law) -> np.recarray:
    out = fs.new_record(fs.STEP)
    fs.step_frame(memory, schedule, frame, law.record, out)
    return out


def _speed_law(law, ap_config, target_m_s=None):
    """The law with the shipped autothrottle on, the ground station's target set or None."""
    params = dataclasses.replace(ap_config.autothrottle, airspeed_target_m_s=target_m_s)
    return dataclasses.replace(law, autothrottle=params), params


# ---------------------------------------------------------------- records


def test_new_records_are_zeroed_single_records_with_the_named_fields():
    # GIVEN the record types WHEN a record is made THEN it is one zeroed recarray record,
    # its fields read as attributes with the shapes the layouts give
    memory = fs.new_record(fs.memory_dtype(7))
    assert isinstance(memory, np.recarray) and memory.shape == (1,)
    assert memory[0].history.shape == (7, el.N_HIST_COLS)
    assert memory[0].controller.shape == (ct.N_STATE_TSMC,)
    assert not memory[0].engaged and memory[0].throttle_frac == 0.0
    for dtype in (fs.SCHEDULE, fs.FRAME, fs.LAW, fs.STEP):
        r = fs.new_record(dtype)
        assert r.shape == (1,) and isinstance(r, np.recarray)
        assert all(not np.asarray(r[n]).any() for n in dtype.names)


def test_a_flight_step_never_writes_its_input_state(engaged):
    """GIVEN the engaged TSMC's FlightState WHEN flight_step and fly_frame fly frames from it
    THEN the input state's record is byte for byte what it was (a step works on a copy), the
    new state's record is another array and differs (the flight advanced), and the law's
    record is read-only."""
    state = engaged.state
    before = state.memory.copy()
    new, _ = flight_step(state, engaged.frames[engaged.k], engaged.target, engaged.law)
    assert _same(state.memory, before)
    assert new.memory is not state.memory
    assert not _same(new.memory, before)
    # the new state is not written by the next step either
    after_first = new.memory.copy()
    flight_step(new, engaged.frames[engaged.k + 1], None, engaged.law)
    assert _same(new.memory, after_first)
    fly_frame(state, TargetSchedule(A), engaged.frames[engaged.k], engaged.law, (None, None))
    assert _same(state.memory, before)
    assert not engaged.law.record.flags.writeable


def test_step_frame_does_not_write_its_frame_or_law(engaged):
    # GIVEN an EKF frame record and the law WHEN step_frame flies it THEN neither changes
    memory = engaged.state.memory.copy()
    frame = _ekf_frame(engaged.frames[engaged.k])
    frame_before, law_before = frame.copy(), engaged.law.record.copy()
    _step(memory, schedule_record(TargetSchedule(A)), frame, engaged.law)
    assert _same(frame, frame_before)
    assert _same(engaged.law.record, law_before)


# ---------------------------------------------------------------- the schedule


def _mission(t0: int) -> TargetSchedule:
    """A in force; B due at t0 + 8 ms, C then D both at t0 + 16 ms, E at t0 + 40 ms."""
    return TargetSchedule(A, ((t0 + 8000, B), (t0 + 16000, C), (t0 + 16000, D), (t0 + 40000, E)))


def test_schedule_record_round_trips():
    # GIVEN a mission (and an empty schedule) THEN its record gives it back unchanged
    sched = _mission(1_000_000)
    assert schedule_of(schedule_record(sched)) == sched
    assert schedule_of(schedule_record(TargetSchedule())) == TargetSchedule()


def test_due_targets_come_into_force_in_order_the_last_due_stays_later_ones_wait():
    """GIVEN A in force and B, C, D (C and D at the same time), E waiting
    WHEN the schedule is advanced frame by frame (every 4 ms, through each due time exactly)
    THEN after every frame it is ``targets.target_at``'s schedule at that time: B from its
    frame on, D (the last of C and D) from theirs, E from its, the later ones still pending."""
    t0 = 1_000_000
    record, reference = schedule_record(_mission(t0)), _mission(t0)
    expected_current = {0: A, 4000: A, 8000: B, 12000: B, 16000: D, 36000: D, 40000: E}
    for dt in range(0, 48000, FRAME_US):
        fs.advance_schedule(record[0], t0 + dt)
        reference = target_at(reference, t0 + dt)
        assert schedule_of(record) == reference, dt
        if dt in expected_current:
            assert reference.current == expected_current[dt]
    assert reference.pending == () and schedule_of(record).current == E


def test_a_jump_over_several_due_times_leaves_the_last_due_in_force():
    # GIVEN the mission WHEN the first frame flown is after C and D but before E
    t0 = 1_000_000
    record = schedule_record(_mission(t0))
    fs.advance_schedule(record[0], t0 + 20000)
    # THEN D is in force and E waits, as target_at says
    assert schedule_of(record) == target_at(_mission(t0), t0 + 20000)
    assert schedule_of(record) == TargetSchedule(D, ((t0 + 40000, E),))
    # and a frame before anything is due changes nothing
    early = schedule_record(_mission(t0))
    fs.advance_schedule(early[0], t0 + 7999)
    assert schedule_of(early) == _mission(t0)


def test_the_step_flies_the_schedules_target_in_force_every_frame(engaged):
    """GIVEN the engaged TSMC and the mission starting at its next frame
    WHEN 14 frames are flown with fly_frame
    THEN each frame flies target_at's current target at the frame's time and returns its
    schedule."""
    frames = engaged.frames[engaged.k : engaged.k + 14]
    schedule = reference = _mission(frames[0].time_us)
    state = engaged.state
    for frame in frames:
        state, schedule, out = fly_frame(state, schedule, frame, engaged.law, (None, None))
        reference = target_at(reference, frame.time_us)
        assert schedule == reference
        assert out.target == reference.current
    assert schedule.current == E and schedule.pending == ()


# ---------------------------------------------------------------- the hold target


def test_target_flown_override_then_schedule_then_estimated_alpha_wings_level():
    # GIVEN a step output with a healthy estimate of alpha 3.1 deg, phi 12 deg, beta 0.5 deg
    out = fs.new_record(fs.STEP)
    out[0].estimate = np.nan
    out[0].estimate[[el.EST_ALPHA, el.EST_BETA, el.EST_PHI]] = DEG(3.1), DEG(0.5), DEG(12.0)
    out.healthy = True
    frame, sched = fs.new_record(fs.FRAME), fs.new_record(fs.SCHEDULE)
    # WHEN there is no target and no override THEN alpha is held, wings level, no sideslip
    fs.target_flown(sched[0], frame[0], out[0])
    np.testing.assert_array_equal(out[0].target_rad, [DEG(3.1), 0.0, 0.0])
    # WHEN the estimate is unhealthy THEN zeros
    out.healthy = False
    fs.target_flown(sched[0], frame[0], out[0])
    np.testing.assert_array_equal(out[0].target_rad, [0.0, 0.0, 0.0])
    # WHEN the schedule has a target THEN it is flown
    sched.has_target, sched[0].target_rad = True, _vec(B)
    fs.target_flown(sched[0], frame[0], out[0])
    np.testing.assert_array_equal(out[0].target_rad, _vec(B))
    # WHEN there is an override as well THEN the override is flown
    frame.has_override, frame[0].override_rad = True, _vec(WINGS)
    fs.target_flown(sched[0], frame[0], out[0])
    np.testing.assert_array_equal(out[0].target_rad, _vec(WINGS))


def test_without_a_target_the_estimated_alpha_is_held_and_adopted(engaged):
    """GIVEN the engaged TSMC, no target and no override
    WHEN a healthy frame is flown
    THEN the target flown is the estimated alpha with zero sideslip and bank, and the
    schedule adopts it: the next frames fly that same target though the estimate moves."""
    memory = engaged.state.memory.copy()
    schedule = fs.new_record(fs.SCHEDULE)
    first = _step(memory, schedule, _ekf_frame(engaged.frames[engaged.k]), engaged.law)
    assert first.healthy[0]
    held = [first[0].estimate[el.EST_ALPHA], 0.0, 0.0]
    np.testing.assert_array_equal(first[0].target_rad, held)
    assert schedule.has_target[0]
    np.testing.assert_array_equal(schedule[0].target_rad, held)
    alphas = []
    for j in range(1, 6):
        out = _step(memory, schedule, _ekf_frame(engaged.frames[engaged.k + j]), engaged.law)
        np.testing.assert_array_equal(out[0].target_rad, held)
        alphas.append(out[0].estimate[el.EST_ALPHA])
    assert all(a != held[0] for a in alphas)  # the estimate moved; the target did not


def test_an_unhealthy_frame_flies_zeros_and_adopts_nothing(engaged):
    """GIVEN the engaged TSMC, no target WHEN the estimate is unhealthy THEN the target
    flown is zero and the schedule still has none; the next healthy frame's alpha is
    adopted."""
    memory = engaged.state.memory.copy()
    schedule = fs.new_record(fs.SCHEDULE)
    k = engaged.k
    out = _step(memory, schedule, _unhealthy_frame(engaged.frames[k].time_us), engaged.law)
    assert not out.healthy[0]
    np.testing.assert_array_equal(out[0].target_rad, [0.0, 0.0, 0.0])
    assert not schedule.has_target[0]
    out = _step(memory, schedule, _ekf_frame(engaged.frames[k + 1]), engaged.law)
    assert out.healthy[0] and schedule.has_target[0]
    np.testing.assert_array_equal(schedule[0].target_rad, [out[0].estimate[el.EST_ALPHA], 0, 0])


# ---------------------------------------------------------------- the override


def test_an_override_is_flown_never_adopted_and_the_schedule_advances_beneath(engaged):
    """GIVEN the engaged TSMC, no target in force and B due at the 4th frame
    WHEN wings level overrides the first 8 frames, then ends
    THEN the override is flown throughout and never enters the schedule: it has no target
    until B is due, B from then on (on time, underneath the override), and B is flown from
    the first frame after the override."""
    frames = engaged.frames[engaged.k : engaged.k + 12]
    b_due = frames[3].time_us
    schedule = schedule_record(TargetSchedule(None, ((b_due, B),)))
    memory = engaged.state.memory.copy()
    for j, frame in enumerate(frames):
        f = _ekf_frame(frame)
        if j < 8:
            f.has_override, f[0].override_rad = True, _vec(WINGS)
        out = _step(memory, schedule, f, engaged.law)
        assert out.healthy[0]
        flown = WINGS if j < 8 else B
        np.testing.assert_array_equal(out[0].target_rad, _vec(flown))
        assert schedule_of(schedule) == (
            TargetSchedule(None, ((b_due, B),)) if j < 3 else TargetSchedule(B)
        )


def test_after_an_override_of_an_empty_schedule_the_estimated_alpha_is_adopted(engaged):
    # GIVEN no target at all WHEN wings level overrides 3 frames THEN nothing is adopted;
    # the first frame after adopts the estimated alpha of that frame (not the override's)
    frames = engaged.frames[engaged.k : engaged.k + 4]
    schedule = fs.new_record(fs.SCHEDULE)
    memory = engaged.state.memory.copy()
    for frame in frames[:3]:
        f = _ekf_frame(frame)
        f.has_override, f[0].override_rad = True, _vec(WINGS)
        out = _step(memory, schedule, f, engaged.law)
        np.testing.assert_array_equal(out[0].target_rad, _vec(WINGS))
        assert not schedule.has_target[0]
    out = _step(memory, schedule, _ekf_frame(frames[3]), engaged.law)
    alpha = out[0].estimate[el.EST_ALPHA]
    assert alpha != WINGS.alpha_rad
    np.testing.assert_array_equal(schedule[0].target_rad, [alpha, 0.0, 0.0])


# ---------------------------------------------------------------- the actuators followed

REPORTED = np.array([DEG(-2.5), DEG(0.4), DEG(-0.3), 0.31])


def _memory(engaged_: bool) -> np.recarray:
    m = fs.new_record(fs.memory_dtype(4))
    m[0].surfaces_rad = DEG(1.0), DEG(-1.0), DEG(0.5)
    m.throttle_frac, m.held_steps, m.engaged = 0.2, 3, engaged_
    m.speed_engaged = True
    return m


def test_before_engagement_the_onboard_surfaces_and_throttle_follow_the_reported():
    # GIVEN the controller not engaged WHEN the actuators report surfaces and throttle
    m = _memory(False)
    fs.follow_actuators(m[0], REPORTED.copy())
    # THEN the onboard model takes them, the hold count and the autothrottle restart
    np.testing.assert_array_equal(m[0].surfaces_rad, REPORTED[:3])
    assert m.throttle_frac[0] == 0.31 and m.held_steps[0] == 0 and not m.speed_engaged[0]


def test_a_nan_reported_throttle_is_none_the_surfaces_still_follow():
    # GIVEN not engaged WHEN the surfaces are reported but the throttle is NaN (none)
    # THEN the surfaces follow and the throttle held stays
    m = _memory(False)
    reported = REPORTED.copy()
    reported[3] = math.nan
    fs.follow_actuators(m[0], reported)
    np.testing.assert_array_equal(m[0].surfaces_rad, REPORTED[:3])
    assert m.throttle_frac[0] == 0.2


@pytest.mark.parametrize("missing", [0, 1, 2])
def test_a_nan_reported_surface_means_no_report_nothing_changes(missing):
    # GIVEN not engaged WHEN one reported surface is NaN THEN no report: nothing changes
    m = _memory(False)
    before = m.copy()
    reported = REPORTED.copy()
    reported[missing] = math.nan
    fs.follow_actuators(m[0], reported)
    assert _same(m, before)


def test_after_engagement_the_reported_are_not_followed():
    # GIVEN the controller engaged WHEN the actuators report THEN nothing changes
    m = _memory(True)
    before = m.copy()
    fs.follow_actuators(m[0], REPORTED.copy())
    assert _same(m, before)


def test_a_step_before_engagement_holds_the_reported_surfaces_and_throttle(tsmc_law):
    """GIVEN a flight not engaged (filter waiting: unhealthy) at neutral surfaces, throttle 0
    WHEN a frame reports the actuators' positions THEN the command holds the reported
    surfaces and throttle, and the onboard model stays on them."""
    memory = initial_flight_state(tsmc_law.estimator).memory.copy()
    f = _unhealthy_frame(0)
    f[0].reported = REPORTED
    out = _step(memory, fs.new_record(fs.SCHEDULE), f, tsmc_law)
    np.testing.assert_array_equal(out[0].command_rad, REPORTED[:3])
    assert out.throttle_frac[0] == 0.31 and not memory.engaged[0]
    np.testing.assert_array_equal(memory[0].surfaces_rad, REPORTED[:3])


def test_a_step_after_engagement_ignores_the_reported(engaged):
    # GIVEN the engaged TSMC WHEN the same frame is flown with and without a report THEN
    # the outputs and the memories are the same to the byte
    frame = engaged.frames[engaged.k]
    runs = []
    for reported in (None, REPORTED):
        memory = engaged.state.memory.copy()
        f = _ekf_frame(frame)
        if reported is not None:
            f[0].reported = reported
        out = _step(memory, schedule_record(TargetSchedule(A)), f, engaged.law)
        runs.append((memory, out))
    assert _same(runs[0][0], runs[1][0]) and _same(runs[0][1], runs[1][1])


# ---------------------------------------------------------------- the autothrottle

#: Airspeeds flown from 200 m/s: on target, slow, slower, far slow (saturates at 1 and
#: freezes the integral), a NaN and an inf (held), far fast (saturates at 0), then back.
AIRSPEEDS = (
    200.0, 199.0, 197.5, 195.0, 185.0, 185.0, math.nan, 185.0, math.inf, 190.0, 199.0,
    201.0, 203.0, 215.0, 215.0, -math.inf, 220.0, 205.0, 200.5, 200.0,
)  # fmt: skip


def _reference(throttle: float, airspeeds, dt_s: float, params: AutothrottleParams):
    """(throttle, integral) after each step of the Python autothrottle, engaged at the first."""
    state, history = None, []
    for v in airspeeds:
        if state is None:
            state = engage(throttle, v)
        state, u = autothrottle_step(state, v, dt_s, params)
        history.append((u, state.integral_frac))
    return history


@pytest.mark.parametrize("target_m_s", [None, 202.0])
def test_hold_speed_is_the_python_autothrottle(tsmc_law, ap_config, target_m_s):
    """GIVEN the shipped gains (0.08 per m/s, 0.016 per m), engaged at throttle 0.24
    WHEN the kernel's hold_speed and autothrottle_step see the same airspeeds (through both
    saturations, a NaN and infinities), with the engagement airspeed or a target set
    THEN throttle and integral agree to 1e-15 at every step (exactly, as Python)."""
    law, params = _speed_law(tsmc_law, ap_config, target_m_s)
    lr = law.record.copy()  # the parts take one record; a copy keeps the law untouched
    assert (params.kp_per_m_s, params.ki_per_m) == (0.08, 0.016)
    m = fs.new_record(fs.memory_dtype(4))
    m.throttle_frac = 0.24
    expected = _reference(0.24, AIRSPEEDS, law.dt_s, params)
    got = []
    for v in AIRSPEEDS:
        fs.hold_speed(m[0], lr[0], v)
        got.append((float(m.throttle_frac[0]), float(m.speed_integral_frac[0])))
        assert m.speed_engaged[0] and m.speed_engaged_airspeed_m_s[0] == 200.0
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)
    throttles = [u for u, _ in got]
    assert 1.0 in throttles and 0.0 in throttles  # both bounds were reached


def test_hold_speed_by_hand(tsmc_law, ap_config):
    """GIVEN engagement at 200 m/s and throttle 0.24, dt 4 ms
    THEN (hand arithmetic) a first step on target gives 0.24 back; 1 m/s slow gives
    0.24 + 0.08 + 0.016 * 0.004; far slow pins the throttle at 1 with the integral frozen;
    a NaN airspeed flies the integral; far fast pins it at 0, the integral frozen again."""
    law, _ = _speed_law(tsmc_law, ap_config)
    lr = law.record.copy()  # the parts take one record; a copy keeps the law untouched
    assert law.dt_s == 0.004
    m = fs.new_record(fs.memory_dtype(4))
    m.throttle_frac = 0.24
    fs.hold_speed(m[0], lr[0], 200.0)
    assert m.throttle_frac[0] == 0.24 and m.speed_integral_frac[0] == 0.24
    fs.hold_speed(m[0], lr[0], 199.0)
    i1 = 0.24 + 0.016 * 1.0 * 0.004
    assert m.speed_integral_frac[0] == pytest.approx(i1, abs=1e-15)
    assert m.throttle_frac[0] == pytest.approx(i1 + 0.08, abs=1e-15)
    for _ in range(3):  # 15 m/s slow: i + 0.08 * 15 > 1 and the error drives it further out
        fs.hold_speed(m[0], lr[0], 185.0)
        assert m.throttle_frac[0] == 1.0
        assert m.speed_integral_frac[0] == pytest.approx(i1, abs=1e-15)
    fs.hold_speed(m[0], lr[0], math.nan)
    assert m.throttle_frac[0] == pytest.approx(i1, abs=1e-15)
    for _ in range(3):  # 15 m/s fast: i - 0.08 * 15 < 0
        fs.hold_speed(m[0], lr[0], 215.0)
        assert m.throttle_frac[0] == 0.0
        assert m.speed_integral_frac[0] == pytest.approx(i1, abs=1e-15)
    assert m.speed_engaged_airspeed_m_s[0] == 200.0


def test_hold_speed_engages_at_a_throttle_clipped_into_0_1(tsmc_law, ap_config):
    # GIVEN a throttle flown outside 0..1 WHEN the autothrottle engages on target THEN it
    # flies it clipped into 0..1, as autothrottle.engage does
    law, params = _speed_law(tsmc_law, ap_config)
    lr = law.record.copy()  # the parts take one record; a copy keeps the law untouched
    for throttle in (1.3, -0.2):
        m = fs.new_record(fs.memory_dtype(4))
        m.throttle_frac = throttle
        fs.hold_speed(m[0], lr[0], 200.0)
        state, u = autothrottle_step(engage(throttle, 200.0), 200.0, law.dt_s, params)
        assert (m.throttle_frac[0], m.speed_integral_frac[0]) == (u, state.integral_frac)
        assert u == min(max(throttle, 0.0), 1.0)


#: (frames, the ground station's airspeed target) flown in turn: the engagement airspeed,
#: 3 m/s above it (integrating), 25 above (pinned at 1), 30 below (pinned at 0), none again.
SEGMENTS = ((6, None), (8, 3.0), (8, 25.0), (8, -30.0), (10, None))


def test_the_step_flies_the_python_autothrottle(engaged, ap_config):
    """GIVEN the engaged TSMC on the EKF (throttle 0.24) and a law with the autothrottle on
    WHEN 40 frames are flown with the ground station's target changing (none, +3, +25,
    -30 m/s from the engagement airspeed, none)
    THEN at every frame the step's throttle and the integral kept are those of
    autothrottle.engage (at the first frame's throttle and estimated airspeed) and
    autothrottle_step on the estimated airspeed, to 1e-15; the throttle reaches both
    bounds, and while it is pinned the integral does not move."""
    memory = engaged.state.memory.copy()
    assert not memory.speed_engaged[0]
    schedule = schedule_record(TargetSchedule(engaged.target))
    ref: AutothrottleState | None = None
    v0 = None
    k = engaged.k
    pinned = []
    for n, offset in SEGMENTS:
        for _ in range(n):
            target = None if offset is None or v0 is None else v0 + offset
            law, params = _speed_law(engaged.law, ap_config, target)
            throttle_before = float(memory.throttle_frac[0])
            out = _step(memory, schedule, _ekf_frame(engaged.frames[k]), law)
            k += 1
            assert out.healthy[0] and memory.engaged[0]
            v = float(out[0].estimate[el.EST_AIRSPEED])
            if ref is None:
                ref, v0 = engage(throttle_before, v), v
            integral_before = ref.integral_frac
            ref, u = autothrottle_step(ref, v, law.dt_s, params)
            assert out.throttle_frac[0] == pytest.approx(u, rel=0, abs=1e-15)
            assert memory.throttle_frac[0] == out.throttle_frac[0]
            assert memory.speed_integral_frac[0] == pytest.approx(
                ref.integral_frac, rel=0, abs=1e-15
            )
            assert memory.speed_engaged_airspeed_m_s[0] == v0
            if u in (0.0, 1.0):
                pinned.append(u)
                assert ref.integral_frac == integral_before
    assert 1.0 in pinned and 0.0 in pinned


def test_an_unhealthy_frame_leaves_the_autothrottle_alone(engaged, ap_config):
    # GIVEN the autothrottle engaged and pinned at 1 (target 25 m/s above)
    memory = engaged.state.memory.copy()
    schedule = schedule_record(TargetSchedule(engaged.target))
    law, _ = _speed_law(engaged.law, ap_config, 250.0)
    for j in range(3):
        _step(memory, schedule, _ekf_frame(engaged.frames[engaged.k + j]), law)
    assert memory.speed_engaged[0] and memory.throttle_frac[0] == 1.0
    before = memory.copy()
    # WHEN the estimate is unhealthy THEN the throttle and the autothrottle's state hold
    out = _step(memory, schedule, _unhealthy_frame(engaged.frames[engaged.k + 3].time_us), law)
    assert out.throttle_frac[0] == 1.0
    for name in ("throttle_frac", "speed_engaged", "speed_integral_frac"):
        assert memory[name][0] == before[name][0]


# ---------------------------------------------------------------- the command guard


def _guarded(command, throttle: float) -> tuple[np.ndarray, float]:
    m = fs.new_record(fs.memory_dtype(4))
    m[0].surfaces_rad = DEG(-3.0), DEG(0.2), DEG(0.1)
    m.throttle_frac = throttle
    o = fs.new_record(fs.STEP)
    o[0].diagnostics = 0.5
    o[0].diagnostics[ct.OUT_CMD] = command
    fs.guard_command(m[0], o[0])
    return np.array(o[0].command_rad), float(o.throttle_frac[0])


def test_a_finite_command_leaves_as_the_controller_gave_it():
    # GIVEN a finite controller command and throttle THEN they leave unchanged
    cmd, throttle = _guarded([DEG(-2.0), DEG(1.0), DEG(-0.5)], 0.3)
    np.testing.assert_array_equal(cmd, [DEG(-2.0), DEG(1.0), DEG(-0.5)])
    assert throttle == 0.3


@pytest.mark.parametrize(
    ("command", "throttle"),
    [
        ([math.nan, DEG(1.0), DEG(-0.5)], 0.3),
        ([DEG(-2.0), math.inf, DEG(-0.5)], 0.3),
        ([DEG(-2.0), DEG(1.0), -math.inf], 0.3),
        ([DEG(-2.0), DEG(1.0), DEG(-0.5)], math.nan),
        ([DEG(-2.0), DEG(1.0), DEG(-0.5)], math.inf),
    ],
)
def test_a_non_finite_command_or_throttle_holds_the_onboard_surfaces(command, throttle):
    # GIVEN a command with a NaN or inf, or a non-finite throttle THEN the onboard
    # model's surfaces are commanded instead (no NaN ever reaches a surface)
    cmd, _ = _guarded(command, throttle)
    np.testing.assert_array_equal(cmd, [DEG(-3.0), DEG(0.2), DEG(0.1)])


def test_an_invalid_controller_step_holds_the_surfaces_in_the_step(engaged):
    """GIVEN the engaged TSMC with a NaN throttle (the onboard model's f1 is NaN, so the
    controller's step is invalid) WHEN a frame is flown THEN the command is the onboard
    surfaces before the step, finite, and the onboard model stays on them."""
    memory = engaged.state.replace(throttle_frac=math.nan).memory.copy()
    surfaces = np.array(memory[0].surfaces_rad)
    out = _step(
        memory, schedule_record(TargetSchedule(A)), _ekf_frame(engaged.frames[engaged.k]),
        engaged.law,
    )  # fmt: skip
    assert out.healthy[0] and out[0].diagnostics[ct.OUT_VALID][0] == 0.0
    np.testing.assert_array_equal(out[0].command_rad, surfaces)
    assert np.isfinite(out[0].command_rad).all()
    np.testing.assert_array_equal(memory[0].surfaces_rad, surfaces)
    assert memory.held_steps[0] == 1


def test_flight_state_start_is_not_engaged_and_holds_its_throttle():
    # GIVEN a truth-feedback start WHEN read back THEN not engaged, surfaces and throttle kept
    state = FlightState.start(None, np.array([0.1, 0.0, -0.1]), 0.27)
    assert state.controller is None and state.throttle_frac == 0.27
    assert np.isnan(state.memory[0].last_estimate).all()
