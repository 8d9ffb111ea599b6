"""Ground-station messages as the flight computer's decisions see them, and back.

:func:`decode_gcs_request` turns one message into the request record of
:mod:`autopilot.flight.gcs_messages`; :func:`encode_gcs_reply` turns a reply record into
its message, with the severity and result numbers of the generated dialect.
"""

from __future__ import annotations

from autopilot.flight.gcs_messages import (
    ArmCommand,
    CommandAck,
    GcsReply,
    GcsRequest,
    OtherCommand,
    ParamListRequest,
    ParamReadRequest,
    ParamSetRequest,
    ParamValue,
    SpeedCommand,
    StatusText,
    StreamCommand,
    TargetCommand,
)
from autopilot.mavlink.codec.commands import (
    addressed_to,
    arm_param,
    bad_effective_time_s,
    command_id,
    decode_param_request_read,
    decode_param_set,
    decode_target_command,
    encode_command_ack,
    encode_param_value,
    encode_statustext,
)
from autopilot.mavlink.codec.wire import (
    AUTOPILOT_VERSION_ID,
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
    MAV_CMD_REQUEST_MESSAGE,
    MAV_CMD_SET_MESSAGE_INTERVAL,
    MavlinkMessage,
    dialect,
)

#: COMMAND_INT is taken wherever COMMAND_LONG is (MAVLink's command protocol: the same
#: command, params 1-4 the same; its x, y, z and frame carry nothing our commands read)
_COMMANDS = ("COMMAND_LONG", "COMMAND_INT")
_REQUESTS = (*_COMMANDS, "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")


def decode_gcs_request(msg: MavlinkMessage, system_id: int) -> GcsRequest | None:
    """The request a ground-station message makes of ``system_id``, if any.

    Parameters
    ----------
    msg : MAVLink_message
        Any message from a ground station.
    system_id : int
        Our system id (a request for another system is not ours; 0 is broadcast).

    Returns
    -------
    GcsRequest or None
        ``COMMAND_LONG`` or ``COMMAND_INT`` as :class:`ArmCommand` (param 1 as sent),
        :class:`SpeedCommand` (``MAV_CMD_DO_CHANGE_SPEED``, params 1-3 as sent),
        :class:`StreamCommand` (``MAV_CMD_SET_MESSAGE_INTERVAL``, ``MAV_CMD_REQUEST_MESSAGE``,
        ``MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES``),
        :class:`TargetCommand` (params 1-3 deg in rad, param 4 s in us, or as sent if it is
        NaN, infinite or negative) or :class:`OtherCommand`; the parameter protocol's requests
        (``PARAM_SET`` with its ``param_type`` named as the dialect names it); None for
        any other message or one addressed to another system.
    """
    kind = msg.get_type()
    if kind not in _REQUESTS or not addressed_to(msg, system_id):
        return None
    if kind in _COMMANDS:
        command = command_id(msg)
        if command == MAV_CMD_COMPONENT_ARM_DISARM:
            return ArmCommand(command, arm_param(msg))
        if command == MAV_CMD_DO_CHANGE_SPEED:
            return SpeedCommand(command, float(msg.param1), float(msg.param2), float(msg.param3))
        if command == MAV_CMD_SET_MESSAGE_INTERVAL:
            return StreamCommand(command, float(msg.param1), float(msg.param2))
        if command == MAV_CMD_REQUEST_MESSAGE:
            return StreamCommand(command, float(msg.param1), None)
        if command == MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            return StreamCommand(command, float(AUTOPILOT_VERSION_ID), None)
        decoded = decode_target_command(msg)
        if decoded is None:
            return OtherCommand(command)
        return TargetCommand(command, decoded[0], decoded[1], bad_effective_time_s(msg))
    if kind == "PARAM_REQUEST_LIST":
        return ParamListRequest()
    if kind == "PARAM_REQUEST_READ":
        return ParamReadRequest(*decode_param_request_read(msg))
    return ParamSetRequest(*decode_param_set(msg))


def encode_gcs_reply(reply: GcsReply) -> MavlinkMessage:
    """The message of one reply to a ground station.

    Parameters
    ----------
    reply : GcsReply
        A :class:`CommandAck`, :class:`StatusText` or :class:`ParamValue`.

    Returns
    -------
    MAVLink_message
        ``COMMAND_ACK``, ``STATUSTEXT`` (cut at 50 characters) or ``PARAM_VALUE``;
        ``MAV_RESULT`` and ``MAV_SEVERITY`` values are the dialect's.
    """
    if isinstance(reply, CommandAck):
        return encode_command_ack(reply.command, getattr(dialect(), reply.result.value))
    if isinstance(reply, StatusText):
        return encode_statustext(getattr(dialect(), reply.severity.value), reply.text)
    if isinstance(reply, ParamValue):
        return encode_param_value(reply.name, reply.value, reply.index, reply.count)
    raise TypeError(f"not a ground-station reply: {reply!r}")
