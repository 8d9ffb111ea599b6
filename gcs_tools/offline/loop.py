"""The in-process loop, compiled: the plant's period step and the flight computer's frame step.

:func:`fly_span` flies frames of a run with no Python between them, composing the two
processes' own compiled steps: the plant's period (``sitl_plant.simulation.period``), and
the flight computer's frame step (``autopilot.flight.link_frame.step``, every decision in
``autopilot.flight.frame_step``). Two feedbacks:

- ``TRUTH``: the plant's true outputs are the estimate (``frame_step.GIVEN``), the command
  goes to the plant as it is; the plant's time for the model is ``k * dt`` in seconds
  (the design loop's time base since the project began: the plant process counts integer
  microseconds, ``time_us * 1e-6``, and the two may differ in the last bit, which the
  time-varying uncertainties carry into the flight, so the truth loop's recorded numbers
  keep their own).
- ``EKF``: the plant's sensors, the frame's messages built by the plant's encoder
  (``sitl_plant.mavlink.codec.frame_messages.frame_values``), carried over the wire as
  MAVLink carries them (``simlink.frame_codec.round_trip``: float32 fields rounded, or,
  with ``WIRE_BYTES``, packed and parsed), taken by the flight computer's decoder
  (``autopilot.mavlink.codec.frame_messages.take_message``), the EKF and the controller,
  and the answer back the same way (``answer_values``, ``take_values``): the numbers of the
  SITL pair, bit for bit. The filter's start is an event of the flight computer's shell:
  the span stops there (``EVENT``) and :mod:`gcs_tools.offline.run` starts it in Python.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from autopilot.estimation import layout as el
from autopilot.flight import link_frame
from autopilot.mavlink.codec import frame_messages as fm
from simlink import frame_codec as fc
from simlink.borrowed import borrowed
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.integrate import Airframe
from sitl_plant.mavlink.codec import frame_messages as pm
from sitl_plant.simulation import period

TRUTH, EKF = 0, 1  #: ``Run.feedback``
WIRE_VALUES, WIRE_BYTES = 0, 1  #: ``Run.wire``: the values' round trip, or bytes
#: :func:`fly_span`'s stop codes: all flown; the plant left the envelope; the filter's start
#: (an event of Python's); the flight computer did not fly a frame (it refused a field);
#: MAVLink cannot carry a value; the noise block needs drawing (Python's generator)
GO, DONE, DIVERGED, EVENT, STALLED, UNPACKABLE, REFILL = 0, 1, 2, 3, 4, 5, 6
N_TRUTH_ROW = 10  #: alpha, beta, phi, theta, psi, p, q, r, airspeed, altitude (``OUT_*``)
_SURF0, _SURF1 = sl.ELEVATOR, sl.RUDDER + 1
_EST_RATES = el.EST_RATES.start
#: the flight computer's table row of each plant frame message (plant rows ``O_*``)
FC_ROWS = np.array([fm.R_AOA, fm.R_GPS, fm.R_TRUTH, fm.R_ACT, fm.R_SENSOR], dtype=np.int64)


class Run(NamedTuple):
    """The records of one in-process run, as :func:`fly_span` takes them."""

    feedback: int  #: ``TRUTH`` or ``EKF``
    wire: int  #: ``WIRE_VALUES`` or ``WIRE_BYTES``
    dt_s: float  #: the frame period, s
    plant: np.ndarray  #: (1,) the plant's record (``period.plant_dtype``)
    model: np.ndarray  #: (1,) its model (``period.model_record``)
    plant_table: np.ndarray  #: the plant's codec table
    plant_io: np.ndarray  #: (1,) the plant's codec record (``frame_messages.IO``)
    link: np.ndarray  #: (1,) the flight computer's ``frame_messages.LINK``
    fc_table: np.ndarray  #: the flight computer's codec table
    flight: link_frame.Flight  #: the flight's records
    wire_buffer: np.ndarray  #: uint8 scratch for ``WIRE_BYTES``


class Records(NamedTuple):
    """One row per frame, written as each is flown (NaN where not)."""

    truth: np.ndarray  #: (n, 10) true alpha .. altitude (``OUT_ALPHA`` .. ``OUT_ALTITUDE``)
    target: np.ndarray  #: (n, 3) the target flown, rad
    command: np.ndarray  #: (n, 3) the surface command the plant flies, rad
    surface: np.ndarray  #: (n, 3) the plant's actual surfaces at the frame, rad
    diagnostics: np.ndarray  #: (n, N_OUTPUT) the controller's outputs
    estimate: np.ndarray  #: (n, 8) the estimate's angles and rates (NaN unless healthy)


@numba.njit(cache=True, error_model="numpy")
def _carry(v: np.ndarray, table: np.ndarray, row: int, run: Run) -> bool:
    """A message's values over the wire (in place): their round trip, or bytes and back."""
    if run.wire == WIRE_VALUES:
        return fc.round_trip(v, table, row)
    buf = borrowed(run.wire_buffer)
    end = fc.pack_message(buf, 0, v, table, row, 0, np.zeros(3, dtype=np.int64))
    if end < 0:
        return False
    fc.unpack_payload(buf, fc.HEADER_LEN, int(buf[1]), table, row, v)
    return True


