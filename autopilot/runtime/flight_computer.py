"""The flight-computer process: plant link in, surfaces out, ground station on the side.

Every plant datagram goes, after the link's own checks (pinning, a signed link's
signatures), to :meth:`FlightComputer._on_plant_datagram`, which reads as the flight code:
:func:`autopilot.flight.link_frame.take_datagram` takes the frame's messages
(``codec.frame_messages``: bounds, the frame assembled, which frame to fly), flies it
(``frame_step.step_frame``: EKF, controller, onboard actuator model) and packs the answer
and the step's onboard record, all in compiled code; this shell sends the answer and writes
the logs. Armed, with the sensor failsafe quiet and the filter started, that is one call
per frame, in lockstep and in real time (there the frame's age on the wall clock is judged
after it is flown: a late frame moves the failsafe from the next frame on); otherwise the
frame is flown after the decisions only the shell can take (:meth:`_on_frame`: arming, the
end of a silence, the filter's start), by the same compiled step. A
datagram the compiled path does not take whole (a foreign, malformed or mixed one) goes to
the link's parser and each plant message to the same path one at a time. The decisions
are the pure functions of ``autopilot.flight`` (the answer to a ground station,
:mod:`~autopilot.flight.gcs_commands`; the failsafes, :mod:`~autopilot.flight.failsafe`),
shared with log replay.

Lockstep: the plant is the clock; a frame whose ``time_usec`` was already answered is
answered again from the cache, never stepped twice. A plant-link message with a field out
of its physical bounds, or a frame far ahead of the last one accepted, is refused and
counted by field (``refused_fields`` of the report). Real time: the plant ticks at the
plant's rate on absolute deadlines; each frame is flown as it arrives (the lowest
latency), and the arrival intervals are the loop's timing record.

Pauses. In lockstep the plant is the clock, and no wall-clock measurement changes what is
flown: the plant's silence is announced (the sensor failsafe's texts, modes and health
bits) but each frame clears it before it is flown, and a loop turn that comes long after
the previous one (this process was stopped or starved: its sockets were not read
meanwhile) judges no link; the next turn, after the sockets have been read, does. Real
time: each frame's age is measured against the plant's own clock, read from its answers
to the ``TIMESYNC`` probes (four a second, and one as soon as frames flow again after a
silence), so that a plant which paused and flies on at the right rate from a later time
is fresh again at once (:mod:`autopilot.flight.frame_age`); the link latency is half a
probe's round trip. Both go to the ground station
(``NAMED_VALUE_FLOAT`` ``FRAME_AGE`` and ``LINK_LAT``, s) and into the report, and past the
``[failsafe]`` limits the flight computer says so and holds, then flies wings level
(:func:`~autopilot.flight.failsafe.update_link_timing`).

The failsafes decide on the wall clock, which a log replay cannot repeat: the record of
each step in ``flight.tlog`` carries the mode the frame was flown in (the mode whose
:func:`~autopilot.flight.failsafe.failsafe_target` it flew, ``F16_CONTROLLER_STATUS.mode``),
and replay flies the frame with that mode's override.
"""

from __future__ import annotations

import dataclasses
import gc
import math
import select
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from autopilot.flight import link_frame, streams
from autopilot.flight.failsafe import (
    FailsafeState,
    FailsafeTimes,
    FlightMode,
    LinkTiming,
    frame_arrived,
    update_failsafe,
    update_link_timing,
)
from autopilot.flight.frame_age import FrameAge
from autopilot.flight.gcs_commands import CommandedState
from autopilot.flight.gcs_messages import (
    GcsReply,
    ParamListRequest,
    Severity,
    StatusText,
    StreamCommand,
)
from autopilot.flight.onboard import Onboard
from autopilot.flight.parameters import PARAMS
from autopilot.flight.step import FlightLaw, FlightOutput, FlightState
from autopilot.mavlink import codec
from autopilot.mavlink.codec import frame_messages
from autopilot.mavlink.codec.field_bounds import FIELD_BOUNDS
from autopilot.runtime import gcs_protocol
from autopilot.runtime.gcs_flow import GcsLinkLimits, ParamListPacer
from autopilot.runtime.tlog import TlogWriter
from simlink.endpoint import LOOPBACK, MavlinkEndpoint, Peer
from simlink.timing import DurationStats, LoopTiming

#: a loop turn this long after the previous one: the process did not run (stopped,
#: starved) and its sockets were not read, so this turn judges no link, s
LOOP_GAP_S = 0.1
TIMESYNC_PERIOD_S = 0.25  #: real time: between two latency probes of the plant link, s
AGE_WINDOW = 25  #: real time: frames in the median frame age (0.1 s at 250 Hz)
LATENCY_WINDOW = 4  #: real time: round trips in the median latency (1 s)
#: Steps per load window (one second at 250 Hz): SYS_STATUS's load is the median of the last.
LOAD_WINDOW_STEPS = 250
#: real time: housekeeping waits for a waiting plant frame at most this long after it last
#: ran, s (a backlog of frames never starves the telemetry and the silence judgements)
DEFER_MAX_S = 0.02


