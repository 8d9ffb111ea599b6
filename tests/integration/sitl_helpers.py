"""Helpers of the integration tests: a plant and a flight computer as real processes.

Both children run on loopback with ephemeral ports (``--port 0``, ``--gcs-port 0``); each
prints its ready line and the launcher waits for it. A pair is always stopped at teardown,
whatever the test did, and when a test fails the tails of the children's standard error are
added to its report.
"""

from __future__ import annotations

import json
import math
import select
import signal
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autopilot.mavlink.dialect import load_dialect
from gcs_tools.link import GcsLink, Message, Telemetry, update_telemetry
from gcs_tools.processes import Child, start_child, stop_children, udp_ports_of
from simlink.signing import advance_timestamp, enable_signing, generate_key, read_key, write_key

LOOPBACK = "127.0.0.1"
LINK_TIMEOUT_S = 30.0  #: wall-clock guard on anything awaited from a child (only hit on failure)
RUN_TIMEOUT_S = 240.0  #: wall-clock guard on a whole child run
AUTOPILOT_MAX_RUNTIME_S = 300.0  #: an orphaned flight computer stops by itself after this

ACTIVE: list[SitlPair] = []  #: pairs running now, for the failure report


@dataclass
class SitlPair:
    """A running plant and flight computer, and a ground-station link to the latter."""

    plant: Child  #: the plant process
    autopilot: Child  #: the flight-computer process
    run_dir: Path  #: where reports, logs and stderr files go
    link: GcsLink | None = None  #: ground-station link to the flight computer
    key_file: Path | None = None  #: the ground-station link's key (None: --insecure)
    _closed: bool = field(default=False, repr=False)

    @property
    def plant_address(self) -> tuple[str, int]:
        """The plant's UDP address (from its ready line)."""
        assert self.plant.address is not None
        return self.plant.address

    @property
    def gcs_address(self) -> tuple[str, int]:
        """The flight computer's ground-station address (from its ready line)."""
        assert self.autopilot.address is not None
        return self.autopilot.address

    @property
    def autopilot_plant_port(self) -> int:
        """The flight computer's own plant-link port (its one UDP port besides the GCS's)."""
        others = udp_ports_of(self.autopilot.process.pid) - {self.gcs_address[1]}
        assert len(others) == 1, others
        (port,) = others
        return port

    @property
    def signing_key(self) -> bytes | None:
        """The ground-station link's key (None: the link is unsigned)."""
        return None if self.key_file is None else read_key(self.key_file)

    @property
    def children(self) -> list[Child]:
        """Both processes, flight computer first (it is stopped first)."""
        return [self.autopilot, self.plant]

    def wait_plant_exit(self, timeout_s: float = RUN_TIMEOUT_S) -> int:
        """Wait for the plant to end its run by itself; return its exit code."""
        return self.plant.process.wait(timeout_s)

    def stop(self) -> None:
        """Close the link and stop both children (SIGINT, then SIGKILL); idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.link is not None:
                self.link.close()
        finally:
            stop_children(self.children)
            if self in ACTIVE:
                ACTIVE.remove(self)

    def plant_report(self) -> dict[str, Any]:
        """The plant's report JSON (written when it ends)."""
        return _read_json(self.run_dir / "plant.json")

    def autopilot_report(self) -> dict[str, Any]:
        """The flight computer's report JSON (written when it is stopped)."""
        return _read_json(self.run_dir / "autopilot.json")

    def stderr_tails(self, lines: int = 40) -> list[tuple[str, str]]:
        """(title, text) of each child's standard error tail."""
        return [(f"{c.name} stderr ({c.stderr_path})", c.stderr_tail(lines)) for c in self.children]


def _read_json(path: Path) -> dict[str, Any]:
    assert path.exists(), f"{path} was not written"
    return json.loads(path.read_text())


def plant_args(
    run_dir: Path,
    *,
    realtime: bool,
    duration_s: float | None,
    seed: int,
    sets: tuple[str, ...] = (),
) -> list[str]:
    """Arguments of ``python -m sitl_plant run`` for the paper's trim (200 m/s, 4000 m)."""
    args = [
        "-m",
        "sitl_plant",
        "run",
        "--port",
        "0",
        "--host",
        LOOPBACK,
        "--loading",
        "paper",
        "--airspeed-m-s",
        "200",
        "--altitude-m",
        "4000",
        "--seed",
        str(seed),
        "--report",
        str(run_dir / "plant.json"),
    ]
    if duration_s is not None:
        args += ["--duration-s", repr(float(duration_s))]
    if realtime:
        args.append("--realtime")
    for item in sets:
        args += ["--set", item]
    return args


