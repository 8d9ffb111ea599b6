"""The flight computer's answer to a ground station: targets, arming, parameters.

:func:`handle_gcs_request` is a pure function of the commanded state and one decoded
request; the process shell sends the replies it returns, and log replay rebuilds the
commanded state of a flight with it (and drops the replies).

Every command is acknowledged, as MAVLink defines it: ``MAV_CMD_COMPONENT_ARM_DISARM``
arms on param 1 = 1 and disarms on param 1 = 0 (with a STATUSTEXT saying which) and is
``DENIED`` for any other value (NaN, 2, -1, inf); an attitude target is ``DENIED`` with a
STATUSTEXT saying why if it is outside the envelope or not finite, if its effective time
(param 4, s) is NaN, infinite or negative (0 is "now"), or if :data:`MAX_PENDING_TARGETS`
targets are already waiting. ``MAV_CMD_DO_CHANGE_SPEED`` sets the autothrottle's airspeed
target (:func:`change_speed`): param 1 must be ``SPEED_TYPE_AIRSPEED`` (0; common.xml's
1 is groundspeed, 2 and 3 climb and descent speed), param 2 a speed in m/s within
``[autothrottle] min_airspeed_m_s..max_airspeed_m_s`` of ``configs/autopilot.toml``, -1
(no change) or -2 (back to the vehicle's default: the airspeed at engagement); param 3
(throttle, %) must not ask for a throttle (-1, -2 and 0, what a stock ground station sends
for a parameter left out, are taken as "no throttle set"), since the autothrottle owns it.
It is ``DENIED`` with a STATUSTEXT saying why otherwise, and while the autothrottle is off.
``UNSUPPORTED`` for anything else. Parameter requests are
answered with ``PARAM_VALUE``; a refused ``PARAM_SET`` (no such parameter, a value out of
its range, or a ``param_type`` other than the parameter's) gets a STATUSTEXT and, if the
parameter exists, its unchanged value. A refused request never changes the state.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from autopilot.flight.gcs_messages import (
    PARAM_TYPE_REAL32,
    ArmCommand,
    CommandAck,
    CommandResult,
    GcsReply,
    GcsRequest,
    OtherCommand,
    ParamListRequest,
    ParamReadRequest,
    ParamSetRequest,
    ParamValue,
    Severity,
    SpeedCommand,
    StatusText,
    StreamCommand,
    TargetCommand,
)
from autopilot.flight.parameters import PARAMS, ParamError, param_index, param_value, set_param
from autopilot.flight.step import FlightLaw
from autopilot.flight.targets import (
    MAX_PENDING_TARGETS,
    TargetSchedule,
    refusal,
    schedule_full,
    schedule_target,
)

#: ``MAV_PARAM_TYPE`` of every parameter (all are float32)
PARAM_TYPE = PARAM_TYPE_REAL32


@dataclass(frozen=True, slots=True)
class CommandedState:
    """What the ground station has set: arming, the targets, the flight law's gains."""

    armed: bool  #: frames are flown only while armed
    schedule: TargetSchedule  #: the target in force and those waiting
    law: FlightLaw  #: controller, gains (changed by PARAM_SET) and onboard models


def handle_gcs_request(
    state: CommandedState,
    request: GcsRequest,
    now_us: int,
    envelope_rad: tuple[float, float, float],
) -> tuple[CommandedState, list[GcsReply]]:
    """Act on one ground-station request.

    Parameters
    ----------
    state : CommandedState
        Before the request.
    request : GcsRequest
        The decoded request.
    now_us : int
        Simulated time the request acts from, us (a target for an earlier time is in
        force at once).
    envelope_rad : tuple of float
        Largest accepted |alpha|, |beta|, |phi| of a target, rad.

    Returns
    -------
    tuple
        The new state and the replies, in the order they are sent.
    """
    if isinstance(request, ArmCommand):
        return _arm(state, request)
    if isinstance(request, TargetCommand):
        why = _target_refusal(state.schedule, request, now_us, envelope_rad)
        if why is not None:
            return state, _denied(request.command, why)
        schedule = schedule_target(state.schedule, request.target, request.effective_us, now_us)
        return replace(state, schedule=schedule), [
            CommandAck(request.command, CommandResult.ACCEPTED)
        ]
    if isinstance(request, SpeedCommand):
        law, why = change_speed(state.law, request)
        if why is not None:
            return state, _denied(request.command, why)
        return replace(state, law=law), [CommandAck(request.command, CommandResult.ACCEPTED)]
    if isinstance(request, OtherCommand | StreamCommand):
        # (the flight computer's streams answer StreamCommand first: flight.streams)
        return state, [CommandAck(request.command, CommandResult.UNSUPPORTED)]
    if isinstance(request, ParamListRequest):
        return state, [_param_value(state.law, i) for i in range(len(PARAMS))]
    if isinstance(request, ParamReadRequest):
        return state, [_param_read(state.law, request)]
    if isinstance(request, ParamSetRequest):
        return _param_set(state, request)
    raise TypeError(f"not a ground-station request: {request!r}")


