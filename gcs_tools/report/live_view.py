"""A live view: the telemetry that reaches the ground station, streamed to a Rerun viewer.

The ground station's receive loop hands every message to :meth:`LiveView.on_message`,
which only puts it in a bounded queue (the oldest is dropped, and counted, when the queue
is full) and returns; a thread of its own turns the queue into Rerun column batches. So
neither the flight nor the ground station ever waits on the viewer.

The entity paths and units are the recorded ``.rrd``'s (:mod:`gcs_tools.report.rerun_log`,
one function per message kind, shared by both): ``ATTITUDE`` and ``AOA_SSA`` give
``/estimate/*``, ``F16_CONTROLLER_STATUS`` gives ``/command/*``, ``/controller/*``,
``/surface/command/*`` and ``/status/mode``, all on the ``sim_time`` timeline (the
messages' own simulated time). The true state (``/state``, ``/error/e1``, the 3-D
aircraft) and the actual surfaces travel on the plant link only, so the live view does not
have them; the recording made from the run folder afterwards does.

Where it goes: a Rerun gRPC address given by the user (``rerun+http://HOST:PORT/proxy``,
``HOST:PORT`` or a port on 127.0.0.1), or a viewer spawned here on 127.0.0.1:9876 (one
already listening there is used as it is). If none can be reached, :func:`open_live_view`
says so in one line and returns ``None``: the run goes on without it.
"""

from __future__ import annotations

import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO
from urllib.parse import urlsplit

import numpy as np
import rerun as rr

from autopilot.mavlink import codec
from gcs_tools.link import LOOPBACK, Message, is_from_vehicle, message_type
from gcs_tools.report.rerun_log import (
    Channel,
    aoa_ssa_channels,
    attitude_channels,
    controller_status_channels,
    flight_blueprint,
    log_channel_styles,
    new_recording,
    send_channels,
    surface_command_channels,
)

SPAWN = "spawn"  #: ``--rerun`` without an address: spawn a viewer (or use the one listening)
VIEWER_PORT = 9876  #: where a spawned viewer listens (on 127.0.0.1), Rerun's default
QUEUE_SIZE = 4096  #: messages waiting for the viewer thread; beyond it the oldest is dropped
CONNECT_TIMEOUT_S = 1.0  #: wait for the viewer's port to accept a connection, s
SPAWN_TIMEOUT_S = 20.0  #: wait for a spawned viewer to listen, s
SEND_PERIOD_S = 0.1  #: the viewer thread sends at most this often (one batch per kind), s
CLOSE_TIMEOUT_S = 5.0  #: at the end, wait this long for the queue to reach the viewer, s
_SCHEMES = ("rerun", "rerun+http", "rerun+https")
_STATUS_FIELDS = (
    "target_rad",
    "y_c_rad",
    "e1_rad",
    "s",
    "m1_hat",
    "m2_hat",
    "u1_rad",
    "u2_rad",
    "surface_cmd_rad",
)


class LiveViewUnavailable(RuntimeError):  # noqa: N818 - a condition reported in one line
    """No viewer can be reached; the message says why."""


# ------------------------------------------------------------------------- message kinds
def _attitude_row(msg: Message) -> tuple[float, list[float]]:
    row = [msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed]
    return msg.time_boot_ms * 1e-3, row


def _aoa_ssa_row(msg: Message) -> tuple[float, list[float]]:  # the message carries degrees
    return msg.time_usec * 1e-6, [math.radians(msg.AOA), math.radians(msg.SSA)]


def _status_row(msg: Message) -> tuple[float, list[float]]:
    st = codec.decode_controller_status(msg)
    values = np.concatenate([getattr(st, name) for name in _STATUS_FIELDS])
    return st.time_us * 1e-6, [*values.tolist(), float(st.mode)]


