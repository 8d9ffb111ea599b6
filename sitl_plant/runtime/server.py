"""The plant process: the F-16 behind a MAVLink 2 endpoint, in lockstep or in real time.

Per frame it reads as the physics (``sitl_plant.simulation.frame.advance_frame``: servos,
forces, rigid body, sensors) between a decode and an encode. Lockstep: the plant is the
clock; it sends the frame for ``t`` and advances only when ``HIL_ACTUATOR_CONTROLS`` for
``t`` arrives, resending the frame on a short timeout. A silent peer is paused, not failed,
as long as its port is open: from a second of silence on the plant probes the peer (an empty
datagram on a connected socket; a closed port answers with ICMP port unreachable, which
the socket reports as ECONNREFUSED), so a dead flight computer is named within about a
second, while a paused one (SIGSTOP, a debugger, a blacked-out link) is waited for up to
``watchdog_s`` (two minutes by default). Either way the run ends with a StallError naming
the peer and the ``time_usec`` it waited for. Real time: one frame per period on absolute
deadlines, flown with the newest command; a ``TIMESYNC`` request (the flight computer's
latency probe) is answered at once with the plant's simulated time.

In lockstep on an unsigned link the periods between two frames are flown in the compiled
frame lane (:mod:`sitl_plant.runtime.frame_lane`): the answer's bytes in, the next frame's
bytes out, the same datagrams as ``advance_frame`` and the encoder give; anything it cannot
take (a refused or mistimed answer, a resend, the end of the run) goes back to the path
above with the state it left.

The link is pinned to one flight computer (its system and component id, and its address
when the launcher gives it; otherwise the first to speak with that identity), optionally
signed. A command with a control out of range (a surface beyond [-1, 1], the throttle
beyond [0, 1], NaN) is refused, counted by the control it names, and not flown: in
lockstep the plant goes on waiting and resending as for a lost answer; in real time it
flies the last good command.
"""

from __future__ import annotations

import math
import select
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from simlink.endpoint import LOOPBACK, MavlinkEndpoint, Peer
from simlink.signing import frame_length
from simlink.timing import DurationStats
from sitl_plant.mavlink import codec
from sitl_plant.messages import ActuatorCommand, InvalidCommandError, SensorFrame, SensorTruth
from sitl_plant.runtime.clock import WallClock
from sitl_plant.runtime.frame_lane import PlantLane
from sitl_plant.sensors.suite import SensorParams
from sitl_plant.simulation.frame import PlantFrame, advance_frame, initial_frame
from sitl_plant.simulation.model import PlantModel

#: real time: the next frame is computed this long before its deadline (its physics and
#: encoding take a few hundred us; an answer later than this is flown one period later), s
PREPARE_S = 1e-3
_PROBE_PERIOD_S = 0.5  #: lockstep: between two probes of a silent peer's port, s
_PROBE_WAIT_S = 0.1  #: how long a probe waits for the port-unreachable answer, s


def split_frames(datagram: bytes) -> list[bytes]:
    """The frames of a datagram of back-to-back MAVLink frames."""
    frames, i = [], 0
    while i < len(datagram):
        n = frame_length(datagram, i)
        assert n is not None
        frames.append(datagram[i : i + n])
        i += n
    return frames


class StallError(RuntimeError):
    """The peer stopped answering in lockstep; the message names whom and for what."""


def peer_port_closed(peer: tuple[str, int], wait_s: float = _PROBE_WAIT_S) -> bool:
    """True if nothing listens on UDP ``peer`` (its host answered: port unreachable).

    Sends one empty datagram from a connected socket: a closed port answers with ICMP port
    unreachable, which a connected UDP socket reports as ECONNREFUSED. A live process,
    even a stopped one, has its socket bound: the datagram is queued (an empty datagram
    parses to nothing) and no error comes back. No answer within ``wait_s`` (or ICMP
    filtered on the way) counts as open.

    Parameters
    ----------
    peer : tuple of (str, int)
        Host and UDP port of the peer.
    wait_s : float
        How long to wait for the ICMP answer, s.

    Returns
    -------
    bool
        True if the port is known closed.
    """
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(peer)
            probe.send(b"")
            select.select([probe], [], [], wait_s)
            probe.setblocking(False)
            probe.recv(1)
        except ConnectionRefusedError:
            return True
        except OSError:
            return False
    return False


