"""Fly a scenario in process: the compiled loop of :mod:`gcs_tools.offline.loop`, from Python.

:func:`fly_offline` builds the run's records from a :class:`~gcs_tools.closed_loop.LoopSetup`
(the plant at the trim, the flight computer at its start, the scenario's targets), flies
the frames in compiled spans of a simulated second, and takes the events between them: the
filter's start (``autopilot.flight.step.start_filter``, as the flight computer's shell
takes it), a fresh block of the plant's noise, the progress line.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autopilot.config import flight_law
from autopilot.control import layout as ct
from autopilot.estimation.truth import TruthFeedback
from autopilot.estimation.types import EkfParams, RejectionCounts
from autopilot.flight import frame_step as fs
from autopilot.flight import link_frame
from autopilot.flight.step import (
    FlightLaw,
    give_estimate,
    initial_flight_state,
    samples_of,
    schedule_record,
    start_filter,
)
from autopilot.flight.targets import TargetSchedule
from autopilot.mavlink.codec import frame_messages as fm
from autopilot.mavlink.dialect import load_dialect
from gcs_tools.offline import loop
from gcs_tools.offline.checkpoint import restore_checkpoint, save_checkpoint
from simlink.wire import GeoOrigin
from sitl_plant.mavlink import codec as plant_codec
from sitl_plant.mavlink.codec import frame_messages as pm
from sitl_plant.sensors.suite import SensorParams
from sitl_plant.simulation import period

#: Geodetic position of the plant's NED origin in process (the plant process's default).
ORIGIN = GeoOrigin(0.0, 0.0)
FEEDBACKS = ("truth", "ekf")  #: what the flight computer flies on
WIRES = ("equivalent", "bytes")  #: how the frame's values cross (``loop.WIRE_*``)


@dataclass(frozen=True, slots=True)
class OfflineLog:
    """What an in-process run recorded, frame by frame (``loop.Records``, cut to the flight)."""

    dt_s: float  #: the frame period, s
    records: loop.Records  #: the rows of the frames flown
    diverged: bool  #: the run left the envelope, reached the ground or went non-finite
    wall_s: float  #: wall time of the loop, s
    rejections: dict[str, int]  #: samples the EKF rejected, per source (zeros on truth)


def law_for(setup: object, feedback: str) -> FlightLaw:
    """The setup's flight law, on truth feedback or on the EKF.

    Parameters
    ----------
    setup : LoopSetup
        The run's setup.
    feedback : str
        ``"truth"`` or ``"ekf"``.

    Returns
    -------
    FlightLaw
        The configured law; with truth feedback in place of the EKF for ``"truth"``.
    """
    law = flight_law(setup.autopilot, setup.controller)  # type: ignore[attr-defined]
    if feedback == "truth":
        return dataclasses.replace(law, estimator=TruthFeedback())
    return law


def _run(
    setup: object,
    law: FlightLaw,
    schedule: TargetSchedule,
    sensors: SensorParams | None,
    rng: np.random.Generator | None,
    wire: str,
) -> loop.Run:
    """The records of a run at its start."""
    plant = setup.plant  # type: ignore[attr-defined]
    trimmed = setup.trim  # type: ignore[attr-defined]
    period_us = int(round(law.dt_s * 1e6))
    limits = np.array(
        [
            plant.params.elevator_limit_rad,
            plant.params.aileron_limit_rad,
            plant.params.rudder_limit_rad,
        ]
    )
    encoder = pm.encoder_constants(limits, ORIGIN)
    model = period.model_record(plant, sensors, period_us // plant.step_us, encoder)
    if sensors is None:
        aircraft = trimmed.state()
        record = period.start_record(
            aircraft.time_us, aircraft.x, trimmed.command.validated_array(), None, None
        )
        period.observe(record, model)
    else:
        assert rng is not None
        record = period.initial_record(plant, trimmed, sensors, period_us, rng)
    vehicle = load_dialect()
    flight = link_frame.Flight(
        initial_flight_state(law.estimator).memory.copy(),
        schedule_record(schedule),
        fs.new_record(fs.FRAME),
        law.record,
        fs.new_record(fs.STEP),
    )
    return loop.Run(
        loop.TRUTH if sensors is None else loop.EKF,
        loop.WIRE_BYTES if wire == "bytes" else loop.WIRE_VALUES,
        law.dt_s,
        record,
        model,
        pm.table(plant_codec.DIALECT),
        pm.new_io((1, 51), (1, 1), False),
        fm.new_link(vehicle, limits, (1, 51, 1, 1)),
        fm.table(vehicle),
        flight,
        np.zeros(512, dtype=np.uint8),
    )


def _records(n: int) -> loop.Records:
    rows = max(n, 1)
    return loop.Records(
        np.full((rows, loop.N_TRUTH_ROW), np.nan),
        np.full((rows, 3), np.nan),
        np.full((rows, 3), np.nan),
        np.full((rows, 3), np.nan),
        np.full((rows, ct.N_OUTPUT), np.nan),
        np.full((rows, 8), np.nan),
    )


class _Events:
    """What the span loop leaves to Python: the filter's start, the noise, the errors."""

    def __init__(self, run: loop.Run, law: FlightLaw, rng: np.random.Generator | None) -> None:
        self.run, self.law, self.rng = run, law, rng
        self.pending = None  #: the filter's samples until it starts

    def start_filter(self, rec: loop.Records, k: int) -> int:
        """Frame ``k``, taken before the filter started: the start, then its step."""
        flight = self.run.flight
        assert isinstance(self.law.estimator, EkfParams)
        self.pending, estimate = start_filter(
            flight.memory, self.pending, samples_of(flight.frame), self.law.estimator
        )
        give_estimate(flight.frame[0], estimate)
        return int(loop.finish_frame(self.run, rec, k))

    def refill(self) -> None:
        """A fresh block of the plant's noise."""
        assert self.rng is not None
        period.refill_noise(self.run.plant, self.rng)

    def stop(self, code: int, k: int) -> None:
        """Raise for a frame the SITL pair could not fly either."""
        why = {
            loop.STALLED: "the flight computer refused a field of it (the SITL pair would stall)",
            loop.UNPACKABLE: "MAVLink cannot carry one of its values",
        }[code]
        raise ValueError(f"frame {k} ({k * self.run.dt_s:.3f} s): {why}")