@numba.njit(cache=True, error_model="numpy")
def take_frame(run: Run) -> int:
    """The plant's frame through the wire to the flight computer: ``GO`` once it is taken.

    ``STALLED`` if the flight computer did not take it as a frame to fly (a field it
    refused: the SITL pair would wait on it), ``UNPACKABLE`` if MAVLink cannot carry it.
    """
    b, k = run.plant_io[0], run.link[0]
    action = fm.NONE
    for m in range(pm.N_OUTBOUND):
        sent = pm.frame_values(run.plant, run.model, run.plant_table, run.plant_io, m)
        if sent < 0:
            return UNPACKABLE
        if sent == 0:
            continue
        v = b.values[m]
        if not _carry(v, run.plant_table, m, run):
            return UNPACKABLE
        row = FC_ROWS[m]
        k.values[row] = v
        action = fm.take_message(run.link, run.fc_table, run.flight.frame, row)
    return GO if action == fm.FRAME else STALLED


@numba.njit(cache=True, error_model="numpy")
def truth_frame(run: Run) -> None:
    """On truth feedback the frame is the plant's outputs, given whole, and its actuators.

    Parameters
    ----------
    run : Run
        The run's records: the flight computer's frame record and reported actuators are
        written from the plant's.
    """
    p, f = run.plant[0], run.flight.frame[0]
    f.time_us = p.time_us
    f.estimate_given, f.given_healthy = True, True
    f.given[:] = p.outputs[0 : el.N_EST]
    f.given_variance[:] = 0.0
    k = run.link[0]
    k.reported[0:3] = p.x[_SURF0:_SURF1]
    k.reported[3] = p.command[3]


@numba.njit(cache=True, error_model="numpy")
def _command(run: Run) -> int:
    """The step's command to the plant: as it is (truth), or its answer over the wire."""
    p, o = run.plant[0], run.flight.step[0]
    if run.feedback == TRUTH:
        p.command[0:3] = o.command_rad
        p.command[3] = o.throttle_frac
        return GO
    fm.answer_values(run.link, run.fc_table, run.flight.step)
    v = run.plant_io[0].values[pm.R_ANSWER]
    v[:] = run.link[0].values[fm.R_ANSWER]
    if not _carry(v, run.plant_table, pm.R_ANSWER, run):
        return UNPACKABLE
    run.plant_io[0].n_refused = 0
    taken = pm.take_values(run.plant, run.model, run.plant_table, run.plant_io)
    return GO if taken else STALLED


@numba.njit(cache=True, error_model="numpy")
def _record(run: Run, rec: Records, k: int) -> None:
    """Frame ``k``'s row of every record (the plant's surfaces as they were at the frame)."""
    p, o = run.plant[0], run.flight.step[0]
    if run.feedback == TRUTH:
        rec.truth[k] = p.outputs[0:N_TRUTH_ROW]
    else:  # (the sensor truth starts with the same outputs)
        rec.truth[k] = p.truth[0:N_TRUTH_ROW]
    rec.target[k] = o.target_rad
    rec.command[k] = p.command[0:3]
    rec.surface[k] = p.x[_SURF0:_SURF1]
    rec.diagnostics[k] = o.diagnostics
    if o.healthy:
        rec.estimate[k, 0:5] = o.estimate[0:5]
        rec.estimate[k, 5:8] = o.estimate[_EST_RATES : _EST_RATES + 3]


@numba.njit(cache=True, error_model="numpy")
def finish_frame(run: Run, rec: Records, k: int, airframe: Airframe | None = None) -> int:
    """Frame ``k`` from its step on: the step, the command, the record, the plant's period.

    Parameters
    ----------
    run : Run
        The run's records.
    rec : Records
        Row ``k`` is written.
    k : int
        The frame.
    airframe : Airframe, optional
        ``period.airframe_of(run.model)``, taken once per span (None: taken here).

    Returns
    -------
    int
        ``GO``; ``DIVERGED`` if the plant left the tables' range, reached the ground or
        went non-finite;
        ``STALLED`` or ``UNPACKABLE`` as for :func:`take_frame`.
    """
    if airframe is None:
        airframe = period.airframe_of(run.model)
    p = run.plant[0]
    link_frame.step(run.link, run.flight)
    code = _command(run)
    if code != GO:
        return code
    _record(run, rec, k)
    if run.feedback == TRUTH:
        period.advance_aircraft(run.plant, run.model, k * run.dt_s, airframe)
        observed = period.observe(run.plant, run.model, airframe)
        return GO if observed and not p.ground_contact else DIVERGED
    flying = period.advance_aircraft(run.plant, run.model, p.time_us * 1e-6, airframe)
    for v in p.x:
        if not np.isfinite(v):
            flying = False
    if not flying:
        return DIVERGED
    return GO if period.sense(run.plant, run.model, airframe) else UNPACKABLE


@numba.njit(cache=True, error_model="numpy")
def fly_span(run: Run, rec: Records, k0: int, k1: int) -> tuple[int, int]:
    """Fly frames ``k0`` .. ``k1 - 1``, or stop at the first that cannot go on.

    Parameters
    ----------
    run : Run
        The run's records, advanced.
    rec : Records
        The rows of the frames flown are written.
    k0, k1 : int
        The span.

    Returns
    -------
    tuple of int
        (the first frame not flown, the stop code): ``DONE`` at ``k1``; ``REFILL`` (the
        noise block needs drawing); ``EVENT`` (the filter's start: that frame is taken,
        :func:`finish_frame` flies it); ``DIVERGED`` (after that frame's step and record);
        ``STALLED`` or ``UNPACKABLE`` (that frame not flown).
    """
    airframe = period.airframe_of(run.model)
    for k in range(k0, k1):
        if run.feedback == TRUTH:
            truth_frame(run)
        else:
            code = take_frame(run)
            if code != GO:
                return k, code
            if not run.flight.memory[0].initialised:
                return k, EVENT
        code = finish_frame(run, rec, k, airframe)
        if code != GO:
            return k + 1, code
        if period.NOISE_BLOCK - run.plant[0].cursor[0] < period.MOST_DRAWS:
            return k + 1, REFILL
    return k1, DONE
