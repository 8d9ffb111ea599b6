"""The answer to a ground station: arming, targets, the parameter protocol."""

from __future__ import annotations

import math

import pytest

from autopilot.flight.gcs_commands import CommandedState, handle_gcs_request
from autopilot.flight.gcs_messages import (
    PARAM_TYPE_REAL32,
    ArmCommand,
    CommandAck,
    CommandResult,
    OtherCommand,
    ParamListRequest,
    ParamReadRequest,
    ParamSetRequest,
    ParamValue,
    Severity,
    StatusText,
    TargetCommand,
)
from autopilot.flight.parameters import PARAMS, param_index, param_value, set_param
from autopilot.flight.targets import MAX_PENDING_TARGETS, TargetSchedule
from autopilot.messages import AttitudeTarget

ENVELOPE_RAD = (math.radians(25.0), math.radians(10.0), math.radians(80.0))
ARM, USER_1, F16_TARGET, REBOOT = (
    400,
    31010,
    52100,
    246,
)  #: MAV_CMD values (common.xml, f16_tsmc.xml)
NOW_US = 2_000_001
REAL32 = PARAM_TYPE_REAL32


@pytest.fixture
def start(tsmc_law) -> CommandedState:
    return CommandedState(False, TargetSchedule(), tsmc_law)


def _handle(state, request):
    return handle_gcs_request(state, request, NOW_US, ENVELOPE_RAD)


@pytest.mark.parametrize(("arm", "text"), [(True, "armed"), (False, "disarmed")])
def test_arming_is_acknowledged_and_announced(start, arm, text):
    # WHEN a ground station arms (param 1 = 1) or disarms (param 1 = 0)
    state, replies = _handle(start, ArmCommand(ARM, 1.0 if arm else 0.0))
    # THEN the state follows, the command is accepted and a STATUSTEXT says which
    assert state.armed is arm
    assert replies == [CommandAck(ARM, CommandResult.ACCEPTED), StatusText(Severity.INFO, text)]
    assert state.schedule is start.schedule and state.law is start.law


def test_a_target_for_now_is_in_force_at_once(start):
    target = AttitudeTarget(math.radians(-5.0), 0.0, math.radians(-60.0))
    state, replies = _handle(start, TargetCommand(USER_1, target, None))
    assert replies == [CommandAck(USER_1, CommandResult.ACCEPTED)]
    assert state.schedule == TargetSchedule(target, ())


def test_a_target_for_later_waits_for_its_time(start):
    target = AttitudeTarget(math.radians(10.0), 0.0, 0.0)
    state, replies = _handle(start, TargetCommand(F16_TARGET, target, 10_000_000))
    assert replies == [CommandAck(F16_TARGET, CommandResult.ACCEPTED)]
    assert state.schedule == TargetSchedule(None, ((10_000_000, target),))
    # a time already reached (the request's own stamp) is "now"
    state, _ = _handle(start, TargetCommand(F16_TARGET, target, NOW_US))
    assert state.schedule == TargetSchedule(target, ())


@pytest.mark.parametrize(
    ("target_deg", "reason"),
    [
        ((-26.0, 0.0, 0.0), "alpha -26.0 deg outside +-25"),
        ((0.0, -10.5, 0.0), "beta -10.5 deg outside +-10"),
        ((0.0, 0.0, -81.0), "phi -81.0 deg outside +-80"),
        ((0.0, 0.0, 81.0), "phi 81.0 deg outside +-80"),
        ((math.nan, 0.0, 0.0), "alpha is nan"),
    ],
)
def test_a_target_outside_the_envelope_is_denied_with_the_reason(start, target_deg, reason):
    # GIVEN a ground station flying a target
    flying = CommandedState(True, TargetSchedule(AttitudeTarget(0.05, 0.0, 0.0), ()), start.law)
    # WHEN it asks for one outside the envelope (or not a number)
    target = AttitudeTarget(*(math.radians(v) for v in target_deg))
    state, replies = _handle(flying, TargetCommand(USER_1, target, None))
    # THEN it is denied with a warning saying why, and the target in force stays
    assert replies == [
        CommandAck(USER_1, CommandResult.DENIED),
        StatusText(Severity.WARNING, f"target refused: {reason}"),
    ]
    assert state == flying