def settle_heap() -> None:
    """Collect once and freeze what survives: the cyclic GC never again walks the start-up heap.

    Called after start-up and the kernels' warm-up, before the first frame: the modules,
    compiled kernels and dialect classes (about 130 000 objects) go to the permanent
    generation, so a collection the loop triggers later looks only at what the flight has
    allocated since (a full collection of the start-up heap takes 80-100 ms on a loaded
    2-core machine: an overrun of 20 frames). It changes no value computed.
    """
    gc.collect()
    gc.freeze()


@dataclass(frozen=True, slots=True)
class LinkSettings:
    """Addresses, identities, rates and limits of the flight-computer process."""

    plant_address: tuple[str, int] = (LOOPBACK, 4560)  #: where the plant listens
    gcs_bind: tuple[str, int] = (LOOPBACK, 18570)  #: where we listen for ground stations
    #: a ground station's port telemetry goes to, heard from or not (None: only to those heard)
    gcs_announce: tuple[str, int] | None = None
    system_id: int = 1  #: our MAVLink system id
    component_id: int = 1  #: MAV_COMP_ID_AUTOPILOT1
    plant_system_id: int = 1  #: the plant's system id (others on the plant link dropped)
    plant_component_id: int = 51  #: the plant's component id (the plant link is pinned)
    realtime: bool = False  #: False: lockstep on the plant's frames
    #: say nothing to the plant until a ground station arms: the plant waits for its flight
    #: computer to speak, so its flight (lockstep or real time) begins at arming
    wait_arm: bool = False
    telemetry_hz: float = 25.0  #: ATTITUDE, VFR_HUD, AOA_SSA, status to the GCS, Hz (wall)
    failsafe: FailsafeTimes = FailsafeTimes(0.5, 2.0, 5.0, 15.0, 0.1, 0.02, 1.0)  #: thresholds
    envelope_rad: tuple[float, float, float] = (
        math.radians(25.0),
        math.radians(10.0),
        math.radians(80.0),
    )  #: |alpha|,|beta|,|phi|
    log_dir: Path | None = None  #: where plant_link.tlog and gcs_link.tlog go
    max_runtime_s: float | None = None  #: stop after this much wall time (tests)
    gcs_signing_key: bytes | None = None  #: sign the ground-station link (None: unsigned)
    plant_signing_key: bytes | None = None  #: sign the plant link (None: unsigned)
    plant_bind: tuple[str, int] = (LOOPBACK, 0)  #: our side of the plant link
    gcs_limits: GcsLinkLimits = GcsLinkLimits()  #: flow control of the ground-station port


@dataclass(slots=True)
class _Stats:
    frames: int = 0
    repeats: int = 0
    #: wall time of each step, us (bounded memory however long the run)
    step_wall: DurationStats = field(default_factory=DurationStats)
    #: the steps of the load window being filled, and of the last full one
    recent_step: DurationStats = field(default_factory=DurationStats)
    last_window: DurationStats | None = None

    def record_step(self, step_us: float) -> None:
        """Count one step of ``step_us`` (wall, us) in the run's and the window's stats."""
        self.frames += 1
        self.step_wall.record(step_us)
        self.recent_step.record(step_us)
        if self.recent_step.count >= LOAD_WINDOW_STEPS:
            self.last_window, self.recent_step = self.recent_step, DurationStats()


