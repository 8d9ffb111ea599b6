"""The ground station's MAVLink 2 link to the flight computer: one UDP socket, one dialect.

This is the only module of ``gcs_tools`` that touches pymavlink and sockets. Everything
else talks to the vehicle through :class:`GcsLink` and gets plain dataclasses back
(:class:`Ack`, :class:`ParamValue`, :class:`StatusText`, :class:`Telemetry`), so MAVLink
field names, enum numbers and unit scalings stay in this file.

The flight computer listens on UDP 127.0.0.1:14550 and answers whoever sent to it, so the
link binds an ephemeral local port and sends to that address. While it waits for a message
it keeps a GCS heartbeat going at 1 Hz (the vehicle's failsafe treats a silent ground
station as lost). Messages that arrive while waiting for something else are kept in a
bounded backlog, and every received message is also handed to an optional ``on_message``
callback at the moment it arrives, so a monitor never misses a STATUSTEXT.

Recording: with ``log_path`` every frame sent and received is appended to a ``.tlog``
(8-byte big-endian timestamp in microseconds, then the raw frame). The ground station
stamps its log with the wall clock (``time.time()``), as stock ground stations do; the
vehicle's own logs carry simulated time.
"""

from __future__ import annotations

import math
import select
import socket
import struct
import sys
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from types import ModuleType
from typing import Any

LOOPBACK = "127.0.0.1"
DEFAULT_ADDRESS = (LOOPBACK, 14550)  #: where the flight computer serves ground stations
VEHICLE_SYSTEM_ID = 1  #: the flight computer's MAVLink system id
VEHICLE_COMPONENT_ID = 1  #: MAV_COMP_ID_AUTOPILOT1
HEARTBEAT_PERIOD_S = 1.0  #: GCS heartbeat period while waiting, s
BACKLOG_SIZE = 4096  #: messages kept for later ``wait_for``/``poll`` calls
PARAM_NAME_MAX = 16  #: MAVLink param_id length, characters

_MAX_DATAGRAM = 65535
_STAMP = struct.Struct(">Q")
_FLOAT32 = struct.Struct("<f")

Message = Any  #: a pymavlink message object of the link's dialect


class LinkTimeout(TimeoutError):  # noqa: N818 - a timeout, not a program error
    """Nothing matching arrived in time; the message names what and from where.

    Parameters
    ----------
    what : str
        What was waited for, e.g. ``"COMMAND_ACK for MAV_CMD_F16_ATTITUDE_TARGET"``.
    address : tuple of (str, int)
        The vehicle address waited on.
    waited_s : float
        How long each attempt waited, s (wall clock).
    attempts : int
        How many times the request was sent.
    """

    def __init__(
        self, what: str, address: tuple[str, int], waited_s: float, attempts: int = 1
    ) -> None:
        self.what, self.address, self.waited_s, self.attempts = what, address, waited_s, attempts
        tries = (
            f" after {attempts} attempts of {waited_s:g} s"
            if attempts > 1
            else (f" within {waited_s:g} s")
        )
        super().__init__(f"no {what} from {address[0]}:{address[1]}{tries}")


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


@dataclass(frozen=True, slots=True)
class Telemetry:
    """The newest telemetry of the vehicle, in degrees for display; ``None`` until heard."""

    sim_time_s: float | None = None  #: simulated time of the newest controller status, s
    alpha_deg: float | None = None  #: angle of attack (AOA_SSA), deg
    beta_deg: float | None = None  #: sideslip (AOA_SSA), deg
    phi_deg: float | None = None  #: roll angle (ATTITUDE), deg
    theta_deg: float | None = None  #: pitch angle (ATTITUDE), deg
    psi_deg: float | None = None  #: heading angle (ATTITUDE), deg
    airspeed_m_s: float | None = None  #: airspeed (VFR_HUD), m/s
    altitude_m: float | None = None  #: altitude (VFR_HUD), m
    climb_m_s: float | None = None  #: climb rate (VFR_HUD), m/s
    throttle_pct: float | None = None  #: throttle (VFR_HUD), %
    tracked_deg: tuple[float, float, float] | None = None  #: controller's (alpha, beta, phi), deg
    target_deg: tuple[float, float, float] | None = None  #: target (alpha, beta, phi), deg
    y_c_deg: tuple[float, float, float] | None = None  #: command-filter output, deg
    e1_deg: tuple[float, float, float] | None = None  #: outer tracking error, deg
    surface_deg: tuple[float, float, float] | None = None  #: elevator, aileron, rudder cmd, deg
    controller: str | None = None  #: control law, e.g. "TSMC"
    mode: str | None = None  #: flight mode, e.g. "NORMAL", "HOLD", "WINGS_LEVEL"
    armed: bool | None = None  #: HEARTBEAT armed flag
    sensors_healthy: bool | None = None  #: SYS_STATUS: every enabled sensor healthy
    rejected_samples: int | None = None  #: sensor samples the estimator refused

    @property
    def alpha_now_deg(self) -> float | None:
        """The current angle of attack: the vane's, else the controller's, deg."""
        if self.alpha_deg is not None:
            return self.alpha_deg
        return self.tracked_deg[0] if self.tracked_deg is not None else None