def _status_channels(rows: np.ndarray) -> list[Channel]:
    fields = {name: rows[:, 3 * i : 3 * i + 3] for i, name in enumerate(_STATUS_FIELDS)}
    return [
        *controller_status_channels(fields, rows[:, -1]),
        *surface_command_channels(fields["surface_cmd_rad"]),
    ]


_Row = Callable[[Message], tuple[float, list[float]]]
_Channels = Callable[[np.ndarray], list[Channel]]
#: Per message kind: (time s and values of one message, channels of the stacked rows).
MESSAGE_KINDS: dict[str, tuple[_Row, _Channels]] = {
    "ATTITUDE": (_attitude_row, attitude_channels),
    "AOA_SSA": (_aoa_ssa_row, aoa_ssa_channels),
    "F16_CONTROLLER_STATUS": (_status_row, _status_channels),
}


def message_channels(messages: list[Message]) -> list[tuple[np.ndarray, list[Channel]]]:
    """The channels of received messages, one column batch per message kind.

    Parameters
    ----------
    messages : list of Message
        Messages of the kinds in :data:`MESSAGE_KINDS` (others are ignored).

    Returns
    -------
    list of (numpy.ndarray, list of Channel)
        Per kind present: the (n,) simulated times, s, and its channels (the recording's
        entity paths, display units).
    """
    rows: dict[str, tuple[list[float], list[list[float]]]] = {}
    for msg in messages:
        kind = message_type(msg)
        if kind not in MESSAGE_KINDS:
            continue
        t_s, values = MESSAGE_KINDS[kind][0](msg)
        times, table = rows.setdefault(kind, ([], []))
        times.append(t_s)
        table.append(values)
    return [
        (np.asarray(times), MESSAGE_KINDS[kind][1](np.asarray(table, dtype=float)))
        for kind, (times, table) in rows.items()
    ]


# ------------------------------------------------------------------------- the stream
@dataclass(frozen=True, slots=True)
class LiveViewCounts:
    """What the live view did with the messages it was handed."""

    queued: int  #: telemetry messages put in the queue
    dropped: int  #: of those, dropped because the queue was full (the oldest first)
    sent: int  #: of those, sent to the viewer