@dataclass(slots=True)
class OfflineRun:
    """A run in process at its start: its records, and what its events need."""

    run: loop.Run  #: the loop's records
    rec: loop.Records  #: the rows, NaN until flown
    n: int  #: frames to fly
    events: _Events  #: the filter's start, the noise

    def log(self, m: int, diverged: bool, wall_s: float) -> OfflineLog:
        """The first ``m`` frames' records and the estimator's rejections."""
        counts = RejectionCounts(*(int(c) for c in self.run.flight.memory[0].rejections))
        cut = loop.Records(*(r[:m] for r in self.rec))
        return OfflineLog(self.run.dt_s, cut, diverged, wall_s, dataclasses.asdict(counts))

    def fly(self, k: int, k1: int) -> tuple[int, int]:
        """Fly frames ``k`` .. ``k1 - 1``, taking the events: (first frame not flown, code).

        The code is ``loop.DONE`` at ``k1``, or ``loop.DIVERGED`` after the frame that left
        the envelope; a frame the SITL pair could not fly either raises ValueError.
        """
        while k < k1:
            k, code = loop.fly_span(self.run, self.rec, k, k1)
            if code == loop.EVENT:
                code = self.events.start_filter(self.rec, k)
                k += 1
                if code == loop.GO:
                    self.events.refill()
                    continue
            if code == loop.REFILL:
                self.events.refill()
            elif code == loop.DIVERGED:
                return k, code
            elif code in (loop.STALLED, loop.UNPACKABLE):
                self.events.stop(code, k)
        return k, loop.DONE