class FlightComputer:
    """The flight-computer process's shell (owns both links and the logs)."""

    def __init__(
        self,
        law: FlightLaw,
        initial: FlightState,
        settings: LinkSettings,
        surface_limits_rad: np.ndarray,
    ) -> None:
        self.settings = settings
        self.limits_rad = np.asarray(surface_limits_rad, dtype=float)
        dialect = codec.load_dialect()
        # The plant link is point to point: the plant we were pointed at, nobody else.
        self.plant = MavlinkEndpoint(
            dialect,
            settings.plant_bind,
            settings.plant_address,
            settings.system_id,
            settings.component_id,
            signing_key=settings.plant_signing_key,
            pin=Peer(settings.plant_system_id, settings.plant_component_id, settings.plant_address),
        )
        notice = StatusText(Severity.WARNING, "signed link: unsigned frames refused")
        self.gcs = MavlinkEndpoint(
            dialect,
            settings.gcs_bind,
            None,
            settings.system_id,
            settings.component_id,
            signing_key=settings.gcs_signing_key,
            refusal_notice=codec.encode_gcs_reply(notice),
            limits=settings.gcs_limits.inbound(),
            announce=settings.gcs_announce,
        )
        lim = settings.gcs_limits
        #: PARAM_REQUEST_LIST answers going out, one list per ground station, paced
        self.param_lists: ParamListPacer[tuple[str, int], GcsReply] = ParamListPacer(
            lim.max_peers, lim.param_values_per_s, float(len(PARAMS)), lim.peer_timeout_s
        )
        log_dir = settings.log_dir
        self.plant_log = TlogWriter(log_dir / "plant_link.tlog") if log_dir else None
        self.gcs_log = TlogWriter(log_dir / "gcs_link.tlog") if log_dir else None
        # The onboard record: the estimate and the controller status of every step.
        self.flight_log = TlogWriter(log_dir / "flight.tlog") if log_dir else None
        self.trim_alpha_rad: float | None = None  #: alpha at engagement (wings-level target)
        self.failsafe = FailsafeState()
        self.sim_time_us = 0  #: time of the newest frame seen
        # The flight's memory and the plant link's frames, in compiled code
        # (autopilot.flight.onboard, autopilot.flight.link_frame).
        self.onboard = Onboard(
            law,
            initial,
            dialect,
            self.limits_rad,
            (settings.plant_system_id, settings.plant_component_id)
            + (settings.system_id, settings.component_id),
            armed=not settings.wait_arm,
            signed=settings.plant_signing_key is not None,
        )
        self.stats = _Stats()
        self.timing = LoopTiming(int(round(law.dt_s * 1e6)))
        self.last_frame_wall: float | None = None
        self.last_gcs_wall: float | None = None
        self.started_wall = time.monotonic()
        self._next_telemetry = 0.0
        self.streams = streams.new_streams(
            settings.telemetry_hz
        )  #: what goes to the GCS, how often
        self._home_alt_mm: int | None = None  # the fix's altitude when the home was first seen
        self._next_second = 0.0
        self._seconds = 0
        self._last_turn_wall: float | None = None
        self._last_housekeeping: float | None = None
        self._skipped_turn = False
        # Real time: the plant link's timing (see the module docstring).
        self.frame_age = DurationStats()  #: every frame's age, us
        self.recent_age_us: deque[float] = deque(maxlen=AGE_WINDOW)
        self.clock = FrameAge(float(int(round(law.dt_s * 1e6))))  #: the plant's clock
        self.latency = DurationStats()  #: one-way latency, us
        self.recent_latency_us: deque[float] = deque(maxlen=LATENCY_WINDOW)
        self._next_timesync = 0.0
        self.plant_link_open = False  #: whether we have spoken to the plant (armed once)
        self.plant_ended = False  #: the plant said its flight is over (its last heartbeat)
        #: frames whose step raised, by exception (the flight held the surfaces and went on)
        self.step_failures: dict[str, list[int]] = {}
        self._refusals_said: set[str] = set()  # plant-link fields whose refusal was announced
        # Every datagram of the plant (after the link's own checks) comes here first.
        self.plant.lane = self._on_plant_datagram

    # ------------------------------------------------------------------ plant link
    @property
    def commanded(self) -> CommandedState:
        """What the ground station has set: arming, the targets, the flight law."""
        return self.onboard.commanded

    @property
    def stepped_us(self) -> int | None:
        """Time of the newest frame flown, us (None before any)."""
        return self.onboard.stepped_us

    @property
    def last_out(self) -> FlightOutput | None:
        """The step of :attr:`stepped_us` (None before any), for telemetry."""
        return self.onboard.last_out

    def _on_plant_datagram(self, data: bytes, address: Any, read_s: float) -> int | None:
        """A plant datagram through the compiled frame path; None to leave it to the parser.

        It takes the datagram whole when it is nothing but the plant's frame messages
        (:meth:`Onboard.take`), and flies the completed frame in the same call when
        nothing about it waits on a decision of ours (armed, the sensor failsafe quiet, the
        filter started); otherwise the frame is flown after those decisions
        (:meth:`_on_frame`).
        """
        onboard = self.onboard
        # In real time too: the frame is flown in the mode in force when it came, and its
        # age judged after (a late frame moves the failsafe from the next one on).
        fly_now = (
            onboard.commanded.armed
            and self.failsafe.sensor_mode == FlightMode.NORMAL
            and onboard.started
        )
        wall0 = time.perf_counter()
        try:
            code = onboard.take(data, self.failsafe.mode if fly_now else None, self.plant.next_seq)
        except Exception as exc:  # a core's fault must not end the flight: hold, say so
            self._step_failed(exc)
            return 0
        if code == link_frame.DECLINED:
            return None
        if len(onboard.refused) != len(self._refusals_said):
            self._say_refused()
        self._on_taken(code, read_s, time.perf_counter() - wall0)
        records, count = onboard.received
        if self.plant_log is not None:
            self.plant_log.write_encoded(records, count)
        return count

    def _on_plant(self, msg: Any, arrived_s: float | None = None) -> None:
        """One message the link's parser took (a datagram the compiled path left)."""
        if msg.get_type() == "TIMESYNC":
            self._on_timesync(msg)
            return
        if codec.plant_ended(msg) and not self.plant_ended:
            # The plant's last word: the silence that follows is the end, not a failsafe.
            self.plant_ended = True
            at = f"t = {self.sim_time_us * 1e-6:.3f} s"
            self._reply([StatusText(Severity.INFO, f"plant ended its flight at {at}")])
            return
        row = frame_messages.INBOUND_ROWS.get(msg.get_type())
        if row is None:
            return  # (the plant's HEARTBEAT, and anything else)
        wall0 = time.perf_counter()
        code = self.onboard.take(msg.get_msgbuf(), None, self.plant.next_seq)
        taken_s = time.perf_counter() - wall0
        if len(self.onboard.refused) != len(self._refusals_said):
            self._say_refused()
        if code == link_frame.DECLINED:
            # a plant message this path cannot read (a MAVLink 1 frame, a time past
            # 2**53 us): refused, counted under its message's name
            self.onboard.refused[f"{frame_messages.TABLE_SPEC[row][0]}.frame"] += 1
            return
        self._on_taken(code, time.monotonic() if arrived_s is None else arrived_s, taken_s)

    def _on_taken(self, code: int, read_s: float, taken_s: float) -> None:
        """What a frame message taken by the compiled path (in ``taken_s``) leaves to do."""
        if code == link_frame.FLOWN:
            self._arrived(read_s, self.onboard.frame_us)
            self._after_step(taken_s)
        elif code == frame_messages.FRAME:
            self._on_frame(read_s, taken_s)
        elif code == frame_messages.RESEND:
            self.stats.repeats += 1
            self._send_plant(self.onboard.answer_again(self.plant.next_seq))

    def _arrived(self, read_s: float, time_us: int) -> None:
        """A frame of ``time_us`` has arrived (read at ``read_s``): the link's bookkeeping."""
        # Its arrival: when its datagram left the socket (before the checks, the parse and
        # the assembly), so that none of our own work counts as the link's lateness.
        if self.settings.realtime and self.last_frame_wall is not None:
            # Frames drive the loop; the plant ticks on absolute deadlines, so the
            # deviation of the arrival interval from the period is the loop's period error.
            self.timing.record(abs((read_s - self.last_frame_wall) * 1e6 - self.timing.period_us))
        self.last_frame_wall = read_s
        self.sim_time_us = time_us
        self._judge_frame(read_s, time_us)

    def _on_frame(self, read_s: float, taken_s: float) -> None:
        """A frame completed and not yet flown: the decisions it brings, then the step."""
        self._arrived(read_s, self.onboard.frame_us)
        if not self.commanded.armed:
            return
        wall0 = time.perf_counter()
        try:
            self.onboard.fly(self.failsafe.mode, self.plant.next_seq)
        except Exception as exc:  # a core's fault must not end the flight: hold, say so
            self._step_failed(exc)
            return
        self._after_step(taken_s + time.perf_counter() - wall0)

    def _say_refused(self) -> None:
        """Announce each plant-link field the first time a frame is refused for it.

        A refused frame is not flown; in lockstep the plant waits for its answer, so a
        plant that keeps sending a value beyond its bound stalls the pair: this says why
        (WARNING to the ground stations, and a line on standard error with the bound).
        """
        for name in sorted(set(self.onboard.refused) - self._refusals_said):
            self._refusals_said.add(name)
            bound = FIELD_BOUNDS.get(name)
            limits = "" if bound is None else f" [{bound.low:g}, {bound.high:g}] {bound.unit}"
            at = f"{self.sim_time_us * 1e-6:.3f} s"
            self._reply([StatusText(Severity.WARNING, f"plant {name} refused after {at}")])
            print(
                f"f16-autopilot: after t = {at}: a plant {name} outside its bound{limits} "
                "refused (the frame is not flown; counted in refused_fields)",
                file=sys.stderr,
            )

    def _step_failed(self, exc: Exception) -> None:
        """A frame's step raised: answer it holding the surfaces, and report the frame.

        The flight goes on (the next frame is flown afresh); the first failure of each
        kind is announced to the ground stations (CRITICAL) with the frame's time, every
        one is counted in the report (``step_failures``, by exception and frame).
        """
        frame_us = self.onboard.frame_us
        kind = f"{type(exc).__name__}: {exc}"
        first = kind not in self.step_failures
        self.step_failures.setdefault(kind, []).append(frame_us)
        if first:
            text = f"step failed at {frame_us * 1e-6:.3f} s ({kind})"  # cut at 50 on the wire
            self._reply([StatusText(Severity.CRITICAL, text)])
            print(
                f"f16-autopilot: frame {frame_us} us: {text}; holding the surfaces", file=sys.stderr
            )
            traceback.print_exception(exc, file=sys.stderr)
        answer = self.onboard.hold(self.plant.next_seq)
        if answer is not None:
            self._send_plant(answer)

    def _after_step(self, step_s: float) -> None:
        """A step was flown (its answer and record packed) in ``step_s``: send, record, log.

        ``step_s`` is the compiled path's time alone (the frame's messages taken, the
        step, the answer and the record packed), in lockstep and in real time alike; the
        link's bookkeeping and the failsafe's wall-clock decisions between are not in it.
        """
        self.stats.record_step(step_s * 1e6)
        self._send_plant(self.onboard.answer)
        if self.flight_log is not None:
            self.flight_log.write_encoded(self.onboard.record, 3)

    def _judge_frame(self, now: float, time_us: int) -> None:
        """The failsafe decisions a new frame brings, before it is flown."""
        if not self.settings.realtime:
            # Lockstep: the plant is the clock, so this frame is on time by definition.
            self.failsafe, notes = frame_arrived(self.failsafe)
            self._reply(list(notes))
            return
        if self.failsafe.sensor_mode != FlightMode.NORMAL:
            # Frames flow again after a silence: read the plant's clock now (a plant that
            # paused flies on from a later time), not at the next probe.
            self._next_timesync = 0.0
        age_us = self.clock.age_us(now * 1e6, time_us)
        self.frame_age.record(age_us)
        self.recent_age_us.append(age_us)
        self.failsafe, notes = update_link_timing(
            self.failsafe, self.link_timing(now), self.settings.failsafe
        )
        self._reply(list(notes))

    def link_timing(self, now: float) -> LinkTiming:
        """Real time: the recent median frame age and latency, s, measured at ``now``."""
        ages = sorted(self.recent_age_us) or [0.0]
        lat = sorted(self.recent_latency_us)
        latency_s = lat[len(lat) // 2] * 1e-6 if lat else None
        return LinkTiming(ages[len(ages) // 2] * 1e-6, latency_s, now)

    def _on_timesync(self, msg: Any) -> None:
        """Real time: the plant's answer to a latency probe; half the round trip."""
        reply = codec.decode_timesync_reply(msg)
        if reply is None or not self.settings.realtime:
            return
        received_us = time.monotonic_ns() / 1000.0
        sent_us = reply[1] / 1000.0
        round_trip_us = received_us - sent_us
        if 0.0 <= round_trip_us < 60e6:  # an echo of one of ours, not a forgery or junk
            self.latency.record(round_trip_us / 2)
            self.recent_latency_us.append(round_trip_us / 2)
            if self.clock.probe(sent_us, received_us, reply[0] / 1000.0):
                # the plant's clock moved: the recent ages were measured against the old one
                self.recent_age_us.clear()

    @property
    def command_stamp_us(self) -> int:
        """Stamp for ground-station traffic: it acts from the first frame at or after it.

        One microsecond after the newest frame flown, so a log replay applies each command
        before exactly the frame the flight computer applied it to. Before any frame is
        flown (not armed yet): 0 if no frame was seen; in lockstep the newest frame seen
        (the plant resends it until it is answered, so it is the first one flown); in real
        time one microsecond after it (that frame is gone, the next one is flown).
        """
        if self.stepped_us is not None:
            return self.stepped_us + 1
        if self.last_frame_wall is None:
            return 0
        return self.sim_time_us + (1 if self.settings.realtime else 0)

    def _send_plant(self, frame: bytes) -> None:
        """Send an answer packed by the compiled path (signed here on a signed link), log it."""
        sent = self.plant.send_packed([frame])
        if self.plant_log is not None:
            self.plant_log.write(self.onboard.stepped_us or 0, sent)

    # ------------------------------------------------------------------ loop
    def _drain(self) -> None:
        """One loop turn's reading: the plant link first, then the ground stations' budget.

        Each endpoint reads at most its budget (datagrams and time) per turn and leaves the
        rest waiting in the kernel, so that no flood on either port delays the next turn's
        look at the plant link by more than one budget.
        """
        stamped = self.plant.receive_stamped()
        for msg, arrived_s in stamped:
            self._on_plant(msg, arrived_s)
        if self.plant_log is not None and stamped:
            # After the answer has gone out; one write for the batch, each record stamped
            # with its frame time.
            self.plant_log.write_records(
                [
                    (int(getattr(m, "time_usec", self.sim_time_us)), m.get_msgbuf())
                    for m, _ in stamped
                ]
            )
        for msg, sender in self.gcs.receive_from():
            self.last_gcs_wall = time.monotonic()
            if self.gcs_log is not None:
                self.gcs_log.write(self.command_stamp_us, [msg.get_msgbuf()])
            self._on_gcs(msg, sender)
        for to, reply in self.param_lists.due(time.monotonic()):
            self.send_gcs(codec.encode_gcs_reply(reply), to)

    def _on_gcs(self, msg: Any, sender: tuple[str, int] | None = None) -> None:
        request = codec.decode_gcs_request(msg, self.settings.system_id)
        if request is None:
            return
        if isinstance(request, StreamCommand):
            self._on_stream_command(request, sender)
            return
        if isinstance(request, ParamListRequest) and sender is not None:
            # One list at a time per ground station; a request while it goes out is merged.
            if self.param_lists.busy(sender):
                self.param_lists.offer(sender, [])
                return
            replies = self._handle(request)
            if self.param_lists.offer(sender, replies):
                for to, reply in self.param_lists.due(time.monotonic()):
                    self.send_gcs(codec.encode_gcs_reply(reply), to)
            return
        self._reply(self._handle(request), sender)

    def _handle(self, request: Any) -> list[GcsReply]:
        """A ground-station request's replies (:meth:`Onboard.request`)."""
        return self.onboard.request(request, self.command_stamp_us, self.settings.envelope_rad)

    def _reply(self, replies: list[GcsReply], to: tuple[str, int] | None = None) -> None:
        """Answers go to the ground station that asked (``to``); notices to every one."""
        for reply in replies:
            self.send_gcs(codec.encode_gcs_reply(reply), to)

    def send_gcs(self, msg: Any, to: tuple[str, int] | None = None) -> None:
        """Send one message to the ground station ``to``, or to every live one (and log it)."""
        frame = self.gcs.send(msg, to)
        if self.gcs_log is not None:
            self.gcs_log.write(self.command_stamp_us, [frame])

    def _status(self) -> tuple[str, FlightMode, int]:
        """Controller, the mode the step reported was flown in, rejected samples: the status.

        The step's mode, not the failsafe's now: a failsafe that moved on after the newest
        step (on the wall clock) shows in the next step's status, and a status never pairs
        one mode with another mode's target (the heartbeat says the mode in force).
        """
        return self.commanded.law.controller, self.onboard.flown_mode, self._rejections()

    def _rejections(self) -> int:
        """Samples the estimator has rejected, all sources."""
        return sum(self.onboard.rejections.as_tuple())

    def _housekeeping(self) -> None:
        now = time.monotonic()
        self._last_housekeeping = now
        gap_s = 0.0 if self._last_turn_wall is None else now - self._last_turn_wall
        self._last_turn_wall = now
        if gap_s > LOOP_GAP_S and not self._skipped_turn:
            # We did not run (stopped, starved): silence measured now is ours, not the
            # links'. Judge them next turn, after their sockets have been read.
            self._skipped_turn = True
        else:
            self._skipped_turn = False
            self._judge_links(now)
        self._send_streams(now)
        if now >= self._next_telemetry and self.last_out is not None:
            self._next_telemetry = now + 1.0 / self.settings.telemetry_hz
            if self.settings.realtime:
                timing = self.link_timing(now)
                boot_ms = int((now - self.started_wall) * 1e3)
                for msg in codec.encode_link_timing(boot_ms, timing.frame_age_s, timing.latency_s):
                    self.send_gcs(msg)
        if self.settings.realtime and self.plant_link_open and now >= self._next_timesync:
            self._next_timesync = now + TIMESYNC_PERIOD_S
            self.plant.send(codec.encode_timesync_request(time.monotonic_ns()))
        if now >= self._next_second:
            self._next_second = now + 1.0
            self._heartbeat()
            self._seconds += 1
            if self._seconds % 10 == 0:
                self._announce_timing()
            if self.plant_link_open:
                self.plant.send(codec.encode_heartbeat())

    def _open_plant_link(self) -> None:
        """Speak to the plant (a heartbeat) once armed: its flight begins with our first word.

        The plant waits for its flight computer to speak before its first frame. Without
        ``wait_arm`` we are armed from the start; with it, the time a ground station takes
        to upload and arm passes before the plant's clock starts, in real time as in
        lockstep, so a run flies its whole schedule however long the arming took.
        """
        if not self.plant_link_open and self.commanded.armed:
            self.plant_link_open = True
            self.plant.send(codec.encode_heartbeat())

    def _judge_links(self, now: float) -> None:
        """The failsafes on the links' wall-clock silence (see the module docstring)."""
        # (after the plant's last word the frames' silence is the end of the flight)
        silent = self.last_frame_wall is None or self.plant_ended
        sensor_age = None if silent else now - self.last_frame_wall
        gcs_age = None if self.last_gcs_wall is None else now - self.last_gcs_wall
        self.failsafe, notes = update_failsafe(
            self.failsafe, sensor_age, gcs_age, self.settings.failsafe
        )
        self._reply(list(notes))

    def _send_streams(self, now: float) -> None:
        """The telemetry streams due now (:mod:`autopilot.flight.streams`), to every GCS."""
        if self.last_out is None:
            return
        self.streams, ids = streams.due(self.streams, now)
        fast = [i for i in ids if i in streams.FAST]
        if fast:
            messages = gcs_protocol.telemetry_messages(self.last_out, *self._status())
            for i in fast:
                self.send_gcs(messages[streams.FAST.index(i)])
        for i in ids:
            if i not in streams.FAST and (msg := self._stream_message(i)) is not None:
                self.send_gcs(msg)

    def _stream_message(self, message_id: int) -> Any | None:
        """One stream's message now, or None if it has nothing to say yet."""
        fix, home = self.onboard.gps_fix, self.onboard.home_deg
        if fix is not None and self._home_alt_mm is None:  # (the home is the first fix's)
            self._home_alt_mm = fix.alt_mm
        return gcs_protocol.stream_message(
            message_id,
            self.last_out,
            self._status(),
            fix,
            None if home is None or self._home_alt_mm is None else (*home, self._home_alt_mm),
            self.settings.system_id,
        )

    def _on_stream_command(self, request: StreamCommand, sender: tuple[str, int] | None) -> None:
        """SET_MESSAGE_INTERVAL / REQUEST_MESSAGE: the ACK, then the message asked for."""
        self.streams, replies, once = streams.stream_request(self.streams, request)
        self._reply(replies, sender)
        if once is not None and (msg := self._stream_message(once)) is not None:
            self.send_gcs(msg, sender)

    def _heartbeat(self) -> None:
        """HEARTBEAT (fixed wing, generic) and SYS_STATUS with the sensor health bits."""
        mode = self.failsafe.mode
        self.send_gcs(
            codec.encode_heartbeat(
                armed=self.commanded.armed, mode=int(mode), critical=mode != FlightMode.NORMAL
            )
        )
        est = self.last_out.estimate if self.last_out is not None else None
        self.send_gcs(
            codec.encode_sys_status(
                sensors_fresh=self.failsafe.sensor_mode == FlightMode.NORMAL
                and self.stepped_us is not None,
                estimate_healthy=bool(est is not None and est.healthy),
                controller_engaged=self.onboard.engaged,
                rejections=self._rejections(),
                malformed=self.plant.counters.malformed + self.gcs.counters.malformed,
                load_frac=self.load_frac(),
                overruns=self.timing.overruns,
            )
        )

    def run(self, stop: Callable[[], bool] = lambda: False) -> dict[str, Any]:
        """Serve until ``stop()`` is true or ``max_runtime_s`` has passed; return the report.

        Parameters
        ----------
        stop : callable
            Asked once per loop turn (at most 20 ms apart); a signal handler sets what it
            reads, so a signal never interrupts a step (or a compiled kernel) halfway.
        """
        settle_heap()  # before our first word to the plant, which starts its clock
        self._open_plant_link()
        try:
            while not stop() and not self._expired():
                select.select([self.plant, self.gcs], [], [], 0.02)
                self._drain()
                self._open_plant_link()
                if not self._defer_housekeeping(time.monotonic()):
                    self._housekeeping()
        finally:
            self.close()
        return self.report()

    def _defer_housekeeping(self, now: float) -> bool:
        """Real time: True to leave this turn's housekeeping for a later one.

        The telemetry, heartbeats, latency probes and silence judgements wait while a plant
        frame is waiting to be read (it is answered first), for at most ``DEFER_MAX_S``
        since they last ran. Lockstep never defers (the plant waits for us anyway).
        """
        if not self.settings.realtime:
            return False
        if self._last_housekeeping is not None and now - self._last_housekeeping > DEFER_MAX_S:
            return False
        return bool(self._frame_waiting())

    def _frame_waiting(self) -> bool:
        """True if the plant link has a datagram waiting to be read."""
        return bool(select.select([self.plant], [], [], 0.0)[0])

    def _expired(self) -> bool:
        limit = self.settings.max_runtime_s
        return limit is not None and time.monotonic() - self.started_wall > limit

    def load_frac(self) -> float:
        """Share of the control period the last second's steps took (median)."""
        window = self.stats.last_window or self.stats.recent_step
        if window.count == 0:
            return 0.0
        return window.quantile(0.5) / self.timing.period_us

    def _announce_timing(self) -> None:
        """Real time: every 10 s, the loop's timing as an informational STATUSTEXT."""
        if not self.settings.realtime or self.timing.ticks == 0:
            return
        t = self.timing.summary()
        text = f"loop p99 {t['p99_us']:.0f}us overruns {t['overruns']}"
        self._reply([StatusText(Severity.INFO, text)])

    def report(self) -> dict[str, Any]:
        """Counters and timing of the run, for the run folder."""
        step = self.stats.step_wall
        out: dict[str, Any] = {
            "frames": self.stats.frames,
            "repeated_frames": self.stats.repeats,
            "step_us": {"p50": step.quantile(0.5), "p99": step.quantile(0.99), "max": step.max_us},
            "plant_link": self.plant.report(),
            "gcs_link": {**self.gcs.report(), **self.param_lists.report()},
            "estimator_rejections": dataclasses.asdict(self.onboard.rejections),
            # plant-link messages refused by the codec's bounds or as implausibly timed
            "refused_fields": dict(sorted(self.onboard.refused.items())),
            # frames whose step raised (held, flown on): exception -> first frames, us
            "step_failures": {k: v[:10] for k, v in self.step_failures.items()},
        }
        if self.settings.realtime:
            out["loop_timing"] = self.timing.summary()
            out["frame_age_us"] = self.frame_age.summary()
            out["plant_clock_shifts"] = self.clock.shifts  # the plant paused and flew on
            out["link_latency_us"] = self.latency.summary()
        return out

    def close(self) -> None:
        """Close links and logs (idempotent)."""
        self.plant.close()
        self.gcs.close()
        for log in (self.plant_log, self.gcs_log, self.flight_log):
            if log is not None:
                log.close()


def _counters(c: Any) -> dict[str, int]:
    return {k: getattr(c, k) for k in c.__slots__}


#: the warm-up's level flight at 4000 m, 200 m/s, as the plant's frame messages carry it
_WARM_UP_AIR = {"abs_pressure": 615.95, "diff_pressure": 180.0, "temperature": -11.45}  # hPa, degC
_WARM_UP_ALPHA_DEG = 2.636  #: 0.046 rad


def _warm_up_datagram(packer: Any, k: int, step_us: int, fix: bool) -> bytes:
    """Frame ``k`` of the warm-up as the plant packs it: vanes, maybe a fix, then HIL_SENSOR."""
    mav = codec.load_dialect()
    t_us = k * step_us
    frames = [mav.MAVLink_aoa_ssa_message(t_us, _WARM_UP_ALPHA_DEG, 0.0).pack(packer)]
    if fix:  # at home, 4000 m up, 200 m/s north; after the first, 0.1 s old
        gps_us = t_us if k == 0 else t_us - 100_000
        gps = mav.MAVLink_hil_gps_message(
            gps_us, 3, 473_977_000, 85_456_000, 4_000_000, 100, 100, 20000, 20000, 0, 0, 0, 12
        )
        frames.append(gps.pack(packer))
    bits = (1 << 13) - 1  # accel, gyro, mag, pressures, temperature
    sensor = mav.MAVLink_hil_sensor_message(
        t_us, 0.4, 0.0, -9.80665, 0.0, 0.0, 0.0, 0.21, 0.0, 0.43,
        pressure_alt=4000.0, fields_updated=bits, **_WARM_UP_AIR,
    )  # fmt: skip
    frames.append(sensor.pack(packer))
    return b"".join(bytes(f) for f in frames)


def warm_up_kernels(
    law: FlightLaw,
    initial: FlightState,
    limits_rad: np.ndarray,
    plant_ids: tuple[int, int] = (1, 51),
) -> None:
    """Load (after a fresh install: compile) the flight's kernels before saying ready.

    Synthetic level-flight datagrams go through the very path the flight flies
    (:class:`~autopilot.flight.onboard.Onboard`: the frame's messages taken, the step, the
    answer and the record packed), so that exactly its kernels, with its types, are
    compiled, once. Without this the first real frame would take minutes after an install
    and seconds after, and the plant's lockstep watchdog would see a stall.
    """
    step_us = int(round(law.dt_s * 1e6))
    packer = codec.load_dialect().MAVLink(None, srcSystem=plant_ids[0], srcComponent=plant_ids[1])
    # 0.3 s of frames: the start, then frames with a GPS fix 0.1 s old every 25 (the delayed
    # fusion through the history is its own path), as the plant sends them. Then a start
    # without a fix (the plant's first frame has none: its GPS is late), which initialises
    # the filter from the air data instead.
    n = max(3, int(round(0.3e6 / step_us)))
    for first_fix, frames in ((True, n), (False, 2)):
        onboard = Onboard(law, initial, codec.load_dialect(), limits_rad, (*plant_ids, 1, 1))
        for k in range(frames):
            fix = (k == 0 and first_fix) or (k > 0 and k % 25 == 0)
            mode = FlightMode.NORMAL if onboard.started else None
            code = onboard.take(_warm_up_datagram(packer, k, step_us, fix), mode, k)
            if code == frame_messages.FRAME:
                onboard.fly(FlightMode.NORMAL, k)
        onboard.answer_again(0)