class LiveView:
    """A bounded queue of ground-station messages and the thread that streams them.

    Parameters
    ----------
    rec : rerun.RecordingStream
        The recording, with its sink already set (a viewer, or a file in tests).
    where : str
        Where it streams to, for the closing line.
    queue_size : int
        Messages kept waiting at most; a new one beyond it drops the oldest.
    out : TextIO, optional
        Where the closing line goes; ``None``: nowhere.
    """

    def __init__(
        self,
        rec: rr.RecordingStream,
        where: str,
        queue_size: int = QUEUE_SIZE,
        out: TextIO | None = None,
    ) -> None:
        self._rec, self.where, self._size, self._out = rec, where, queue_size, out
        self._queue: deque[Message] = deque()
        self._cond = threading.Condition()
        self._closing = False
        self._failed: str | None = None
        self._styled: set[str] = set()
        self._queued = self._dropped = self._sent = 0
        self._thread = threading.Thread(target=self._run, name="rerun-live-view", daemon=True)
        self._thread.start()

    def on_message(self, msg: Message) -> None:
        """Queue a received message if it is telemetry of the vehicle; never waits.

        Parameters
        ----------
        msg : Message
            Any message the ground station received.
        """
        if message_type(msg) not in MESSAGE_KINDS or not is_from_vehicle(msg):
            return
        with self._cond:
            if self._closing or self._failed is not None:
                return
            if len(self._queue) >= self._size:
                self._queue.popleft()
                self._dropped += 1
            self._queue.append(msg)
            self._queued += 1
            self._cond.notify()

    @property
    def counts(self) -> LiveViewCounts:
        """Messages queued, dropped and sent so far."""
        with self._cond:
            return LiveViewCounts(self._queued, self._dropped, self._sent)

    def _run(self) -> None:
        next_send = 0.0
        while True:
            with self._cond:
                while not self._queue and not self._closing:
                    self._cond.wait()
                # Gather for up to SEND_PERIOD_S: fewer, larger chunks for the viewer.
                self._cond.wait_for(
                    lambda: self._closing, timeout=max(next_send - time.monotonic(), 0.0)
                )
                batch, self._queue = list(self._queue), deque()
            next_send = time.monotonic() + SEND_PERIOD_S
            if not batch:
                return  # closing, and everything queued has been sent
            try:
                self._send(batch)
            except Exception as exc:  # noqa: BLE001 - the viewer must never stop the run
                with self._cond:
                    self._failed = f"{type(exc).__name__}: {exc}"
                    self._queue.clear()
                return
            with self._cond:
                self._sent += len(batch)

    def _send(self, batch: list[Message]) -> None:
        for time_s, channels in message_channels(batch):
            new = [c for c in channels if c[0] not in self._styled]
            if new:
                log_channel_styles(self._rec, new)
                self._styled.update(c[0] for c in new)
            send_channels(self._rec, time_s, channels)

    def close(self, timeout_s: float = CLOSE_TIMEOUT_S) -> LiveViewCounts:
        """Send what is queued (waiting at most ``timeout_s``), then disconnect.

        Parameters
        ----------
        timeout_s : float
            Longest wait for the queue and the viewer, s (wall clock).

        Returns
        -------
        LiveViewCounts
            The final counts (also printed in one line to ``out``).
        """
        with self._cond:
            self._closing = True
            self._cond.notify()
        deadline = time.monotonic() + timeout_s
        self._thread.join(timeout_s)
        try:
            self._rec.flush(timeout_sec=max(deadline - time.monotonic(), 0.0))
            self._rec.disconnect()
        except Exception as exc:  # noqa: BLE001 - a viewer gone is said, never raised
            with self._cond:
                self._failed = self._failed or f"{type(exc).__name__}: {exc}"
        counts = self.counts
        if self._out is not None:
            failed = "" if self._failed is None else f"; the viewer was lost ({self._failed})"
            print(
                f"live view: {counts.sent} of {counts.queued} telemetry messages sent to "
                f"{self.where}, {counts.dropped} dropped{failed}",
                file=self._out,
                flush=True,
            )
        return counts


# ------------------------------------------------------------------------- the viewer
def viewer_url(text: str) -> str:
    """The Rerun gRPC URL of an address: a URL, ``HOST:PORT``, a port, or :data:`SPAWN`.

    Parameters
    ----------
    text : str
        ``rerun+http://HOST:PORT/proxy`` (also ``rerun://``, ``rerun+https://``),
        ``HOST:PORT``, ``PORT`` (on 127.0.0.1) or ``spawn``.

    Returns
    -------
    str
        The URL (``SPAWN`` unchanged).

    Raises
    ------
    ValueError
        If it is none of these (the message says what is accepted).
    """
    if text == SPAWN:
        return text
    if text.isdigit():
        text = f"{LOOPBACK}:{text}"
    if "://" not in text:
        text = f"rerun+http://{text}/proxy"
    parts = urlsplit(text)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in _SCHEMES or not parts.hostname or port is None or not 0 < port < 65536:
        raise ValueError(
            f"{text!r}: expected rerun+http://HOST:PORT/proxy, HOST:PORT or a port number"
        )
    return text


def _address(url: str) -> tuple[str, int]:
    parts = urlsplit(url)
    assert parts.hostname is not None and parts.port is not None
    return parts.hostname, parts.port


def _reachable(address: tuple[str, int]) -> str | None:
    """None if something accepts TCP connections at ``address``; else why not."""
    try:
        with socket.create_connection(address, timeout=CONNECT_TIMEOUT_S):
            return None
    except OSError as exc:
        return exc.strerror or type(exc).__name__


def _rerun_executable() -> str | None:
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.exists() else shutil.which("rerun")


