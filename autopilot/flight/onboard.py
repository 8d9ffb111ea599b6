"""The flight computer's memory and its frame events, without sockets, clocks or logs.

:class:`Onboard` holds what the flight computer keeps between frames: the records of the
compiled frame path (:mod:`autopilot.flight.link_frame`: the plant link's, the flight's,
the bytes'), what the ground station has set
(:class:`~autopilot.flight.gcs_commands.CommandedState`), the angle of attack at
engagement (the wings-level target), and the fields refused on the plant link. Its
methods are the events the compiled step does not take: a frame's failsafe mode and the
law in force before it is flown (a parameter change retunes the observers), the filter's
start, a ground-station request. The flight-computer process
(``autopilot/runtime/flight_computer.py``) and log replay (``gcs_tools/replay``) each fly
their frames through one, so a replay takes every decision the flight took.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from types import ModuleType

import numpy as np

from autopilot.estimation.layout import EST_ALPHA
from autopilot.estimation.types import EkfParams, RejectionCounts
from autopilot.flight import frame_step as fs
from autopilot.flight import link_frame
from autopilot.flight.failsafe import FlightMode, engagement_alpha, failsafe_target
from autopilot.flight.gcs_commands import CommandedState, handle_gcs_request
from autopilot.flight.gcs_messages import GcsReply, GcsRequest
from autopilot.flight.step import (
    FlightLaw,
    FlightOutput,
    FlightState,
    give_estimate,
    output_of,
    retune_memory,
    samples_of,
    schedule_of,
    schedule_record,
    start_filter,
)
from autopilot.flight.targets import TargetSchedule
from autopilot.mavlink.codec import frame_messages as fm
from autopilot.mavlink.codec.vehicle_info import GpsFix
from simlink.borrowed import bind

#: the dialect's ``F16_CONTROLLER`` enum, by the law's controller
CONTROLLER_IDS = {"tsmc": 0, "baseline": 1}


class Onboard:
    """The flight computer's memory (module docstring).

    Parameters
    ----------
    law : FlightLaw
        The flight law it starts with.
    initial : FlightState
        The flight state it starts from (``step.initial_flight_state``).
    dialect : module
        The vehicle's dialect (the codec table is generated from it).
    limits_rad : numpy.ndarray
        (3,) the plant's surface position limits, rad.
    ids : tuple of int
        (plant system, plant component, our system, our component) ids.
    armed : bool
        Whether frames are flown from the start (else from a ground station's arming).
    signed : bool
        Whether the answers are packed for signing (the plant link is signed).
    """

    def __init__(
        self,
        law: FlightLaw,
        initial: FlightState,
        dialect: ModuleType,
        limits_rad: np.ndarray,
        ids: tuple[int, int, int, int],
        armed: bool = True,
        signed: bool = False,
    ) -> None:
        self.commanded = CommandedState(armed, TargetSchedule(), law)
        self.table = fm.table(dialect)
        self.link = fm.new_link(dialect, limits_rad, ids)
        self.link[0].sender[2] = 1 if signed else 0
        self.io = fs.new_record(link_frame.IO)
        self.flight = link_frame.Flight(
            initial.memory.copy(),
            schedule_record(TargetSchedule()),
            fs.new_record(fs.FRAME),
            law.record,
            fs.new_record(fs.STEP),
        )
        self.controller_gains = initial.controller_gains  #: the gains the controller flew
        self.ekf_pending = initial.ekf_pending  #: the filter's samples until it starts
        self.filtered = initial.filtered  #: False on truth feedback
        self.trim_alpha_rad: float | None = None  #: alpha at engagement (wings-level target)
        #: plant-link messages refused, by ``MESSAGE.field`` (bounds, implausible times)
        self.refused: Counter[str] = Counter()
        #: the failsafe mode the newest step was flown in (its target is that mode's)
        self.flown_mode = FlightMode.NORMAL
        # The records' fields the shell reads every frame, as plain views (fast to read).
        io, link = self.io, self.link
        self._fly_now, self._seq = io.fly_now, io.seq
        self._answer, self._answer_len = io.answer[0], io.answer_len
        self._record, self._record_len = io.record[0], io.record_len
        self._rx_log, self._rx_len, self._rx_count = io.rx_log[0], io.rx_len, io.rx_count
        self._n_refused, self._refusals = link.n_refused, link.refused[0]
        self._stepped, self._stepped_us = link.has_stepped, link.stepped_us
        self._flight_mode, self._controller_id = link.flight_mode, link.controller_id
        memory, frame = self.flight.memory, self.flight.frame
        self._engaged, self._initialised = memory.engaged, memory.initialised
        self._frame_us, self._has_override = frame.time_us, frame.has_override
        self._override, self._estimate = frame.override_rad[0], self.flight.step.estimate[0]
        # The compiled calls bound to these records' types (no type dispatch per frame).
        scratch = link_frame.Flight(*(r.copy() for r in self.flight))
        empty = np.frombuffer(bytes(16), dtype=np.uint8)
        self._take = bind(
            link_frame.take_datagram, empty, 0, link.copy(), self.table, scratch, io.copy()
        )
        self._fly_step = bind(link_frame.fly, link.copy(), self.table, scratch, io.copy())
        self._pack_answer = bind(
            fm.pack_answer, link.copy(), self.table, scratch.step, io.answer[0].copy(), 0
        )

    @property
    def stepped_us(self) -> int | None:
        """Time of the newest frame flown, us (None before any)."""
        return int(self._stepped_us[0]) if self._stepped[0] else None

    @property
    def gps_fix(self) -> GpsFix | None:
        """The newest GPS fix kept, in ``HIL_GPS`` units; None before the first."""
        k = self.link[0]
        if not k.home_set:
            return None
        t, lat, lon, alt, vn, ve, vd = (float(v) for v in k.gps[:7])
        return GpsFix(int(t), int(lat), int(lon), int(alt), (vn, ve, vd))

    @property
    def home_deg(self) -> tuple[float, float] | None:
        """The home's latitude and longitude (the first fix), deg; None before it."""
        k = self.link[0]
        return (float(k.home[fm.H_LAT]), float(k.home[fm.H_LON])) if k.home_set else None

    @property
    def frame_us(self) -> int:
        """Time of the frame taken last, us."""
        return int(self._frame_us[0])

    @property
    def engaged(self) -> bool:
        """Whether the controller is engaged."""
        return bool(self._engaged[0])

    @property
    def started(self) -> bool:
        """Whether the estimator is flying (the filter started, or truth feedback)."""
        return not self.filtered or bool(self._initialised[0])

    @property
    def last_out(self) -> FlightOutput | None:
        """The step of :attr:`stepped_us` (None before any), as the typed boundary."""
        stepped = self.stepped_us
        return None if stepped is None else output_of(self.flight.step, stepped)

    @property
    def rejections(self) -> RejectionCounts:
        """Samples the estimator has rejected so far, per source."""
        return RejectionCounts(*(int(c) for c in self.flight.memory[0].rejections))

    @property
    def answer(self) -> bytes:
        """The answer packed by the last step (or resend)."""
        return bytes(self._answer[: self._answer_len[0]])

    @property
    def record(self) -> bytes:
        """The last step's onboard record, as tlog records."""
        return bytes(self._record[: self._record_len[0]])

    @property
    def received(self) -> tuple[bytes, int]:
        """The frames of the datagram taken last, as tlog records, and how many."""
        return self._rx_log[: self._rx_len[0]].tobytes(), int(self._rx_count[0])

    def take(self, data: bytes, mode: FlightMode | None, seq: int) -> int:
        """Take a datagram (or one message's frame); fly its frame now if ``mode`` is given.

        Parameters
        ----------
        data : bytes
            MAVLink 2 frames from the plant, checked by the link.
        mode : FlightMode or None
            The failsafe mode to fly a completed frame in, in the same call (the caller
            has judged it); None: leave a completed frame for :meth:`fly`.
        seq : int
            The answer's sequence number.

        Returns
        -------
        int
            ``link_frame.take_datagram``'s code; the refusals are counted in
            :attr:`refused`.
        """
        self._fly_now[0] = mode is not None
        if mode is not None:
            self._prepare(mode)
        self._seq[0] = seq
        code = self._take(
            np.frombuffer(data, dtype=np.uint8), len(data), self.link, self.table, self.flight,
            self.io,
        )  # fmt: skip
        if self._n_refused[0]:
            for i in range(min(int(self._n_refused[0]), fm.MAX_REFUSALS)):
                self.refused[fm.REFUSALS[int(self._refusals[i])]] += 1
        if code == link_frame.FLOWN:
            self._flown()
        return int(code)

    def fly(self, mode: FlightMode, seq: int) -> None:
        """Fly the frame taken last (``take`` returned ``frame_messages.FRAME``) in ``mode``.

        Parameters
        ----------
        mode : FlightMode
            The failsafe mode it is flown in.
        seq : int
            The answer's sequence number.
        """
        self._prepare(mode)
        if not self.started:
            law = self.commanded.law
            assert isinstance(law.estimator, EkfParams)
            self.ekf_pending, estimate = start_filter(
                self.flight.memory, self.ekf_pending, samples_of(self.flight.frame), law.estimator
            )
            give_estimate(self.flight.frame[0], estimate)
        self._seq[0] = seq
        self._fly_step(self.link, self.table, self.flight, self.io)
        self._flown()

    def answer_again(self, seq: int) -> bytes:
        """The answer of the frame flown last, packed again with ``seq`` (a resend).

        Parameters
        ----------
        seq : int
            The sequence number.

        Returns
        -------
        bytes
            The frame.
        """
        self._answer_len[0] = self._pack_answer(
            self.link, self.table, self.flight.step, self._answer, seq
        )
        return self.answer

    def hold(self, seq: int) -> bytes | None:
        """The frame taken last answered with the surfaces of the last step flown (a hold).

        What the flight computer sends when a frame's step failed: the aircraft keeps its
        surfaces for that frame, and a lockstep plant gets its answer.

        Parameters
        ----------
        seq : int
            The sequence number.

        Returns
        -------
        bytes or None
            The answer; None before any step was flown (there are no surfaces to hold).
        """
        if not self._stepped[0]:
            return None
        self._stepped_us[0] = self._frame_us[0]
        return self.answer_again(seq)

    def request(
        self, request: GcsRequest, now_us: int, envelope_rad: tuple[float, float, float]
    ) -> list[GcsReply]:
        """A ground-station request: the commanded state after it, and the replies.

        Parameters
        ----------
        request : GcsRequest
            The decoded request.
        now_us : int
            Simulated time it acts from, us.
        envelope_rad : tuple of float
            Largest accepted |alpha|, |beta|, |phi| of a target, rad.

        Returns
        -------
        list of GcsReply
            The replies, in the order they are sent.
        """
        before = schedule_of(self.flight.schedule)
        commanded = dataclasses.replace(self.commanded, schedule=before)
        self.commanded, replies = handle_gcs_request(commanded, request, now_us, envelope_rad)
        if self.commanded.schedule is not before:
            self.flight = self.flight._replace(schedule=schedule_record(self.commanded.schedule))
        return replies

    def _prepare(self, mode: FlightMode) -> None:
        """Before a step: the law in force (a parameter change retunes), the failsafe's."""
        law = self.commanded.law
        if self.flight.law is not law.record:
            self.flight = self.flight._replace(law=law.record)
        if self._engaged[0] and self.controller_gains is not law.gains:
            if self.controller_gains is not None:
                retune_memory(self.flight.memory, self.controller_gains, law.gains)
            self.controller_gains = law.gains
        override = failsafe_target(mode, self.trim_alpha_rad)
        self._has_override[0] = override is not None
        if override is not None:
            self._override[:] = (override.alpha_rad, override.beta_rad, override.phi_rad)
        self._flight_mode[0] = mode
        self._controller_id[0] = CONTROLLER_IDS[law.controller]

    def _flown(self) -> None:
        """After a step: its mode, the gains it flew, the angle of attack at engagement."""
        if self._answer_len[0] < 0 or self._record_len[0] < 0:
            raise RuntimeError(f"the step of frame {self.stepped_us} us packs no answer")
        self.flown_mode = FlightMode(int(self._flight_mode[0]))
        engaged = bool(self._engaged[0])
        if engaged:
            self.controller_gains = self.commanded.law.gains
        if self.trim_alpha_rad is None:
            alpha = float(self._estimate[EST_ALPHA])
            self.trim_alpha_rad = engagement_alpha(None, engaged, alpha)
