"""The plant process: the F-16 behind a MAVLink 2 endpoint, in lockstep or in real time.

Per frame it reads as the physics, in compiled code: the flight computer's answer taken
(``codec.frame_messages.take_answer``), the period flown (``simulation.period``:
``advance_aircraft``, then ``sense``), the next frame packed (``encode_frame``), in every
mode, signed or not (a signed link verifies and signs around it). Lockstep: the plant is
the clock; it sends the frame for ``t`` and advances only when ``HIL_ACTUATOR_CONTROLS``
for ``t`` arrives, resending the frame on a short timeout. A silent peer is paused, not
failed, as long as its port is open: from a second of silence on the plant probes the peer
(an empty datagram on a connected socket; a closed port answers with ICMP port
unreachable, which the socket reports as ECONNREFUSED), so a dead flight computer is named
within about a second, while a paused one (SIGSTOP, a debugger, a blacked-out link) is
waited for up to ``watchdog_s`` (two minutes by default). Either way the run ends with a
StallError naming the peer and the ``time_usec`` it waited for. Real time: one frame per
period on absolute deadlines, flown with the newest command; a ``TIMESYNC`` request (the
flight computer's latency probe) is answered at once with the plant's simulated time.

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

from simlink.borrowed import bind
from simlink.endpoint import LOOPBACK, MavlinkEndpoint, Peer
from simlink.timing import DurationStats
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.mavlink import codec
from sitl_plant.mavlink.codec import frame_messages
from sitl_plant.runtime.clock import WallClock
from sitl_plant.sensors.suite import SensorParams
from sitl_plant.simulation import period
from sitl_plant.simulation.model import PlantModel
from sitl_plant.sweep import ActuatorSweep, sweep_rad

#: real time: the next frame is computed this long before its deadline (its physics and
#: encoding take a few hundred us; an answer later than this is flown one period later), s
PREPARE_S = 1e-3
_PROBE_PERIOD_S = 0.5  #: lockstep: between two probes of a silent peer's port, s
_PROBE_WAIT_S = 0.1  #: how long a probe waits for the port-unreachable answer, s


def split_packed(datagram: bytes) -> list[bytes]:
    """The frames of a datagram packed for signing: back to back, no signatures yet.

    Each MAVLink 2 frame is its 10-byte header, its payload (its length in the header's
    second byte) and its 2-byte checksum; the signatures are the signer's to append.
    """
    frames, i = [], 0
    while i < len(datagram):
        n = 12 + datagram[i + 1]
        frames.append(datagram[i : i + n])
        i += n
    return frames


class StallError(RuntimeError):
    """The peer stopped answering in lockstep; the message names whom and for what."""


class GroundImpactError(RuntimeError):
    """The aircraft reached the ground: the flight is over; the message says when and how."""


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
    #: a multisine added to one surface's command before its servo (None: none)
    actuator_sweep: ActuatorSweep | None = None
    resend_timeout_s: float = 0.05  #: lockstep: resend the frame after this wall time
    #: lockstep: give up on a silent peer whose port is still open after this long, s
    watchdog_s: float = 120.0
    probe_after_s: float = 1.0  #: lockstep: probe a silent peer's port from this silence, s
    connect_timeout_s: float = 30.0  #: how long to wait for the autopilot to appear
    geo_origin: codec.GeoOrigin = codec.GeoOrigin(0.0, 0.0)  #: lat/lon of the NED origin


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
    """Serve the plant on a UDP endpoint (a shell: owns the socket).

    Parameters
    ----------
    model : PlantModel
        The aircraft model.
    plant : numpy.recarray
        (1,) the plant's record at the start, its first frame sampled
        (:func:`sitl_plant.simulation.period.initial_record`).
    sensor_params : SensorParams
        The sensor suite.
    rng : numpy.random.Generator
        The run's noise generator (after the record's first block).
    settings : ServerSettings
        Link settings.
    frame_period_us : int
        Sensor-frame period, us (a multiple of the integration step).
    """

    def __init__(
        self,
        model: PlantModel,
        plant: np.recarray,
        sensor_params: SensorParams,
        rng: np.random.Generator,
        settings: ServerSettings,
        frame_period_us: int,
    ) -> None:
        self.model, self.rng, self.settings = model, rng, settings
        if frame_period_us % model.step_us:
            raise ValueError(
                f"sensor frame period {frame_period_us} us is not a multiple of "
                f"the integration step {model.step_us} us"
            )
        self.n_steps = frame_period_us // model.step_us
        self.period_us = frame_period_us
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
        self.plant = plant
        self._ground_contact = plant["ground_contact"]  # a view: read every frame
        self.model_rec = period.model_record(
            model,
            sensor_params,
            self.n_steps,
            frame_messages.encoder_constants(self.limits, settings.geo_origin),
        )
        self.table = frame_messages.table(codec.DIALECT)
        self.io = frame_messages.new_io(
            (settings.system_id, settings.component_id),
            (settings.autopilot_system_id, settings.autopilot_component_id),
            settings.signing_key is not None,
        )
        self._bind()
        self.stats = ServerStats()
        self._next_heartbeat = 0.0
        self._sent_wall = 0.0
        self._answered = False  #: an answer to the frame out was taken
        self._stop: Callable[[], bool] = _never  #: asked in every wait of a run
        # Every datagram of the flight computer (after the link's own checks) comes here.
        self.link.lane = self._on_datagram

    def _bind(self) -> None:
        """The compiled calls, bound to the records' types (no type dispatch per frame)."""
        plant, model, table, io = self.plant.copy(), self.model_rec, self.table, self.io.copy()
        empty = np.frombuffer(bytes(16), dtype=np.uint8)
        self._take = bind(frame_messages.take_answer, empty, 0, plant, model, table, io)
        self._fly_period = bind(period.fly_period, plant, model)
        self._encode = bind(frame_messages.encode_frame, plant, model, table, io, 0)
        b = self.io
        self._datagram, self._datagram_len = b.datagram[0], b.datagram_len
        self._messages, self._any_time, self._n_refused = b.messages, b.any_time, b.n_refused
        self._refused, self._answered_view = b.refused[0], b.answered
        self._time_us = self.plant.time_us

    @property
    def address(self) -> tuple[str, int]:
        """Bound address (useful with port 0)."""
        return self.link.address

    def _time(self) -> int:
        """The plant's time, us."""
        return int(self._time_us[0])

    def _pack(self) -> tuple[list[bytes], int]:
        """The current frame packed with the next sequence numbers: its frames, how many."""
        if self._encode(self.plant, self.model_rec, self.table, self.io, self.link.next_seq) < 0:
            raise OverflowError(
                f"the plant's frame at {self._time()} us has a value MAVLink cannot carry "
                "(a float beyond float32's range, an infinite integer field)"
            )
        return self._frames(), int(self._messages[0])

    def _send_frame(self, resend: bool = False) -> None:
        """Pack the current frame with the next sequence numbers and send it."""
        self.link.send_packed(*self._pack())
        if resend:
            self.stats.resends += 1
        else:
            self.stats.frames += 1
            self._sent_wall = time.perf_counter()
            self._answered = False

    def _frames(self) -> list[bytes]:
        """The frames of the datagram just packed."""
        datagram = self._datagram[: self._datagram_len[0]].tobytes()
        if self.settings.signing_key is None:
            return [datagram]  # (unsigned: sent whole, counted as its frames)
        return split_packed(datagram)

    def elapsed_since_sent_us(self) -> float:
        """Wall time since the newest frame went out (first transmission), us."""
        return (time.perf_counter() - self._sent_wall) * 1e6

    def _heartbeat_due(self) -> bool:
        """True if the 1 Hz heartbeat is due now."""
        return time.monotonic() >= self._next_heartbeat

    def _heartbeat(self) -> None:
        if self._heartbeat_due():
            self._next_heartbeat = time.monotonic() + 1.0
            self.link.send(codec.encode_heartbeat())

    def _on_datagram(self, data: bytes, address: Any, read_s: float) -> int | None:
        """A datagram of the flight computer: its answers taken, or None to leave it."""
        frames = self._take(
            np.frombuffer(data, dtype=np.uint8), len(data), self.plant, self.model_rec,
            self.table, self.io,
        )  # fmt: skip
        if frames == frame_messages.DECLINED:
            return None
        self._count_refused()
        if self._answered_view[0] and not self._answered:
            self._answered = True
            self.stats.latency.record(self.elapsed_since_sent_us())
        return int(frames)

    def _count_refused(self) -> None:
        """Count the answers the last datagram refused, by their first control out of range."""
        n = int(self._n_refused[0])
        if not n:
            return
        self.stats.invalid_commands += n
        counts = self.stats.refused_controls
        for i in range(min(n, frame_messages.MAX_REFUSED)):
            name = codec.CONTROL_NAMES[int(self._refused[i])]
            counts[name] = counts.get(name, 0) + 1

    def _on_message(self, msg: Any) -> None:
        """A message the link's parser took (a datagram the compiled path left)."""
        kind = msg.get_type()
        if kind == "TIMESYNC":
            # The flight computer's latency probe: answered at once with our clock.
            reply = codec.encode_timesync_reply(msg, self._time())
            if reply is not None:
                self.link.send(reply)
        elif kind == "HIL_ACTUATOR_CONTROLS":
            self._on_datagram(msg.get_msgbuf(), None, 0.0)

    def _advance(self) -> None:
        """Fly the period with the command held, sample the sensors, top the noise up.

        With an actuator sweep, its value at the period's start is added to that surface's
        command for the period (the servo's input), and the flight computer's own command
        is put back after it.
        """
        sweep = self.settings.actuator_sweep
        if sweep is not None:
            command = self.plant.command[0]
            sent = float(command[sweep.index])
            command[sweep.index] = sent + sweep_rad(sweep, self._time() * 1e-6)
        flown = self._fly_period(self.plant, self.model_rec)
        if sweep is not None:
            command[sweep.index] = sent
        if not flown:
            raise OverflowError(
                f"the plant at {self._time()} us has more GPS fixes in flight than it holds"
            )
        period.refill_noise(self.plant, self.rng)

    def _done(self) -> bool:
        d = self.settings.duration_s
        return bool(self._ground_contact[0]) or (
            d is not None and self._time() >= int(round(d * 1e6))
        )

    def _check_ground(self) -> None:
        """Raise GroundImpactError if the flight ended on the ground (after the last heartbeat)."""
        if not self._ground_contact[0]:
            return
        x = self.plant.x[0]
        vt = math.sqrt(x[sl.U] ** 2 + x[sl.V] ** 2 + x[sl.W] ** 2)
        raise GroundImpactError(
            f"ground impact at t = {self._time() * 1e-6:.3f} s simulated (altitude "
            f"{-x[sl.DOWN]:.1f} m, terrain at {period.GROUND_ALTITUDE_M:g} m; airspeed "
            f"{vt:.1f} m/s): the flight is over"
        )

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
            for msg in self.link.receive():
                self._on_message(msg)

    def run_lockstep(
        self, progress: TextIO | None = None, stop: Callable[[], bool] | None = None
    ) -> None:
        """Exchange frames and commands until ``duration_s`` (or forever, or ``stop()``).

        ``stop`` is asked in every wait (a signal handler sets what it reads, so a signal
        never interrupts a frame, or a compiled kernel, halfway); a frame sent but not
        answered when it turns true is not flown.
        """
        self._stop = stop or _never
        self._any_time[0] = False
        self.wait_for_autopilot()
        self.stats.flight_started_wall = time.perf_counter()
        while not self._done() and not self._stop():
            self._send_frame()
            if not self._await_answer(self._time()):
                break
            self._advance()
            self._heartbeat()
            if progress is not None and self.stats.frames % 2500 == 0:
                print(f"plant t = {self._time() * 1e-6:7.2f} s", file=progress, flush=True)
        self._say_ended()
        self._check_ground()

    def _say_ended(self) -> None:
        """The flight is over: a last heartbeat says so (``MAV_STATE_POWEROFF``).

        The flight computer then takes the silence that follows for the end of the
        flight, not for a failsafe.
        """
        if self.link.paired is not None:
            self.link.send(codec.encode_heartbeat(ended=True))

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
            for msg in self.link.receive():
                if self._answered:  # as before: what came after the answer is not looked at
                    break
                self._on_message(msg)
            if self._answered:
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
        self._any_time[0] = True
        self.wait_for_autopilot()
        self.stats.flight_started_wall = time.perf_counter()
        clock = WallClock(self.period_us)
        self._send_frame()
        while not self._done() and not self._stop():
            # Wait for the answer (its arrival time is the sensor-to-actuator latency)
            # until the next frame has to be computed.
            while (remaining := clock.remaining_s() - PREPARE_S) > 3e-4:
                select.select([self.link], [], [], remaining - 2e-4)
                self._collect()
            self._collect()
            if not self._answered:
                self.stats.stale_commands += 1
            self._advance()
            if self._done() or self._stop():
                break
            if (
                self._encode(self.plant, self.model_rec, self.table, self.io, self.link.next_seq)
                < 0
            ):
                raise OverflowError(f"the plant's frame at {self._time()} us cannot be packed")
            frames, count = self._frames(), int(self._messages[0])
            clock.wait_next_tick()
            self.link.send_packed(frames, count)
            self.stats.frames += 1
            self._sent_wall = time.perf_counter()
            self._answered = False
            self._heartbeat()
            if progress is not None and self.stats.frames % 250 == 0:
                print(
                    f"plant t = {self._time() * 1e-6:7.2f} s (real time)", file=progress, flush=True
                )
        self._say_ended()
        self._check_ground()
        return clock.timing.summary()

    def _collect(self) -> None:
        """Take the newest commands (the compiled path takes them as they are read)."""
        for msg in self.link.receive():
            self._on_message(msg)

    def report(self) -> dict[str, Any]:
        """Counters and the sensor-to-actuator latency, for the run folder."""
        lat, sweep = self.stats.latency, self.settings.actuator_sweep
        started = self.stats.flight_started_wall
        flight_wall_s = time.perf_counter() - started if started is not None else math.nan
        end_us = self._time()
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
            "end_time_us": end_us,
            "flight_wall_s": flight_wall_s,
            "x_real_time": end_us * 1e-6 / flight_wall_s if flight_wall_s else math.nan,
            "envelope_exceeded": bool(self.plant.envelope_exceeded[0]),
            "ground_contact": bool(self.plant.ground_contact[0]),
            "actuator_sweep": None if sweep is None else sweep.to_spec(),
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
        Ready to run (its kernels loaded or compiled).
    """
    rng = np.random.default_rng(seed)
    plant = period.initial_record(model, trimmed, sensor_params, frame_period_us, rng)
    return PlantServer(model, plant, sensor_params, rng, settings, frame_period_us)