def load_vehicle_dialect() -> ModuleType:
    """The vehicle's generated MAVLink 2 dialect (stock ardupilotmega plus the F-16 messages).

    Returns
    -------
    ModuleType
        The pymavlink module returned by ``autopilot.mavlink.dialect.load_dialect()``.
    """
    from autopilot.mavlink.dialect import load_dialect

    return load_dialect()


# ---------------------------------------------------------------------------- decoding
def _enum_name(msg: Message, enum: str, value: int, prefix: str) -> str:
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
        _enum_name(msg, "MAV_CMD", msg.command, ""),
        _enum_name(msg, "MAV_RESULT", msg.result, "MAV_RESULT_"),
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
        _enum_name(msg, "MAV_SEVERITY", msg.severity, "MAV_SEVERITY_"),
        _text(msg.text),
    )


def _degrees3(values: Iterable[float]) -> tuple[float, float, float]:
    a, b, c = (math.degrees(float(v)) for v in values)
    return a, b, c


def update_telemetry(snapshot: Telemetry, msg: Message) -> Telemetry:
    """The snapshot with what ``msg`` says folded in (other message types change nothing).

    Parameters
    ----------
    snapshot : Telemetry
        The telemetry so far.
    msg : Message
        Any received message; ATTITUDE, AOA_SSA, VFR_HUD, F16_CONTROLLER_STATUS, SYS_STATUS
        and HEARTBEAT are used.

    Returns
    -------
    Telemetry
        The updated snapshot (a new object).
    """
    kind = message_type(msg)
    if kind == "ATTITUDE":
        return replace(
            snapshot,
            phi_deg=math.degrees(msg.roll),
            theta_deg=math.degrees(msg.pitch),
            psi_deg=math.degrees(msg.yaw),
        )
    if kind == "AOA_SSA":  # the stock message carries degrees
        return replace(snapshot, alpha_deg=float(msg.AOA), beta_deg=float(msg.SSA))
    if kind == "VFR_HUD":
        return replace(
            snapshot,
            airspeed_m_s=float(msg.airspeed),
            altitude_m=float(msg.alt),
            climb_m_s=float(msg.climb),
            throttle_pct=float(msg.throttle),
        )
    if kind == "F16_CONTROLLER_STATUS":
        y_c, e1 = _degrees3(msg.y_c), _degrees3(msg.e1)
        return replace(
            snapshot,
            sim_time_s=msg.time_usec * 1e-6,
            target_deg=_degrees3(msg.target),
            y_c_deg=y_c,
            e1_deg=e1,
            tracked_deg=(y_c[0] + e1[0], y_c[1] + e1[1], y_c[2] + e1[2]),
            surface_deg=_degrees3(msg.surface_cmd),
            controller=_enum_name(msg, "F16_CONTROLLER", msg.controller, "F16_CONTROLLER_"),
            mode=_enum_name(msg, "F16_FLIGHT_MODE", msg.mode, "F16_FLIGHT_MODE_"),
            rejected_samples=int(msg.rejected_samples),
        )
    if kind == "SYS_STATUS":
        enabled = int(msg.onboard_control_sensors_enabled)
        healthy = (enabled & int(msg.onboard_control_sensors_health)) == enabled
        return replace(snapshot, sensors_healthy=healthy)
    if kind == "HEARTBEAT" and msg.get_srcComponent() == VEHICLE_COMPONENT_ID:
        armed = bool(int(msg.base_mode) & 128)  # MAV_MODE_FLAG_SAFETY_ARMED
        mode = _enum_name(msg, "F16_FLIGHT_MODE", msg.custom_mode, "F16_FLIGHT_MODE_")
        return replace(snapshot, armed=armed, mode=mode)
    return snapshot