def autopilot_args(
    run_dir: Path,
    plant: tuple[str, int],
    *,
    realtime: bool,
    wait_arm: bool,
    sets: tuple[str, ...] = (),
    key_file: Path | None = None,
    announce: tuple[str, int] | None = None,
) -> list[str]:
    """Arguments of ``python -m autopilot run`` against ``plant`` (paper loading onboard).

    The ground-station link is signed with ``key_file``, or unsigned (``--insecure``)
    without one. The flight computer announces its telemetry to ``announce`` (default:
    nowhere, so that parallel tests stay apart).
    """
    args = [
        "-m",
        "autopilot",
        "run",
        "--plant",
        f"{plant[0]}:{plant[1]}",
        "--host",
        LOOPBACK,
        "--gcs-port",
        "0",
        "--gcs-announce",
        "none" if announce is None else f"{announce[0]}:{announce[1]}",
        "--log-dir",
        str(run_dir),
        "--report",
        str(run_dir / "autopilot.json"),
        "--max-runtime-s",
        repr(AUTOPILOT_MAX_RUNTIME_S),
        "--set",
        'onboard_model.loading="paper"',
    ]
    if realtime:
        args.append("--realtime")
    if wait_arm:
        args.append("--wait-arm")
    args += ["--insecure"] if key_file is None else ["--signing-key", str(key_file)]
    for item in sets:
        args += ["--set", item]
    return args


