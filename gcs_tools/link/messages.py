"""What the ground station reads from the vehicle: decoded records, one function a message.

MAVLink field names, enum numbers and unit scalings of the ground-station link stay in this
package (:mod:`gcs_tools.link`); the rest of ``gcs_tools`` gets these plain records.
"""

from __future__ import annotations

import struct
import sys
from dataclasses import dataclass
from types import ModuleType
from typing import Any

VEHICLE_SYSTEM_ID = 1  #: the flight computer's MAVLink system id
VEHICLE_COMPONENT_ID = 1  #: MAV_COMP_ID_AUTOPILOT1
_FLOAT32 = struct.Struct("<f")

Message = Any  #: a pymavlink message object of the link's dialect


@dataclass(frozen=True, slots=True)
class Ack:
    """A decoded ``COMMAND_ACK``."""

    command: int  #: command id acknowledged
    result: int  #: MAV_RESULT value
    command_name: str  #: e.g. "MAV_CMD_F16_ATTITUDE_TARGET"
    result_name: str  #: e.g. "ACCEPTED", "DENIED"

    @property
    def accepted(self) -> bool:
        """True for ``MAV_RESULT_ACCEPTED``."""
        return self.result_name == "ACCEPTED"


@dataclass(frozen=True, slots=True)
class ParamValue:
    """A decoded ``PARAM_VALUE``."""

    name: str  #: parameter name, e.g. "CTL_K1_AOA"
    value: float  #: value (sent as REAL32)
    index: int  #: index in the vehicle's table (65535 if the vehicle gave none)
    count: int  #: number of parameters the vehicle has


@dataclass(frozen=True, slots=True)
class StatusText:
    """A decoded ``STATUSTEXT``."""

    severity: int  #: MAV_SEVERITY value, 0 (emergency) .. 7 (debug)
    severity_name: str  #: e.g. "WARNING"
    text: str  #: the text, at most 50 characters


def load_vehicle_dialect() -> ModuleType:
    """The vehicle's generated MAVLink 2 dialect (stock ardupilotmega plus the F-16 messages).

    Returns
    -------
    ModuleType
        The pymavlink module returned by ``autopilot.mavlink.dialect.load_dialect()``.
    """
    from autopilot.mavlink.dialect import load_dialect

    return load_dialect()


def enum_name(msg: Message, enum: str, value: int, prefix: str) -> str:
    """Name of ``value`` in the dialect ``msg`` came from, without ``prefix``."""
    module = sys.modules.get(type(msg).__module__)
    entries = getattr(module, "enums", {}).get(enum, {})
    entry = entries.get(int(value))
    if entry is None or entry.name.endswith("_ENUM_END"):
        return str(int(value))
    return entry.name.removeprefix(prefix)


def _text(value: str | bytes) -> str:
    if isinstance(value, bytes):
        value = value.decode("utf-8", errors="replace")
    return value.split("\x00", 1)[0]


def message_type(msg: Message) -> str:
    """The message's type name, e.g. ``"COMMAND_ACK"``."""
    return str(msg.get_type())


def decode_ack(msg: Message) -> Ack:
    """Decode a ``COMMAND_ACK``.

    Parameters
    ----------
    msg : Message
        A ``COMMAND_ACK`` message.

    Returns
    -------
    Ack
        Command id and result, with their names.
    """
    return Ack(
        int(msg.command),
        int(msg.result),
        enum_name(msg, "MAV_CMD", msg.command, ""),
        enum_name(msg, "MAV_RESULT", msg.result, "MAV_RESULT_"),
    )


def decode_param_value(msg: Message) -> ParamValue:
    """Decode a ``PARAM_VALUE``.

    Parameters
    ----------
    msg : Message
        A ``PARAM_VALUE`` message.

    Returns
    -------
    ParamValue
        Name, value, index and count.
    """
    return ParamValue(
        _text(msg.param_id), float(msg.param_value), int(msg.param_index), int(msg.param_count)
    )


def decode_statustext(msg: Message) -> StatusText:
    """Decode a ``STATUSTEXT``.

    Parameters
    ----------
    msg : Message
        A ``STATUSTEXT`` message.

    Returns
    -------
    StatusText
        Severity and text.
    """
    return StatusText(
        int(msg.severity),
        enum_name(msg, "MAV_SEVERITY", msg.severity, "MAV_SEVERITY_"),
        _text(msg.text),
    )


def float32(value: float) -> float:
    """``value`` rounded to the REAL32 the parameter protocol carries."""
    return float(_FLOAT32.unpack(_FLOAT32.pack(value))[0])


def is_from_vehicle(msg: Message) -> bool:
    """True if ``msg`` comes from the flight computer (system 1, component 1)."""
    return (
        msg.get_srcSystem() == VEHICLE_SYSTEM_ID and msg.get_srcComponent() == VEHICLE_COMPONENT_ID
    )