def spawn_viewer(port: int = VIEWER_PORT) -> str:
    """Start a Rerun viewer listening on 127.0.0.1:``port`` (it outlives this process).

    A viewer already listening there is used as it is.

    Parameters
    ----------
    port : int
        The viewer's gRPC port.

    Returns
    -------
    str
        Its URL, ``rerun+http://127.0.0.1:PORT/proxy``.

    Raises
    ------
    LiveViewUnavailable
        No display to open it on (Linux), no ``rerun`` executable, or it exited or did not
        listen within :data:`SPAWN_TIMEOUT_S`.
    """
    url = f"rerun+http://{LOOPBACK}:{port}/proxy"
    if _reachable((LOOPBACK, port)) is None:
        return url
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise LiveViewUnavailable("no display to open a Rerun viewer on (DISPLAY is not set)")
    exe = _rerun_executable()
    if exe is None:
        raise LiveViewUnavailable("no rerun executable found to spawn a viewer")
    errors = tempfile.TemporaryFile()
    viewer = subprocess.Popen(
        [exe, "--port", str(port), "--bind", LOOPBACK],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=errors,
        start_new_session=True,  # the viewer stays open after the run
        env={**os.environ, "RERUN_APP_ONLY": "true"},
    )
    deadline = time.monotonic() + SPAWN_TIMEOUT_S
    while _reachable((LOOPBACK, port)) is not None:
        code = viewer.poll()
        if code is not None:
            errors.seek(0)
            lines = errors.read().decode(errors="replace").strip().splitlines()
            why = lines[-1] if lines else "no message"
            raise LiveViewUnavailable(f"the Rerun viewer exited with code {code}: {why}")
        if time.monotonic() > deadline:
            viewer.kill()
            raise LiveViewUnavailable(f"the Rerun viewer did not listen within {SPAWN_TIMEOUT_S} s")
        time.sleep(0.05)
    return url


def open_live_view(
    target: str,
    recording_name: str,
    out: TextIO | None = None,
    verbose: bool = True,
) -> LiveView | None:
    """Open the live view, or say in one line why there is none and return ``None``.

    Parameters
    ----------
    target : str
        A viewer URL (:func:`viewer_url`) or :data:`SPAWN`.
    recording_name : str
        The name the viewer shows; it also gives the recording id
        (:func:`~gcs_tools.report.rerun_log.recording_id`), the one the run's ``.rrd`` has.
    out : TextIO, optional
        Where the lines go (default: standard error).
    verbose : bool
        Also print where it streams, and the counts at the end.

    Returns
    -------
    LiveView or None
        Streaming; ``None`` if no viewer can be reached.
    """
    out = sys.stderr if out is None else out

    def unavailable(why: str) -> None:
        print(f"live view: {why}; flying on without it", file=out, flush=True)

    rec = new_recording(recording_name)
    if not rec.is_enabled():
        unavailable("Rerun logging is switched off in this process (RERUN=off)")
        return None
    try:
        url = spawn_viewer() if target == SPAWN else viewer_url(target)
    except (LiveViewUnavailable, OSError) as exc:
        unavailable(str(exc))
        return None
    why = _reachable(_address(url))
    if why is not None:
        unavailable(f"no Rerun viewer at {url} ({why})")
        return None
    try:
        rec.connect_grpc(url)
        rec.send_recording_name(recording_name)
        rec.send_blueprint(flight_blueprint())
    except Exception as exc:  # noqa: BLE001 - no viewer must never stop a run
        unavailable(f"cannot stream to {url} ({type(exc).__name__}: {exc})")
        return None
    if verbose:
        print(f"live view: streaming the ground-station telemetry to {url}", file=out, flush=True)
    return LiveView(rec, url, out=out if verbose else None)


__all__ = [
    "MESSAGE_KINDS",
    "SPAWN",
    "LiveView",
    "LiveViewCounts",
    "LiveViewUnavailable",
    "message_channels",
    "open_live_view",
    "spawn_viewer",
    "viewer_url",
]
