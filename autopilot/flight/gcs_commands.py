"""The flight computer's answer to a ground station: targets, arming, parameters.

:func:`handle_gcs_request` is a pure function of the commanded state and one decoded
request; the process shell sends the replies it returns, and log replay rebuilds the
commanded state of a flight with it (and drops the replies).

Every command is acknowledged: arming (with a STATUSTEXT saying which), an attitude
target (``DENIED`` with a STATUSTEXT saying why if it is outside the envelope or not
finite), ``UNSUPPORTED`` for anything else. Parameter requests are answered with
``PARAM_VALUE``; a refused ``PARAM_SET`` gets a STATUSTEXT and, if the parameter exists,
its unchanged value.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from autopilot.flight.gcs_messages import (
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
    StatusText,
    TargetCommand,
)
from autopilot.flight.parameters import PARAMS, ParamError, param_index, param_value, set_param
from autopilot.flight.step import FlightLaw
from autopilot.flight.targets import TargetSchedule, refusal, schedule_target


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
        text = "armed" if request.arm else "disarmed"
        return replace(state, armed=request.arm), [
            CommandAck(request.command, CommandResult.ACCEPTED),
            StatusText(Severity.INFO, text),
        ]
    if isinstance(request, TargetCommand):
        why = refusal(request.target, envelope_rad)
        if why is not None:
            return state, [
                CommandAck(request.command, CommandResult.DENIED),
                StatusText(Severity.WARNING, f"target refused: {why}"),
            ]
        schedule = schedule_target(state.schedule, request.target, request.effective_us, now_us)
        return replace(state, schedule=schedule), [
            CommandAck(request.command, CommandResult.ACCEPTED)
        ]
    if isinstance(request, OtherCommand):
        return state, [CommandAck(request.command, CommandResult.UNSUPPORTED)]
    if isinstance(request, ParamListRequest):
        return state, [_param_value(state.law, i) for i in range(len(PARAMS))]
    if isinstance(request, ParamReadRequest):
        return state, [_param_read(state.law, request)]
    if isinstance(request, ParamSetRequest):
        return _param_set(state, request)
    raise TypeError(f"not a ground-station request: {request!r}")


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