def launch_pair(
    run_dir: Path,
    *,
    realtime: bool = False,
    duration_s: float | None = 3600.0,
    seed: int = 1,
    wait_arm: bool = False,
    plant_sets: tuple[str, ...] = (),
    autopilot_sets: tuple[str, ...] = (),
    link: bool = True,
    signed: bool = True,
    key: bytes | None = None,
    announce: tuple[str, int] | None = None,
) -> SitlPair:
    """Start a plant, then a flight computer against it; optionally connect a GcsLink.

    Parameters
    ----------
    run_dir : Path
        Folder for reports, logs (``--log-dir``) and stderr files.
    realtime : bool
        Both in real time instead of lockstep.
    duration_s : float or None
        The plant's simulated duration (None: until stopped).
    seed : int
        The plant's noise seed.
    wait_arm : bool
        The flight computer waits for a ground station to arm it.
    plant_sets, autopilot_sets : tuple of str
        Extra ``--set KEY=VALUE`` of each child.
    link : bool
        Open a :class:`GcsLink` and wait for the flight computer's first heartbeat.
    signed : bool
        Sign the ground-station link with a new key (``gcs.key`` in ``run_dir``), as
        ``f16-sitl run`` does; False starts the flight computer ``--insecure``.
    key : bytes, optional
        The key to sign with instead of a new one.
    announce : tuple of (str, int), optional
        A ground station's port the flight computer sends its telemetry to unasked
        (``--gcs-announce``; default none).

    Returns
    -------
    SitlPair
        Running; stop it with :meth:`SitlPair.stop`.
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    key_file = run_dir / "gcs.key" if signed else None
    if key_file is not None:
        write_key(key_file, generate_key() if key is None else key, overwrite=True)
    plant = start_child(
        "plant",
        plant_args(run_dir, realtime=realtime, duration_s=duration_s, seed=seed, sets=plant_sets),
        run_dir,
    )
    try:
        assert plant.address is not None
        autopilot = start_child(
            "autopilot",
            autopilot_args(
                run_dir,
                plant.address,
                realtime=realtime,
                wait_arm=wait_arm,
                sets=autopilot_sets,
                key_file=key_file,
                announce=announce,
            ),
            run_dir,
        )
    except BaseException:
        stop_children([plant])
        raise
    pair = SitlPair(plant, autopilot, run_dir, key_file=key_file)
    ACTIVE.append(pair)
    if link:
        try:
            pair.link = GcsLink(
                pair.gcs_address, log_path=run_dir / "gcs.tlog", signing_key=pair.signing_key
            )
            pair.link.wait_for("HEARTBEAT", LINK_TIMEOUT_S, from_vehicle)
        except BaseException:
            pair.stop()
            raise
    return pair


# ------------------------------------------------------------------------- message helpers
AnswerHook = Callable[[int, Any, tuple[str, int]], bool]
"""``hook(n, msg, fc_address)`` for the n-th ``HIL_ACTUATOR_CONTROLS``: True to forward it."""


class PlantLinkRelay:
    """Forwards datagrams both ways between a flight computer and a plant, on a thread.

    The flight computer is pointed at :attr:`address`; the plant sees the relay's other
    socket as its peer. Every ``HIL_ACTUATOR_CONTROLS`` on its way to the plant is parsed
    and handed to ``on_answer`` before it is forwarded, which decides whether it is.
    """

    def __init__(self, plant_address: tuple[str, int], on_answer: AnswerHook) -> None:
        self.plant_address = plant_address
        self.on_answer = on_answer
        self.answers = 0  #: answers seen so far
        self.fc_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.fc_side.bind((LOOPBACK, 0))
        self.plant_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.plant_side.bind((LOOPBACK, 0))
        self._rx = load_dialect().MAVLink(None, srcSystem=250, srcComponent=1)
        self._rx.robust_parsing = True
        self._fc_address: tuple[str, int] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @property
    def address(self) -> tuple[str, int]:
        """Where the flight computer should send its plant traffic."""
        return self.fc_side.getsockname()[:2]

    def _from_fc(self, data: bytes, fc_address: tuple[str, int]) -> bool:
        forward = True
        for msg in self._rx.parse_buffer(data) or []:
            if msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                self.answers += 1
                forward = self.on_answer(self.answers, msg, fc_address) and forward
        return forward

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fc_side, self.plant_side], [], [], 0.1)
            if self.fc_side in ready:
                data, self._fc_address = self.fc_side.recvfrom(65535)
                if self._from_fc(data, self._fc_address):
                    self.plant_side.sendto(data, self.plant_address)
            if self.plant_side in ready:
                data, _ = self.plant_side.recvfrom(65535)
                if self._fc_address is not None:
                    self.fc_side.sendto(data, self._fc_address)

    def close(self) -> None:
        """Stop forwarding and close both sockets."""
        self._stop.set()
        self._thread.join(5.0)
        self.fc_side.close()
        self.plant_side.close()


def fly_through_relay(
    run_dir: Path, duration_s: float, on_answer: AnswerHook
) -> tuple[SitlPair, PlantLinkRelay]:
    """A lockstep plant (seed 1) and flight computer through a relay, flown to the end.

    The relay is closed and the pair stopped on return; their reports are in ``run_dir``.
    """
    plant = start_child(
        "plant", plant_args(run_dir, realtime=False, duration_s=duration_s, seed=1), run_dir
    )
    assert plant.address is not None
    relay = PlantLinkRelay(plant.address, on_answer)
    try:
        autopilot = start_child(
            "autopilot",
            autopilot_args(run_dir, relay.address, realtime=False, wait_arm=False),
            run_dir,
        )
    except BaseException:
        relay.close()
        stop_children([plant])
        raise
    pair = SitlPair(plant, autopilot, run_dir)
    ACTIVE.append(pair)
    try:
        assert pair.wait_plant_exit() == 0
    finally:
        pair.stop()
        relay.close()
    return pair, relay


def from_vehicle(msg: Message) -> bool:
    """True for messages of the flight computer (system 1, component 1)."""
    return msg.get_srcSystem() == 1 and msg.get_srcComponent() == 1


def watch(
    link: GcsLink,
    until: Callable[[Message], bool],
    timeout_s: float = LINK_TIMEOUT_S,
    on_message: Callable[[Message], None] | None = None,
) -> Message:
    """Poll ``link`` (its heartbeat keeps going) until a message satisfies ``until``.

    Every message polled is passed to ``on_message`` first. Raises AssertionError naming
    the wait when ``timeout_s`` (wall clock) passes.
    """
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for msg in link.poll(min(0.2, max(deadline - time.monotonic(), 0.0))):
            if on_message is not None:
                on_message(msg)
            if until(msg):
                return msg
    raise AssertionError(
        f"nothing satisfying {getattr(until, '__name__', until)} came in {timeout_s:g} s"
    )


class TelemetryWatch:
    """Folds the vehicle's telemetry into a :class:`Telemetry` snapshot while polling."""

    def __init__(self) -> None:
        self.now = Telemetry()

    def __call__(self, msg: Message) -> None:
        if from_vehicle(msg):
            self.now = update_telemetry(self.now, msg)

    def sim_time_s(self) -> float:
        """Newest simulated time heard (controller status), s; -inf before any."""
        return -math.inf if self.now.sim_time_s is None else self.now.sim_time_s


