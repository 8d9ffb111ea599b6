"""The transport: one UDP socket to the vehicle, heartbeats, a bounded backlog, the .tlog."""

from __future__ import annotations

import select
import socket
import struct
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from gcs_tools.link.messages import (
    VEHICLE_COMPONENT_ID,
    VEHICLE_SYSTEM_ID,
    Message,
    load_vehicle_dialect,
)
from simlink.signing import SignatureVerifier, advance_timestamp, enable_signing

LOOPBACK = "127.0.0.1"
DEFAULT_ADDRESS = (LOOPBACK, 18570)  #: where the flight computer serves ground stations
HEARTBEAT_PERIOD_S = 1.0  #: GCS heartbeat period while waiting, s
BACKLOG_SIZE = 4096  #: messages kept for later ``wait_for``/``poll`` calls
PARAM_NAME_MAX = 16  #: MAVLink param_id length, characters

_MAX_DATAGRAM = 65535
_STAMP = struct.Struct(">Q")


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
    signing_key : bytes, optional
        Sign every frame sent (MAVLink 2 message signing, link id 0) and accept only
        frames signed with this key (checked before parsing; see :mod:`simlink.signing`).

    Attributes
    ----------
    target_system, target_component : int
        The vehicle's identity, used in commands and parameter requests (1/1).
    malformed : int
        Frames that did not parse.
    verifier : SignatureVerifier or None
        Signed links: what was accepted and refused, by reason.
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
        signing_key: bytes | None = None,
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
        self.verifier: SignatureVerifier | None = None
        if signing_key is not None:
            enable_signing(self._tx, signing_key, 0, time.time())
            self.verifier = SignatureVerifier(signing_key, time.time)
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
    def signed(self) -> bool:
        """True if the link signs what it sends and verifies what it receives."""
        return self.verifier is not None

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
        if self.verifier is not None:
            advance_timestamp(self._tx, time.time())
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
        # No key for the parser: the verifier checks signatures before it (pymavlink's own
        # check can be locked out by one forged far-future frame).
        rx = self._dialect.MAVLink(None, self._tx.srcSystem, self._tx.srcComponent)
        rx.robust_parsing = True
        return rx

    def _parse(self, data: bytes) -> list[Message]:
        if self.verifier is not None:
            data = self.verifier.filter_datagram(data)
            if not data:
                return []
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

    def speed_command(self, airspeed_m_s: float, *, confirmation: int = 0) -> Message:
        """The ``MAV_CMD_DO_CHANGE_SPEED`` of an airspeed target (param 3 = -1: no throttle).

        Parameters
        ----------
        airspeed_m_s : float
            Airspeed target, m/s (-1: no change, -2: back to the vehicle's default).
        confirmation : int
            0 for the first transmission, +1 for each resend.

        Returns
        -------
        Message
            The command, ready for :meth:`send`.
        """
        speed_type_airspeed = 0.0  # common.xml SPEED_TYPE_AIRSPEED
        return self._command_long(
            self._dialect.MAV_CMD_DO_CHANGE_SPEED,
            (speed_type_airspeed, airspeed_m_s, -1.0),
            confirmation,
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