@dataclass(frozen=True, slots=True)
class ServerSettings:
    """Addresses, identities and timeouts of the plant process."""

    bind: tuple[str, int] = (LOOPBACK, 4560)  #: where the plant listens for the autopilot
    system_id: int = 1  #: our MAVLink system id
    component_id: int = 51  #: our component id
    autopilot_system_id: int = 1  #: the flight computer's system id (the link is pinned)
    autopilot_component_id: int = 1  #: the flight computer's component id
    autopilot_address: tuple[str, int] | None = None  #: its address; None: the first heard
    signing_key: bytes | None = None  #: sign the link with this key (None: unsigned)
    realtime: bool = False  #: False: lockstep
    duration_s: float | None = None  #: stop at this simulated time; None: run until stopped
    resend_timeout_s: float = 0.05  #: lockstep: resend the frame after this wall time
    #: lockstep: give up on a silent peer whose port is still open after this long, s
    watchdog_s: float = 120.0
    probe_after_s: float = 1.0  #: lockstep: probe a silent peer's port from this silence, s
    connect_timeout_s: float = 30.0  #: how long to wait for the autopilot to appear
    geo_origin: codec.GeoOrigin = codec.GeoOrigin(0.0, 0.0)  #: lat/lon of the NED origin
    #: lockstep, unsigned: fly the periods in the compiled frame lane
    #: (:mod:`sitl_plant.runtime.frame_lane`; the same datagrams as without)
    frame_lane: bool = True


@dataclass(slots=True)
class ServerStats:
    """Counters and timings of one run."""

    frames: int = 0  #: sensor frames sent (first transmissions)
    resends: int = 0  #: lockstep resends
    invalid_commands: int = 0  #: commands refused (a control out of range, NaN/inf)
    refused_controls: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(codec.CONTROL_NAMES, 0)
    )  #: refused commands by the first control out of range
    stale_commands: int = 0  #: real time: periods flown without a new command
    latency: DurationStats = field(default_factory=DurationStats)  #: frame sent -> answer, us
    flight_started_wall: float | None = None  #: perf_counter when the first frame went out


def _never() -> bool:
    return False