def wait_sim_time(
    link: GcsLink, tele: TelemetryWatch, t_s: float, timeout_s: float = LINK_TIMEOUT_S
) -> None:
    """Wait until the controller status reports simulated time >= ``t_s``."""

    def reached(msg: Message) -> bool:
        return tele.sim_time_s() >= t_s

    reached.__name__ = f"simulated time >= {t_s:g} s"
    watch(link, reached, timeout_s, tele)


def is_type(
    kind: str, predicate: Callable[[Message], bool] | None = None
) -> Callable[[Message], bool]:
    """A predicate: a message of the vehicle of type ``kind`` (and ``predicate``)."""

    def match(msg: Message) -> bool:
        return (
            msg.get_type() == kind and from_vehicle(msg) and (predicate is None or predicate(msg))
        )

    match.__name__ = kind
    return match


def sigint_as_at_a_terminal() -> None:
    """``preexec_fn`` of a child a test stops with SIGINT: the signal's default action.

    pytest-xdist's workers ignore SIGINT, and a child inherits an ignored signal: Python
    then installs no ``KeyboardInterrupt`` handler and a Rerun binary never hears it.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


# ------------------------------------------------------------------------- raw UDP helpers
class RawPeer:
    """A plain UDP socket speaking the vehicle's dialect: it sends only when told to.

    Unlike :class:`GcsLink` it never sends a heartbeat by itself, so a test can keep it
    silent while it still reads what the flight computer sends (the vehicle answers every
    peer it heard from in the last 10 s). With ``key`` it signs what it sends (its receive
    side checks nothing).
    """

    def __init__(
        self,
        address: tuple[str, int],
        system_id: int = 255,
        component_id: int = 190,
        key: bytes | None = None,
    ) -> None:
        from autopilot.mavlink.dialect import load_dialect

        self.dialect = load_dialect()
        self.address = address
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((LOOPBACK, 0))
        self.sock.setblocking(False)
        self.tx = self.dialect.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self.rx = self.dialect.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self.rx.robust_parsing = True
        if key is not None:
            enable_signing(self.tx, key, 0, time.time())

    def pack(self, msg: Message) -> bytes:
        """The MAVLink 2 frame of ``msg`` from our identity (signed if we have a key)."""
        if self.tx.signing.sign_outgoing:
            advance_timestamp(self.tx, time.time())
        frame = bytes(msg.pack(self.tx))
        self.tx.seq = (self.tx.seq + 1) % 256
        return frame

    def send(self, msg: Message) -> None:
        """Send one message."""
        self.sock.sendto(self.pack(msg), self.address)

    def heartbeat(self) -> None:
        """Send one GCS heartbeat."""
        d = self.dialect
        self.send(
            d.MAVLink_heartbeat_message(
                d.MAV_TYPE_GCS, d.MAV_AUTOPILOT_INVALID, 0, 0, d.MAV_STATE_ACTIVE, 3
            )
        )

    def receive(self, timeout_s: float) -> list[Message]:
        """Wait up to ``timeout_s`` for a datagram, then everything waiting; valid messages."""
        ready, _, _ = select.select([self.sock], [], [], max(timeout_s, 0.0))
        out: list[Message] = []
        while ready:
            try:
                data = self.sock.recv(65535)
            except (BlockingIOError, ConnectionRefusedError):
                break
            msgs = self.rx.parse_buffer(data) or []
            out.extend(m for m in msgs if m.get_type() != "BAD_DATA")
        return out

    def wait(
        self,
        until: Callable[[Message], bool],
        timeout_s: float = LINK_TIMEOUT_S,
        on_message: Callable[[Message], None] | None = None,
    ) -> Message:
        """Read (never send) until a message satisfies ``until``; AssertionError on timeout."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for msg in self.receive(min(0.2, max(deadline - time.monotonic(), 0.0))):
                if on_message is not None:
                    on_message(msg)
                if until(msg):
                    return msg
        raise AssertionError(
            f"nothing satisfying {getattr(until, '__name__', until)} came in {timeout_s:g} s"
        )

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


def udp_queue(port: int) -> tuple[int, int]:
    """(bytes waiting in the receive queue, datagrams dropped) of the socket bound to ``port``."""
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        fields = line.split()
        if int(fields[1].rsplit(":", 1)[1], 16) == port:
            return int(fields[4].split(":")[1], 16), int(fields[12])
    raise LookupError(f"no UDP socket bound to port {port}")