def test_any_other_command_is_unsupported(start):
    state, replies = _handle(start, OtherCommand(REBOOT))
    assert replies == [CommandAck(REBOOT, CommandResult.UNSUPPORTED)] and state == start


def test_the_parameter_list_is_every_parameter_in_order(start):
    state, replies = _handle(start, ParamListRequest())
    n = len(PARAMS)
    assert state == start
    assert replies == [
        ParamValue(p.name, param_value(start.law, i), i, n) for i, p in enumerate(PARAMS)
    ]


def test_a_parameter_is_read_by_name_or_by_index(start):
    i = param_index("CTL_K2_Q")
    expected = [ParamValue("CTL_K2_Q", param_value(start.law, i), i, len(PARAMS))]
    assert _handle(start, ParamReadRequest("CTL_K2_Q", -1))[1] == expected
    assert _handle(start, ParamReadRequest("", i))[1] == expected


def test_reading_a_parameter_that_does_not_exist_is_a_warning(start):
    assert _handle(start, ParamReadRequest("NO_SUCH", -1))[1] == [
        StatusText(Severity.WARNING, "no parameter NO_SUCH")
    ]
    assert _handle(start, ParamReadRequest("", len(PARAMS)))[1] == [
        StatusText(Severity.WARNING, f"no parameter {len(PARAMS)}")
    ]


def test_a_parameter_set_changes_the_law_and_answers_the_new_value(start):
    state, replies = _handle(start, ParamSetRequest("CTL_K2_Q", 7.5, REAL32))
    i = param_index("CTL_K2_Q")
    assert param_value(state.law, i) == 7.5
    assert replies == [ParamValue("CTL_K2_Q", 7.5, i, len(PARAMS))]
    assert state.armed == start.armed and state.schedule is start.schedule


def test_a_refused_set_keeps_the_law_and_answers_why_and_the_old_value(start):
    # GIVEN k2 of the shipped config; WHEN a ground station asks for a negative k2
    i = param_index("CTL_K2_Q")
    old = param_value(start.law, i)
    with pytest.raises(ValueError) as refused:
        set_param(start.law, "CTL_K2_Q", -1.0)
    state, replies = _handle(start, ParamSetRequest("CTL_K2_Q", -1.0, REAL32))
    # THEN the law is unchanged; the reason (cut to 50 characters) then the old value
    assert state == start
    assert replies == [
        StatusText(Severity.WARNING, str(refused.value)[:50]),
        ParamValue("CTL_K2_Q", old, i, len(PARAMS)),
    ]
    assert "CTL_K2_Q" in replies[0].text


def test_setting_a_parameter_that_does_not_exist_is_only_a_warning(start):
    state, replies = _handle(start, ParamSetRequest("NO_SUCH", 1.0, REAL32))
    assert state == start
    assert len(replies) == 1 and replies[0].severity == Severity.WARNING
    assert "NO_SUCH" in replies[0].text


@pytest.mark.parametrize("armed", [False, True], ids=["disarmed", "armed"])
@pytest.mark.parametrize(
    ("param1", "shown"),
    [(math.nan, "nan"), (2.0, "2.0"), (math.inf, "inf"), (-1.0, "-1.0"), (0.5, "0.5")],
)
def test_arm_disarm_with_param1_neither_1_nor_0_is_denied(start, armed, param1, shown):
    # GIVEN a flight computer armed or not
    before = CommandedState(armed, start.schedule, start.law)
    # WHEN a ground station sends ARM_DISARM with param 1 that is neither 1 nor 0
    state, replies = _handle(before, ArmCommand(ARM, param1))
    # THEN MAV_RESULT_DENIED with a warning naming the value; arming is unchanged
    assert state == before
    assert replies == [
        CommandAck(ARM, CommandResult.DENIED),
        StatusText(Severity.WARNING, f"arm refused: param1 {shown} not 1 or 0"),
    ]