class PlantServer:
    """Serve the plant on a UDP endpoint (a shell: owns the socket)."""

    def __init__(
        self,
        model: PlantModel,
        start: PlantFrame,
        first: SensorFrame,
        first_truth: SensorTruth,
        sensor_params: SensorParams,
        rng: np.random.Generator,
        settings: ServerSettings,
        frame_period_us: int,
        trim_command: ActuatorCommand,
    ) -> None:
        self.model, self.frame, self.samples, self.truth = model, start, first, first_truth
        self.sensor_params, self.rng, self.settings = sensor_params, rng, settings
        if frame_period_us % model.step_us:
            raise ValueError(
                f"sensor frame period {frame_period_us} us is not a multiple of "
                f"the integration step {model.step_us} us"
            )
        self.n_steps = frame_period_us // model.step_us
        self.period_us = frame_period_us
        self.command = trim_command
        self.limits = np.array(
            [
                model.params.elevator_limit_rad,
                model.params.aileron_limit_rad,
                model.params.rudder_limit_rad,
            ]
        )
        self.link = MavlinkEndpoint(
            codec.DIALECT,
            settings.bind,
            None,
            settings.system_id,
            settings.component_id,
            signing_key=settings.signing_key,
            pin=Peer(
                settings.autopilot_system_id,
                settings.autopilot_component_id,
                settings.autopilot_address,
            ),
        )
        self.stats = ServerStats()
        self._next_heartbeat = 0.0
        self._sent_wall = 0.0
        self._stop: Callable[[], bool] = _never  #: asked in every wait of a run
        #: the compiled lane of the lockstep periods (None: every period in Python)
        self.lane: PlantLane | None = None
        if settings.frame_lane and not settings.realtime and settings.signing_key is None:
            self.lane = PlantLane(self)
            self.link.lane = self.lane

    @property
    def address(self) -> tuple[str, int]:
        """Bound address (useful with port 0)."""
        return self.link.address

    def _group(self) -> list[Any]:
        """Every message of the current frame; HIL_SENSOR last (it completes the frame)."""
        return codec.encode_frame_messages(
            self.samples,
            self.truth,
            self.frame.aircraft.surfaces_rad,
            self.limits,
            self.command.throttle_frac,
            self.settings.geo_origin,
        )

    def _send_frame(self, resend: bool = False, group: list[Any] | None = None) -> None:
        lane = self.lane
        if lane is not None and lane.active and not resend:
            self.link.send_packed(split_frames(lane.datagram))  # packed as it flew
        else:
            if lane is not None:
                lane.leave()  # a resend: the frame from the Python objects, as without
            self.link.send_many(self._group() if group is None else group)
        if resend:
            self.stats.resends += 1
        else:
            self.stats.frames += 1
            self._sent_wall = time.perf_counter()
            if lane is not None and lane.enter():  # (a lane exists in lockstep only)
                lane.awaiting_us = lane.time_us

    def elapsed_since_sent_us(self) -> float:
        """Wall time since the newest frame went out (first transmission), us."""
        return (time.perf_counter() - self._sent_wall) * 1e6

    def _time_us(self) -> int:
        """The plant's time, us (the lane's while it holds the state)."""
        return self.frame.aircraft.time_us if self.lane is None else self.lane.time_us

    def _heartbeat_due(self) -> bool:
        """True if the 1 Hz heartbeat is due now."""
        return time.monotonic() >= self._next_heartbeat

    def _heartbeat(self) -> None:
        if self._heartbeat_due():
            self._next_heartbeat = time.monotonic() + 1.0
            self.link.send(codec.encode_heartbeat())

    def _take_command(self, msg: Any) -> tuple[int, bool]:
        """Fly ``msg`` from now on if every control is in range; (its time_usec, taken)."""
        time_us, cmd = codec.decode_actuator_controls(msg, self.limits)
        refused = codec.refused_control(msg)
        if refused is None:
            try:
                cmd.validated_array()
            except InvalidCommandError:
                refused = "invalid"
        if refused is not None:
            self.stats.invalid_commands += 1
            counts = self.stats.refused_controls
            counts[refused] = counts.get(refused, 0) + 1
            return time_us, False
        self.command = cmd
        return time_us, True

    def warm_up(self, simulated_s: float = 0.25) -> None:
        """Load (or, on a fresh install, compile) every kernel a frame calls.

        Done before the ready line: otherwise the first frames after it stall the flight
        computer's stale-frame failsafe while numba compiles. Flies a throwaway copy with its
        own generator, so the run (state and noise sequence) is untouched; 0.25 s covers
        every sensor's rate.
        """
        frame, command, rng = self.frame, self.command, np.random.default_rng(0)
        for _ in range(max(1, int(round(simulated_s * 1e6 / self.period_us)))):
            frame, samples, truth = advance_frame(
                frame, command, self.n_steps, self.model, self.sensor_params, rng
            )
            codec.encode_frame_messages(
                samples,
                truth,
                frame.aircraft.surfaces_rad,
                self.limits,
                command.throttle_frac,
                self.settings.geo_origin,
            )

    def _advance(self) -> None:
        if self.lane is not None and self.lane.active:
            return  # the lane flew the period with the answer it took
        self.frame, self.samples, self.truth = advance_frame(
            self.frame, self.command, self.n_steps, self.model, self.sensor_params, self.rng
        )

    def _done(self) -> bool:
        d = self.settings.duration_s
        return d is not None and self._time_us() >= int(round(d * 1e6))

    def wait_for_autopilot(self) -> None:
        """Block until the autopilot's first valid message arrives (or time out, or stop)."""
        deadline = time.monotonic() + self.settings.connect_timeout_s
        while not self.link.has_peer and not self._stop():
            if time.monotonic() > deadline:
                raise StallError(
                    f"no autopilot heard on udp:{self.address[0]}:"
                    f"{self.address[1]} within {self.settings.connect_timeout_s} s"
                )
            select.select([self.link], [], [], 0.1)
            self.link.receive()

    def run_lockstep(
        self, progress: TextIO | None = None, stop: Callable[[], bool] | None = None
    ) -> None:
        """Exchange frames and commands until ``duration_s`` (or forever, or ``stop()``).

        ``stop`` is asked in every wait (a signal handler sets what it reads, so a signal
        never interrupts a frame, or a compiled kernel, halfway); a frame sent but not
        answered when it turns true is not flown.
        """
        self._stop = stop or _never
        self.wait_for_autopilot()
        self.stats.flight_started_wall = time.perf_counter()
        try:
            while not self._done() and not self._stop():
                self._send_frame()
                if not self._await_answer(self._time_us()):
                    break
                if self.lane is None or not self.lane.active:
                    self._advance()
                    self._heartbeat()  # (the lane sent it before packing the next frame)
                if progress is not None and self.stats.frames % 2500 == 0:
                    print(f"plant t = {self._time_us() * 1e-6:7.2f} s", file=progress, flush=True)
        finally:
            if self.lane is not None:
                self.lane.leave()  # the report and any later use read the Python objects

    def _await_answer(self, time_us: int) -> bool:
        """Wait for the answer to the frame of ``time_us``; False if told to stop first."""
        waited_from = time.monotonic()
        resend_at = waited_from + self.settings.resend_timeout_s
        probe_at = waited_from + self.settings.probe_after_s
        while not self._stop():
            now = time.monotonic()
            if now - waited_from > self.settings.watchdog_s:
                raise StallError(
                    f"lockstep stalled: no HIL_ACTUATOR_CONTROLS for time_usec "
                    f"{time_us} from the autopilot (system "
                    f"{self.settings.autopilot_system_id}) in "
                    f"{self.settings.watchdog_s:.1f} s; its port is open (paused or hung)"
                )
            if now >= resend_at:
                self._send_frame(resend=True)
                resend_at = now + self.settings.resend_timeout_s
            if now >= probe_at:
                self._check_peer_alive(time_us, now - waited_from)
                probe_at = time.monotonic() + _PROBE_PERIOD_S
            select.select([self.link], [], [], max(min(resend_at, probe_at) - now, 0.0))
            msgs = self.link.receive()
            if self.lane is not None and self.lane.taken_us == time_us:
                return True  # the lane took the answer (and flew the period); as below,
                # what came after it in the same read is not looked at
            for msg in msgs:
                if msg.get_type() == "HIL_ACTUATOR_CONTROLS" and int(msg.time_usec) == time_us:
                    if self._take_command(msg)[1]:
                        self.stats.latency.record(self.elapsed_since_sent_us())
                        return True
        return False

    def _check_peer_alive(self, time_us: int, silent_s: float) -> None:
        """Raise StallError if the silent peer's port is closed (the process is gone)."""
        peer = self.link.paired
        if peer is None or not peer_port_closed(peer):
            return
        raise StallError(
            f"lockstep stalled: the autopilot (system {self.settings.autopilot_system_id}) "
            f"at udp:{peer[0]}:{peer[1]} is gone (port closed) after {silent_s:.1f} s "
            f"without HIL_ACTUATOR_CONTROLS for time_usec {time_us}"
        )

    def run_realtime(
        self, progress: TextIO | None = None, stop: Callable[[], bool] | None = None
    ) -> dict[str, float]:
        """One frame per period on absolute deadlines until ``duration_s`` or ``stop()``.

        Each frame goes out on its deadline: the answers are taken until ``PREPARE_S``
        before it, then the next frame is computed and encoded with the newest command,
        and sent when the deadline comes (the physics' own time, which varies from frame
        to frame, does not move the send). The loop timing is the send's lateness.
        Returns the loop-timing summary.
        """
        self._stop = stop or _never
        self.wait_for_autopilot()
        self.stats.flight_started_wall = time.perf_counter()
        clock = WallClock(self.period_us)
        self._send_frame()
        while not self._done() and not self._stop():
            answered = False
            # Wait for the answer (its arrival time is the sensor-to-actuator latency)
            # until the next frame has to be computed.
            while (remaining := clock.remaining_s() - PREPARE_S) > 3e-4:
                select.select([self.link], [], [], remaining - 2e-4)
                answered = self._collect(answered)
            answered = self._collect(answered)
            if not answered:
                self.stats.stale_commands += 1
            self._advance()
            if self._done() or self._stop():
                break
            group = self._group()
            clock.wait_next_tick()
            self._send_frame(group=group)
            self._heartbeat()
            if progress is not None and self.stats.frames % 250 == 0:
                print(
                    f"plant t = {self.frame.aircraft.time_s:7.2f} s (real time)",
                    file=progress,
                    flush=True,
                )
        return clock.timing.summary()

    def _collect(self, answered: bool) -> bool:
        """Take the newest commands; True once the current frame has been answered."""
        for msg in self.link.receive():
            if msg.get_type() == "TIMESYNC":
                # The flight computer's latency probe: answered at once with our clock.
                reply = codec.encode_timesync_reply(msg, self.frame.aircraft.time_us)
                if reply is not None:
                    self.link.send(reply)
            elif msg.get_type() == "HIL_ACTUATOR_CONTROLS":
                t, taken = self._take_command(msg)
                if taken and t == self.frame.aircraft.time_us and not answered:
                    answered = True
                    self.stats.latency.record((time.perf_counter() - self._sent_wall) * 1e6)
        return answered

    def report(self) -> dict[str, Any]:
        """Counters and the sensor-to-actuator latency, for the run folder."""
        lat = self.stats.latency
        started = self.stats.flight_started_wall
        flight_wall_s = time.perf_counter() - started if started is not None else math.nan
        return {
            "frames": self.stats.frames,
            "resends": self.stats.resends,
            "invalid_commands": self.stats.invalid_commands,
            "refused_controls": dict(self.stats.refused_controls),
            "stale_commands": self.stats.stale_commands,
            "latency_us": {  # NaN when no answer came
                "p50": lat.quantile(0.5) if lat.count else math.nan,
                "p99": lat.quantile(0.99) if lat.count else math.nan,
                "max": lat.max_us if lat.count else math.nan,
            },
            "link": self.link.report(),
            "end_time_us": self.frame.aircraft.time_us,
            "flight_wall_s": flight_wall_s,
            "x_real_time": (
                self.frame.aircraft.time_us * 1e-6 / flight_wall_s if flight_wall_s else math.nan
            ),
            "envelope_exceeded": self.frame.aircraft.envelope_exceeded,
        }

    def close(self) -> None:
        """Close the link."""
        self.link.close()


def build_server(
    model: PlantModel,
    trimmed: Any,
    sensor_params: SensorParams,
    seed: int,
    settings: ServerSettings,
    frame_period_us: int,
) -> PlantServer:
    """A server starting from a trim, its sensors initialised from one seeded generator.

    Parameters
    ----------
    model : PlantModel
        The plant model (loading and uncertainty already chosen).
    trimmed : TrimResult
        The trim the flight starts from.
    sensor_params : SensorParams
        Sensor models.
    seed : int
        Seed of the plant's only random generator.
    settings : ServerSettings
        Link settings.
    frame_period_us : int
        Sensor frame period, us.

    Returns
    -------
    PlantServer
        Ready to run.
    """
    rng = np.random.default_rng(seed)
    start, first, truth = initial_frame(model, trimmed, sensor_params, rng)
    server = PlantServer(
        model, start, first, truth, sensor_params, rng, settings, frame_period_us, trimmed.command
    )
    server.warm_up()
    if server.lane is not None:
        server.lane.warm_up()
    return server