def start_run(
    setup: object,
    schedule: TargetSchedule,
    n: int,
    feedback: str = "truth",
    sensors: tuple[SensorParams, int] | None = None,
    wire: str = WIRES[0],
) -> OfflineRun:
    """The setup's run at its start, its kernels loaded (or compiled).

    Parameters
    ----------
    setup : LoopSetup
        From :func:`gcs_tools.closed_loop.prepare`.
    schedule : TargetSchedule
        The targets, as the flight computer has them.
    n : int
        Frames to fly.
    feedback : str
        ``"truth"`` or ``"ekf"``.
    sensors : tuple, optional
        (the plant's sensor models, the seed of its noise); needed for ``"ekf"``.
    wire : str
        ``"equivalent"`` (the values' round trip) or ``"bytes"`` (packed and parsed): the
        same numbers.

    Returns
    -------
    OfflineRun
        Ready to fly.
    """
    if feedback not in FEEDBACKS:
        raise ValueError(f"feedback must be one of {FEEDBACKS}, got {feedback!r}")
    if wire not in WIRES:
        raise ValueError(f"wire must be one of {WIRES}, got {wire!r}")
    law = law_for(setup, feedback)
    params, rng = None, None
    if feedback == "ekf":
        if sensors is None:
            raise ValueError("EKF feedback needs the sensors and their seed")
        params, rng = sensors[0], np.random.default_rng(sensors[1])
    run = _run(setup, law, schedule, params, rng, wire)
    rec = _records(n)
    loop.fly_span(run, rec, 0, 0)  # load the kernels outside the timing
    return OfflineRun(run, rec, n, _Events(run, law, rng))


@dataclass(frozen=True, slots=True)
class Checkpoints:
    """Checkpoints of a flight in process (:mod:`gcs_tools.offline.checkpoint`)."""

    every_s: float | None = None  #: save one every this many simulated seconds (None: none)
    folder: Path | None = None  #: where they go (``checkpoint-<time>s.npz``)
    resume: Path | None = None  #: fly on from this checkpoint instead of the start

    def path(self, time_s: float) -> Path:
        """The file of the checkpoint at ``time_s``."""
        assert self.folder is not None
        return self.folder / f"checkpoint-{time_s:08.3f}s.npz"


def fly_offline(
    setup: object,
    schedule: TargetSchedule,
    n: int,
    feedback: str = "truth",
    sensors: tuple[SensorParams, int] | None = None,
    progress: Callable[[float], None] | None = None,
    wire: str = WIRES[0],
    checkpoints: Checkpoints | None = None,
) -> OfflineLog:
    """Fly the setup's scenario in process and record every frame.

    Parameters
    ----------
    setup : LoopSetup
        From :func:`gcs_tools.closed_loop.prepare`.
    schedule : TargetSchedule
        The targets, as the flight computer has them.
    n : int
        Frames to fly.
    feedback : str
        ``"truth"`` or ``"ekf"``.
    sensors : tuple, optional
        (the plant's sensor models, the seed of its noise); needed for ``"ekf"``.
    progress : callable, optional
        Called with the simulated time about once per simulated second.
    wire : str
        ``"equivalent"`` (the values' round trip) or ``"bytes"`` (packed and parsed): the
        same numbers.
    checkpoints : Checkpoints, optional
        Save the flight's state every ``every_s`` into ``folder``; fly on from ``resume``.

    Returns
    -------
    OfflineLog
        The frames flown (those before a resumed checkpoint from the checkpoint).
    """
    flight = start_run(setup, schedule, n, feedback, sensors, wire)
    cp = checkpoints or Checkpoints()
    events = flight.events
    k = 0
    if cp.resume is not None:
        k = restore_checkpoint(cp.resume, flight.run, flight.rec, events.rng, events.law.gains)
    every = int(round(1.0 / flight.run.dt_s))
    save_every = None if cp.every_s is None else max(1, int(round(cp.every_s / flight.run.dt_s)))
    next_save = None if save_every is None else (k // save_every + 1) * save_every
    code = loop.DONE
    wall0 = time.perf_counter()
    while k < n and code != loop.DIVERGED:
        stop = min(n, (k // every + 1) * every, next_save if next_save is not None else n)
        k, code = flight.fly(k, stop)
        if next_save is not None and k == next_save and code != loop.DIVERGED and k < n:
            if events.pending is not None:
                raise ValueError(f"no checkpoint at frame {k}: the filter has not started yet")
            assert cp.folder is not None and save_every is not None
            save_checkpoint(cp.path(k * flight.run.dt_s), flight.run, flight.rec, k,
                            events.rng, events.law.gains)  # fmt: skip
            next_save += save_every
        if progress is not None and k % every == 0:
            progress(k * flight.run.dt_s)
    return flight.log(k, code == loop.DIVERGED, time.perf_counter() - wall0)
