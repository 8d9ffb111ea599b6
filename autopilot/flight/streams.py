"""Which telemetry the ground station gets, and how often: the message streams (pure).

Each stream is a MAVLink message id with an interval. The defaults are the flight
computer's own (:data:`DEFAULT_INTERVALS_S`: the attitude-loop telemetry at the
configured ``telemetry_rate_hz``, position and state at the rates stock ground stations
expect); a ground station changes one with ``MAV_CMD_SET_MESSAGE_INTERVAL`` (MAVLink's
message interval protocol: param 2 > 0 an interval in microseconds, 0 the default, -1
off) and asks for one message once with ``MAV_CMD_REQUEST_MESSAGE``. The shell sends, at
each telemetry turn, the streams :func:`due` names.

MAVLink message interval protocol, https://mavlink.io/en/services/telemetry.html
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from autopilot.flight.gcs_messages import CommandAck, CommandResult, GcsReply, StreamCommand

# common.xml message ids the streams and requests name
HEARTBEAT = 0
SYS_STATUS = 1
ATTITUDE = 30
ATTITUDE_QUATERNION = 31
GLOBAL_POSITION_INT = 33
VFR_HUD = 74
AUTOPILOT_VERSION = 148
AOA_SSA = 11020
EXTENDED_SYS_STATE = 245
HOME_POSITION = 242
F16_CONTROLLER_STATUS = 52500  #: the project's dialect

#: the attitude loop's telemetry: sent at the configured telemetry rate by default
FAST = (ATTITUDE, VFR_HUD, AOA_SSA, F16_CONTROLLER_STATUS)
#: default intervals of the other streams, s (HEARTBEAT and SYS_STATUS go at 1 Hz apart)
SLOW_DEFAULTS_S = {
    ATTITUDE_QUATERNION: 0.1,
    GLOBAL_POSITION_INT: 0.2,
    EXTENDED_SYS_STATE: 1.0,
    HOME_POSITION: 2.0,
}
#: what a ground station may ask for once (MAV_CMD_REQUEST_MESSAGE)
REQUESTABLE = (*FAST, *SLOW_DEFAULTS_S, AUTOPILOT_VERSION)
MIN_INTERVAL_S = 0.004  #: the fastest stream: one a frame at 250 Hz


def default_intervals_s(telemetry_hz: float) -> dict[int, float]:
    """Every stream's default interval, s.

    Parameters
    ----------
    telemetry_hz : float
        The configured rate of the attitude loop's telemetry (:data:`FAST`), Hz.

    Returns
    -------
    dict
        Message id -> interval, s.
    """
    return {**dict.fromkeys(FAST, 1.0 / telemetry_hz), **SLOW_DEFAULTS_S}


@dataclass(frozen=True, slots=True)
class Streams:
    """The streams' intervals (inf: off) and when each was last sent (wall clock, s)."""

    defaults_s: dict[int, float]  #: :func:`default_intervals_s`
    intervals_s: dict[int, float]  #: in force
    sent_s: dict[int, float] = field(default_factory=dict)  #: last sent, by id
    #: the soonest any stream is due (kept by :func:`due`, reset by :func:`set_interval`), so
    #: that the flight computer's every loop turn costs one comparison while none is due
    next_s: float = -math.inf


def new_streams(telemetry_hz: float) -> Streams:
    """The streams at their defaults, none sent yet.

    Parameters
    ----------
    telemetry_hz : float
        As :func:`default_intervals_s`.

    Returns
    -------
    Streams
        Every stream at its default interval.
    """
    defaults = default_intervals_s(telemetry_hz)
    return Streams(defaults, dict(defaults))


def set_interval(
    streams: Streams, message_id: int, interval_us: float
) -> tuple[Streams, str | None]:
    """The streams after a ``MAV_CMD_SET_MESSAGE_INTERVAL``, or why it is refused.

    Parameters
    ----------
    streams : Streams
        Before.
    message_id : int
        The message id (param 1).
    interval_us : float
        Param 2 as sent: > 0 an interval in us (at least :data:`MIN_INTERVAL_S`), 0 the
        default, -1 off.

    Returns
    -------
    tuple
        The streams (unchanged if refused) and None, or the reason it was refused.
    """
    if message_id not in streams.defaults_s:
        return streams, f"message {message_id} is not one of the vehicle's streams"
    if interval_us == 0:
        value = streams.defaults_s[message_id]
    elif interval_us == -1:
        value = math.inf
    elif math.isfinite(interval_us) and interval_us > 0:
        value = max(interval_us * 1e-6, MIN_INTERVAL_S)
    else:
        return streams, f"interval {interval_us!r} us: not > 0, 0 (default) or -1 (off)"
    intervals = {**streams.intervals_s, message_id: value}
    return replace(streams, intervals_s=intervals, next_s=-math.inf), None


def due(streams: Streams, now_s: float) -> tuple[Streams, list[int]]:
    """The streams whose interval has passed at ``now_s``, marked sent.

    Parameters
    ----------
    streams : Streams
        Before.
    now_s : float
        Wall-clock time, s.

    Returns
    -------
    tuple
        The streams with those marked sent at ``now_s``, and their ids in id order.
    """
    if now_s < streams.next_s:
        return streams, []
    ids = [
        i
        for i, interval in sorted(streams.intervals_s.items())
        if math.isfinite(interval) and now_s - streams.sent_s.get(i, -math.inf) >= interval
    ]
    sent = {**streams.sent_s, **dict.fromkeys(ids, now_s)}
    next_s = min(
        (sent.get(i, -math.inf) + v for i, v in streams.intervals_s.items() if math.isfinite(v)),
        default=math.inf,
    )
    return replace(streams, sent_s=sent, next_s=next_s), ids


def stream_request(
    streams: Streams, request: StreamCommand
) -> tuple[Streams, list[GcsReply], int | None]:
    """Act on a ``SET_MESSAGE_INTERVAL`` or ``REQUEST_MESSAGE`` (pure).

    Parameters
    ----------
    streams : Streams
        Before.
    request : StreamCommand
        The decoded command.

    Returns
    -------
    tuple
        The streams after it, the acknowledgement (``DENIED`` for a message that is not
        one of the streams, or an interval that is not > 0, 0 or -1), and the id of a
        message to send once now (None: none).
    """
    message_id = request.message_id
    known = float(message_id).is_integer() and message_id >= 0
    if request.interval_us is None:
        if known and int(message_id) in REQUESTABLE:
            return streams, [CommandAck(request.command, CommandResult.ACCEPTED)], int(message_id)
        return streams, [CommandAck(request.command, CommandResult.DENIED)], None
    after, why = (
        set_interval(streams, int(message_id), request.interval_us)
        if known
        else (streams, "not a message id")
    )
    result = CommandResult.ACCEPTED if why is None else CommandResult.DENIED
    return after, [CommandAck(request.command, result)], None
