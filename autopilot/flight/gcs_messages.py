"""The records the flight computer's ground-station decisions take and give.

A request is what one ground-station message asks for, decoded by the codec
(:func:`autopilot.mavlink.codec.decode_gcs_request`); a reply is what the flight computer
answers, encoded and sent by the process shell. Severities and results carry the name of
the dialect's enum entry, so the shell takes their numbers from the generated dialect.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TypeAlias

from autopilot.messages import AttitudeTarget


class Severity(Enum):
    """How a STATUSTEXT is flagged; the value names the dialect's ``MAV_SEVERITY`` entry."""

    CRITICAL = "MAV_SEVERITY_CRITICAL"  #: a failsafe acts
    WARNING = "MAV_SEVERITY_WARNING"  #: a request was refused
    NOTICE = "MAV_SEVERITY_NOTICE"  #: a failsafe ended
    INFO = "MAV_SEVERITY_INFO"  #: arming, loop timing


#: ``MAV_PARAM_TYPE`` entry of every parameter (all are float32); the name is the dialect's
PARAM_TYPE_REAL32 = "MAV_PARAM_TYPE_REAL32"


class CommandResult(Enum):
    """A ``COMMAND_ACK`` result; the value names the dialect's ``MAV_RESULT`` entry."""

    ACCEPTED = "MAV_RESULT_ACCEPTED"
    DENIED = "MAV_RESULT_DENIED"
    UNSUPPORTED = "MAV_RESULT_UNSUPPORTED"


# ---------------------------------------------------------------------- requests
@dataclass(frozen=True, slots=True)
class ArmCommand:
    """``MAV_CMD_COMPONENT_ARM_DISARM``."""

    command: int  #: the MAV_CMD value, echoed in the acknowledgement
    param1: float  #: as sent: 1 arms, 0 disarms, anything else (NaN, 2, -1, inf) is refused


@dataclass(frozen=True, slots=True)
class TargetCommand:
    """An attitude target (the dialect's command or ``MAV_CMD_USER_1``)."""

    command: int  #: the MAV_CMD value, echoed in the acknowledgement
    target: AttitudeTarget  #: as sent, unchecked (may be NaN or out of the envelope)
    effective_us: int | None  #: simulated time it takes effect, us; None: now (param 4 = 0)
    #: param 4 when it is no time (NaN, infinite or negative, s): the target is refused
    bad_effective_s: float | None = None


@dataclass(frozen=True, slots=True)
class SpeedCommand:
    """``MAV_CMD_DO_CHANGE_SPEED``: params 1-3 as sent (float32, unchecked)."""

    command: int  #: the MAV_CMD value, echoed in the acknowledgement
    speed_type: float  #: param 1, ``SPEED_TYPE`` (0 airspeed, 1 groundspeed, 2 climb, 3 descent)
    speed_m_s: float  #: param 2, m/s (-1: no change, -2: back to the vehicle's default)
    throttle_pct: float  #: param 3, % (-1: no change, -2: back to the default)


@dataclass(frozen=True, slots=True)
class StreamCommand:
    """``MAV_CMD_SET_MESSAGE_INTERVAL`` (params 1-2) or ``MAV_CMD_REQUEST_MESSAGE`` (param 1).

    ``MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES`` arrives as a request of ``AUTOPILOT_VERSION``.
    """

    command: int  #: the MAV_CMD value, echoed in the acknowledgement
    message_id: float  #: param 1 as sent: the message id
    interval_us: float | None  #: param 2 as sent (None: send the message once)


@dataclass(frozen=True, slots=True)
class OtherCommand:
    """Any other ``COMMAND_LONG`` (not supported)."""

    command: int  #: the MAV_CMD value, echoed in the acknowledgement


@dataclass(frozen=True, slots=True)
class ParamListRequest:
    """``PARAM_REQUEST_LIST``: every parameter."""


@dataclass(frozen=True, slots=True)
class ParamReadRequest:
    """``PARAM_REQUEST_READ``: one parameter, by index or (index < 0) by name."""

    name: str  #: parameter id
    index: int  #: parameter index; -1: by name


@dataclass(frozen=True, slots=True)
class ParamSetRequest:
    """``PARAM_SET``: change one parameter."""

    name: str  #: parameter id
    value: float  #: new value, in the parameter's unit (float32 on the wire)
    #: the type it was sent as: the dialect's ``MAV_PARAM_TYPE`` entry name (e.g.
    #: :data:`PARAM_TYPE_REAL32`), or the number as text if the dialect has no such entry
    param_type: str


GcsRequest: TypeAlias = (
    ArmCommand
    | TargetCommand
    | SpeedCommand
    | StreamCommand
    | OtherCommand
    | ParamListRequest
    | ParamReadRequest
    | ParamSetRequest
)


# ---------------------------------------------------------------------- replies
@dataclass(frozen=True, slots=True)
class CommandAck:
    """A ``COMMAND_ACK``."""

    command: int  #: the MAV_CMD acknowledged
    result: CommandResult  #: the outcome


@dataclass(frozen=True, slots=True)
class StatusText:
    """A ``STATUSTEXT`` (the wire keeps at most 50 characters)."""

    severity: Severity  #: how it is flagged
    text: str  #: the message


@dataclass(frozen=True, slots=True)
class ParamValue:
    """A ``PARAM_VALUE``."""

    name: str  #: parameter id
    value: float  #: its value now, in the parameter's unit
    index: int  #: its index, 0..count-1
    count: int  #: number of parameters


GcsReply: TypeAlias = CommandAck | StatusText | ParamValue