SPEED_TYPE_AIRSPEED = 0.0  #: common.xml ``SPEED_TYPE``: the only type the flight computer holds
SPEED_NO_CHANGE, SPEED_DEFAULT = -1.0, -2.0  #: ``MAV_CMD_DO_CHANGE_SPEED`` param 2 and 3


def change_speed(law: FlightLaw, request: SpeedCommand) -> tuple[FlightLaw, str | None]:
    """The law after a ``MAV_CMD_DO_CHANGE_SPEED``, or why it is refused (pure).

    Parameters
    ----------
    law : FlightLaw
        The law in force.
    request : SpeedCommand
        The command as sent.

    Returns
    -------
    tuple
        (the law with the new airspeed target, None) if accepted; (``law``, a reason
        short enough for a STATUSTEXT) if refused.
    """
    params = law.autothrottle
    if params is None:
        return law, "speed refused: autothrottle off"
    if request.speed_type != SPEED_TYPE_AIRSPEED:
        return law, f"speed refused: type {request.speed_type:g} not airspeed (0)"
    if request.throttle_pct not in (SPEED_NO_CHANGE, SPEED_DEFAULT, 0.0):
        return law, f"speed refused: throttle {request.throttle_pct:g} % (autothrottle)"
    speed = request.speed_m_s
    if speed == SPEED_NO_CHANGE:
        return law, None
    target: float | None = None
    if speed != SPEED_DEFAULT:
        low, high = params.min_airspeed_m_s, params.max_airspeed_m_s
        if not low <= speed <= high:  # NaN too
            return law, f"speed refused: {speed:g} m/s outside {low:g}..{high:g}"
        target = float(speed)
    return replace(law, autothrottle=replace(params, airspeed_target_m_s=target)), None


def _denied(command: int, why: str) -> list[GcsReply]:
    return [CommandAck(command, CommandResult.DENIED), StatusText(Severity.WARNING, why)]


def _arm(state: CommandedState, request: ArmCommand) -> tuple[CommandedState, list[GcsReply]]:
    # MAVLink: param 1 is 1 to arm, 0 to disarm; nothing else means either.
    if request.param1 == 1.0 or request.param1 == 0.0:
        arm = request.param1 == 1.0
        return replace(state, armed=arm), [
            CommandAck(request.command, CommandResult.ACCEPTED),
            StatusText(Severity.INFO, "armed" if arm else "disarmed"),
        ]
    return state, _denied(request.command, f"arm refused: param1 {request.param1} not 1 or 0")


def _target_refusal(
    schedule: TargetSchedule,
    request: TargetCommand,
    now_us: int,
    envelope_rad: tuple[float, float, float],
) -> str | None:
    """Why a target command is refused (a STATUSTEXT), or None."""
    why = refusal(request.target, envelope_rad)
    if why is not None:
        return f"target refused: {why}"
    if request.bad_effective_s is not None:
        return f"target refused: time {request.bad_effective_s} s"
    if schedule_full(schedule, request.effective_us, now_us):
        return f"target list full ({MAX_PENDING_TARGETS} pending)"
    return None


def _param_value(law: FlightLaw, index: int) -> ParamValue:
    return ParamValue(PARAMS[index].name, param_value(law, index), index, len(PARAMS))


def _param_read(law: FlightLaw, request: ParamReadRequest) -> GcsReply:
    try:
        index = param_index(request.name) if request.index < 0 else request.index
        return _param_value(law, index)
    except (ParamError, IndexError):
        return StatusText(Severity.WARNING, f"no parameter {request.name or request.index}")


def _param_set(
    state: CommandedState, request: ParamSetRequest
) -> tuple[CommandedState, list[GcsReply]]:
    replies: list[GcsReply] = []
    if request.param_type != PARAM_TYPE:
        try:
            index = param_index(request.name)
        except ParamError as exc:
            return state, [StatusText(Severity.WARNING, str(exc)[:50])]
        sent = request.param_type.removeprefix("MAV_PARAM_TYPE_")
        text = f"{request.name} is {PARAM_TYPE.removeprefix('MAV_PARAM_TYPE_')}, not {sent}"
        return state, [StatusText(Severity.WARNING, text[:50]), _param_value(state.law, index)]
    try:
        state = replace(state, law=set_param(state.law, request.name, request.value))
    except ParamError as exc:
        replies.append(StatusText(Severity.WARNING, str(exc)[:50]))
        try:
            param_index(request.name)
        except ParamError:
            return state, replies
    replies.append(_param_value(state.law, param_index(request.name)))
    return state, replies