@pytest.mark.parametrize("param_type", ["MAV_PARAM_TYPE_UINT8", "MAV_PARAM_TYPE_INT32", "200"])
def test_a_set_of_the_wrong_type_is_refused_naming_parameter_and_type(start, param_type):
    # GIVEN k2 of the shipped config (every parameter is REAL32)
    i = param_index("CTL_K2_Q")
    old = param_value(start.law, i)
    # WHEN a ground station sets it as another type
    state, replies = _handle(start, ParamSetRequest("CTL_K2_Q", 7.5, param_type))
    # THEN the law is unchanged; a warning names the parameter and both types, then the
    # unchanged value goes back
    sent = param_type.removeprefix("MAV_PARAM_TYPE_")
    assert state == start
    assert replies == [
        StatusText(Severity.WARNING, f"CTL_K2_Q is REAL32, not {sent}"),
        ParamValue("CTL_K2_Q", old, i, len(PARAMS)),
    ]


def test_a_set_of_the_wrong_type_for_no_parameter_is_only_a_warning(start):
    state, replies = _handle(start, ParamSetRequest("NO_SUCH", 1.0, "MAV_PARAM_TYPE_UINT8"))
    assert state == start
    assert len(replies) == 1 and "NO_SUCH" in replies[0].text


@pytest.mark.parametrize("param4_s", [math.nan, math.inf, -math.inf, -1.0, -1e-9])
def test_a_target_whose_effective_time_is_no_time_is_denied(start, param4_s):
    # GIVEN a ground station flying a target
    flying = CommandedState(True, TargetSchedule(AttitudeTarget(0.05, 0.0, 0.0), ()), start.law)
    # WHEN it sends a valid target whose param 4 (effective time) is NaN, inf or negative
    target = AttitudeTarget(math.radians(5.0), 0.0, 0.0)
    state, replies = _handle(flying, TargetCommand(USER_1, target, None, param4_s))
    # THEN it is denied with a warning giving the time; the target in force stays
    assert replies == [
        CommandAck(USER_1, CommandResult.DENIED),
        StatusText(Severity.WARNING, f"target refused: time {param4_s} s"),
    ]
    assert state == flying


def test_the_target_list_is_bounded_and_a_full_list_still_takes_a_target_for_now(start):
    # GIVEN MAX_PENDING_TARGETS targets waiting, one per second after now
    target = AttitudeTarget(math.radians(5.0), 0.0, 0.0)
    state = start
    for k in range(MAX_PENDING_TARGETS):
        state, replies = _handle(state, TargetCommand(USER_1, target, NOW_US + (k + 1) * 10**6))
        assert replies == [CommandAck(USER_1, CommandResult.ACCEPTED)]
    assert len(state.schedule.pending) == MAX_PENDING_TARGETS
    # WHEN one more target for later comes
    full, replies = _handle(state, TargetCommand(USER_1, target, NOW_US + 10**12))
    # THEN it is denied, "target list full", and the list is unchanged
    assert full == state
    assert replies == [
        CommandAck(USER_1, CommandResult.DENIED),
        StatusText(Severity.WARNING, f"target list full ({MAX_PENDING_TARGETS} pending)"),
    ]
    # AND a target for now is still accepted (it clears the list)
    now, replies = _handle(state, TargetCommand(USER_1, target, None))
    assert replies == [CommandAck(USER_1, CommandResult.ACCEPTED)]
    assert now.schedule == TargetSchedule(target, ())


def test_a_flood_of_far_future_targets_is_held_to_the_bound(start):
    # GIVEN 20 000 far-future targets, each earlier than the one before (each insertion
    # at the front of the list, the worst case)
    target = AttitudeTarget(math.radians(5.0), 0.0, 0.0)
    state, denied = start, 0
    # WHEN they all arrive
    for k in range(20_000):
        state, replies = _handle(state, TargetCommand(USER_1, target, 10**15 - k))
        denied += replies[0] == CommandAck(USER_1, CommandResult.DENIED)
    # THEN the first MAX_PENDING_TARGETS wait, in time order, and the rest are denied
    pending = state.schedule.pending
    assert len(pending) == MAX_PENDING_TARGETS and denied == 20_000 - MAX_PENDING_TARGETS
    assert [t for t, _ in pending] == sorted(10**15 - k for k in range(MAX_PENDING_TARGETS))