def float32(value: float) -> float:
    """``value`` rounded to the REAL32 the parameter protocol carries."""
    return float(_FLOAT32.unpack(_FLOAT32.pack(value))[0])


# ---------------------------------------------------------------------------- the link
class GcsLink:
    """A ground station's UDP MAVLink 2 link to one vehicle (a shell object: owns a socket).

    Parameters
    ----------
    address : tuple of (str, int)
        The flight computer's ground-station address (it answers the port we send from).
    dialect : module, optional
        pymavlink dialect module; default the vehicle's (:func:`load_vehicle_dialect`).
    system_id, component_id : int
        Our MAVLink identity (255/190, as stock ground stations use).
    log_path : Path or str, optional
        Record every frame sent and received to this ``.tlog`` (wall-clock stamps).
    on_message : callable, optional
        Called with every valid message as it arrives, before anything else sees it.

    Attributes
    ----------
    target_system, target_component : int
        The vehicle's identity, used in commands and parameter requests (1/1).
    malformed : int
        Frames that did not parse.
    """

    target_system = VEHICLE_SYSTEM_ID
    target_component = VEHICLE_COMPONENT_ID

    def __init__(
        self,
        address: tuple[str, int] = DEFAULT_ADDRESS,
        dialect: ModuleType | None = None,
        system_id: int = 255,
        component_id: int = 190,
        log_path: Path | str | None = None,
        on_message: Callable[[Message], None] | None = None,
    ) -> None:
        self._dialect = dialect if dialect is not None else load_vehicle_dialect()
        self._address = (str(address[0]), int(address[1]))
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            # Loopback unless the vehicle is elsewhere: then the user asked for the network.
            local = LOOPBACK if self._address[0] in (LOOPBACK, "localhost") else ""
            self._sock.bind((local, 0))
            self._sock.setblocking(False)
            self._log = None
            if log_path is not None:
                path = Path(log_path)
                path.parent.mkdir(parents=True, exist_ok=True)
                self._log = path.open("wb", buffering=0)
        except BaseException:
            self._sock.close()
            raise
        self._tx = self._dialect.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._rx = self._new_parser()
        self._backlog: deque[Message] = deque(maxlen=BACKLOG_SIZE)
        self._next_heartbeat = 0.0
        self.on_message = on_message
        self.malformed = 0

    # ------------------------------------------------------------------ lifecycle
    @property
    def address(self) -> tuple[str, int]:
        """The vehicle address this link sends to."""
        return self._address

    @property
    def local_address(self) -> tuple[str, int]:
        """The local address the vehicle answers to."""
        host, port = self._sock.getsockname()[:2]
        return host, port

    @property
    def dialect(self) -> ModuleType:
        """The pymavlink dialect module in use."""
        return self._dialect

    def close(self) -> None:
        """Close the socket and the log (idempotent)."""
        self._sock.close()
        if self._log is not None and not self._log.closed:
            self._log.close()

    def __enter__(self) -> GcsLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ transport
    def _record(self, frame: bytes) -> None:
        if self._log is not None:
            self._log.write(_STAMP.pack(int(time.time() * 1e6)) + frame)

    def send(self, msg: Message) -> bytes:
        """Pack ``msg`` as a MAVLink 2 frame, send it to the vehicle and record it.

        Parameters
        ----------
        msg : Message
            A message of the link's dialect.

        Returns
        -------
        bytes
            The frame sent.
        """
        frame = bytes(msg.pack(self._tx))
        self._tx.seq = (self._tx.seq + 1) % 256
        self._record(frame)
        try:
            self._sock.sendto(frame, self._address)
        except ConnectionRefusedError:
            pass  # nobody listening (ICMP unreachable): the wait for an answer reports it
        return frame

    def heartbeat(self) -> None:
        """Send a GCS heartbeat (MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, active)."""
        d = self._dialect
        self.send(
            d.MAVLink_heartbeat_message(
                d.MAV_TYPE_GCS, d.MAV_AUTOPILOT_INVALID, 0, 0, d.MAV_STATE_ACTIVE, 3
            )
        )
        self._next_heartbeat = time.monotonic() + HEARTBEAT_PERIOD_S

    def _keep_alive(self) -> float:
        """Send the heartbeat if due; return seconds until the next one."""
        now = time.monotonic()
        if now >= self._next_heartbeat:
            self.heartbeat()
            now = time.monotonic()
        return self._next_heartbeat - now

    def _receive(self, timeout_s: float) -> list[Message]:
        """Wait up to ``timeout_s`` for a datagram, then drain the socket."""
        ready, _, _ = select.select([self._sock], [], [], max(timeout_s, 0.0))
        out: list[Message] = []
        while ready:
            try:
                data = self._sock.recv(_MAX_DATAGRAM)
            except BlockingIOError:
                break
            except ConnectionRefusedError:
                continue  # an ICMP error queued on the socket; the next datagram may be fine
            except OSError:
                break
            out.extend(self._parse(data))
        return out

    def _new_parser(self) -> Any:
        rx = self._dialect.MAVLink(None, self._tx.srcSystem, self._tx.srcComponent)
        rx.robust_parsing = True
        return rx

    def _parse(self, data: bytes) -> list[Message]:
        try:
            msgs = self._rx.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - any parser failure is a malformed datagram
            msgs = []
            self.malformed += 1
            self._rx = self._new_parser()
        if self._rx.buf_len() > 0:
            # A datagram holds whole frames: a partial one left over would eat the next.
            self.malformed += 1
            self._rx = self._new_parser()
        good = []
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                self.malformed += 1
                continue
            self._record(bytes(msg.get_msgbuf()))
            if self.on_message is not None:
                self.on_message(msg)
            good.append(msg)
        return good

    def poll(self, timeout_s: float) -> list[Message]:
        """Messages received so far: the backlog first, then what the socket holds.

        Waits at most ``timeout_s`` for the first datagram when the backlog is empty, then
        drains without waiting. Sends the GCS heartbeat when it is due.

        Parameters
        ----------
        timeout_s : float
            Longest wait for the first datagram, s (wall clock).

        Returns
        -------
        list of Message
            Valid messages in arrival order (possibly empty).
        """
        self._keep_alive()
        out = list(self._backlog)
        self._backlog.clear()
        out.extend(self._receive(0.0 if out else timeout_s))
        return out

    def take(
        self, msg_type: str | tuple[str, ...], predicate: Callable[[Message], bool] | None = None
    ) -> list[Message]:
        """Remove and return the backlogged messages of ``msg_type`` matching ``predicate``.

        Parameters
        ----------
        msg_type : str or tuple of str
            Message type name(s), e.g. ``"STATUSTEXT"``.
        predicate : callable, optional
            Further condition on the message.

        Returns
        -------
        list of Message
            The matching messages, oldest first.
        """
        types = (msg_type,) if isinstance(msg_type, str) else msg_type
        hits, rest = [], []
        for msg in self._backlog:
            ok = msg.get_type() in types and (predicate is None or predicate(msg))
            (hits if ok else rest).append(msg)
        self._backlog = deque(rest, maxlen=BACKLOG_SIZE)
        return hits

    def wait_for(
        self,
        msg_type: str | tuple[str, ...],
        timeout_s: float,
        predicate: Callable[[Message], bool] | None = None,
    ) -> Message:
        """The first message of ``msg_type`` matching ``predicate``, backlog included.

        Everything else received meanwhile goes to the backlog. The GCS heartbeat keeps
        going at 1 Hz while it waits.

        Parameters
        ----------
        msg_type : str or tuple of str
            Message type name(s) to wait for.
        timeout_s : float
            Longest wait, s (wall clock).
        predicate : callable, optional
            Further condition on the message.

        Returns
        -------
        Message
            The matching message.

        Raises
        ------
        LinkTimeout
            If nothing matching arrived within ``timeout_s``.
        """
        types = (msg_type,) if isinstance(msg_type, str) else msg_type
        for i, msg in enumerate(self._backlog):
            if msg.get_type() in types and (predicate is None or predicate(msg)):
                del self._backlog[i]
                return msg
        deadline = time.monotonic() + timeout_s
        while True:
            to_heartbeat = self._keep_alive()
            remaining = deadline - time.monotonic()
            found = None
            for msg in self._receive(min(remaining, to_heartbeat)):
                if (
                    found is None
                    and msg.get_type() in types
                    and (predicate is None or predicate(msg))
                ):
                    found = msg
                else:
                    self._backlog.append(msg)
            if found is not None:
                return found
            if remaining <= 0.0:
                raise LinkTimeout("/".join(types), self._address, timeout_s)

    # ------------------------------------------------------------------ messages to send
    def _command_long(self, command: int, params: tuple[float, ...], confirmation: int) -> Message:
        p = (tuple(float(v) for v in params) + (0.0,) * 7)[:7]
        return self._dialect.MAVLink_command_long_message(
            self.target_system, self.target_component, command, confirmation % 256, *p
        )

    def target_command(
        self,
        alpha_deg: float,
        beta_deg: float,
        phi_deg: float,
        effective_s: float = 0.0,
        use_user_1: bool = False,
        *,
        confirmation: int = 0,
    ) -> Message:
        """The attitude-target ``COMMAND_LONG``.

        Parameters
        ----------
        alpha_deg, beta_deg, phi_deg : float
            Angle-of-attack, sideslip and roll-angle targets, deg.
        effective_s : float
            Simulated time at which the target takes effect, s (0: now).
        use_user_1 : bool
            Send it as ``MAV_CMD_USER_1`` (as stock ground stations can) instead of the
            dialect's ``MAV_CMD_F16_ATTITUDE_TARGET``.
        confirmation : int
            0 for the first transmission, +1 for each resend.

        Returns
        -------
        Message
            The command, ready for :meth:`send`.
        """
        d = self._dialect
        command = d.MAV_CMD_USER_1 if use_user_1 else d.MAV_CMD_F16_ATTITUDE_TARGET
        return self._command_long(
            command, (alpha_deg, beta_deg, phi_deg, effective_s), confirmation
        )

    def arm_command(self, arm: bool = True, *, confirmation: int = 0) -> Message:
        """The ``MAV_CMD_COMPONENT_ARM_DISARM`` command (param1 = 1 arms, 0 disarms).

        Parameters
        ----------
        arm : bool
            True to arm.
        confirmation : int
            0 for the first transmission, +1 for each resend.

        Returns
        -------
        Message
            The command, ready for :meth:`send`.
        """
        return self._command_long(
            self._dialect.MAV_CMD_COMPONENT_ARM_DISARM, (1.0 if arm else 0.0,), confirmation
        )

    @staticmethod
    def command_id(msg: Message) -> int:
        """The command id of a ``COMMAND_LONG`` built here."""
        return int(msg.command)

    def command_name(self, command: int) -> str:
        """The dialect's name of a command id, e.g. ``"MAV_CMD_USER_1"``."""
        entry = self._dialect.enums["MAV_CMD"].get(command)
        return entry.name if entry is not None else f"command {command}"

    def param_set(self, name: str, value: float) -> Message:
        """A ``PARAM_SET`` of ``name`` to ``value`` (REAL32).

        Parameters
        ----------
        name : str
            Parameter name, at most 16 characters.
        value : float
            New value.

        Returns
        -------
        Message
            The request, ready for :meth:`send`.
        """
        d = self._dialect
        return d.MAVLink_param_set_message(
            self.target_system,
            self.target_component,
            _param_id(name),
            float(value),
            d.MAV_PARAM_TYPE_REAL32,
        )

    def param_request_list(self) -> Message:
        """A ``PARAM_REQUEST_LIST``."""
        return self._dialect.MAVLink_param_request_list_message(
            self.target_system, self.target_component
        )

    def param_request_read(self, name: str = "", index: int = -1) -> Message:
        """A ``PARAM_REQUEST_READ`` by name (``index`` = -1) or by index.

        Parameters
        ----------
        name : str
            Parameter name (used when ``index`` is -1).
        index : int
            Parameter index, or -1 to ask by name.

        Returns
        -------
        Message
            The request, ready for :meth:`send`.
        """
        return self._dialect.MAVLink_param_request_read_message(
            self.target_system, self.target_component, _param_id(name), int(index)
        )


def _param_id(name: str) -> bytes:
    raw = name.encode("ascii")
    if len(raw) > PARAM_NAME_MAX:
        raise ValueError(f"parameter name {name!r} is longer than {PARAM_NAME_MAX} characters")
    return raw


def is_from_vehicle(msg: Message) -> bool:
    """True if ``msg`` comes from the flight computer (system 1, component 1)."""
    return (
        msg.get_srcSystem() == VEHICLE_SYSTEM_ID and msg.get_srcComponent() == VEHICLE_COMPONENT_ID
    )
