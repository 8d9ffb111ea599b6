"""A plant-link frame, bytes in, bytes out: the frame's messages, the step, the answer.

:func:`take_datagram` is what the flight computer does with a datagram of the plant:
its frames are checked and unpacked (``simlink.frame_codec``), each message taken as it
comes (``codec.frame_messages.take_message``: field bounds, the frame assembled, which
frame to fly), every message recorded for ``plant_link.tlog``, and, when the shell allows
it, the completed frame flown (:func:`fly`: ``frame_step.step_frame``, the answer and the
step's onboard record packed) in the same call. The flight-computer process drives it for
every plant datagram, in lockstep and real time, signed or not; log replay drives it for
every recorded frame. What the shell keeps for itself are the events: it says when a
frame may be flown at once (:data:`~autopilot.mavlink.codec.frame_messages.LINK`'s
``fly_now``: armed, the filter started, lockstep with the failsafes quiet), judges the
others on the wall clock first and then calls :func:`fly`.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from autopilot.flight.frame_step import step_frame
from autopilot.mavlink.codec import frame_messages as fm
from simlink import frame_codec as fc

DECLINED, FLOWN = -1, 6  #: :func:`take_datagram` beyond ``frame_messages``' actions
MAX_FRAMES = 8  #: frames a plant datagram may hold (the plant sends five at most)
RX_LOG_BYTES = 2048  #: room for one datagram's frames as tlog records
RECORD_BYTES = 512  #: room for the step's onboard record
ANSWER_BYTES = 128  #: room for one answer frame (81 payload bytes, header, checksum)

#: The call's scratch and its outputs: the datagram's frames (``simlink.frame_codec`` rows),
#: the answer's bytes, the received frames as tlog records and the step's onboard record.
IO = np.dtype(
    [
        ("frames", np.int64, (MAX_FRAMES, fc.N_F)),
        ("fly_now", np.bool_),
        ("seq", np.int64),
        ("answer", np.uint8, (ANSWER_BYTES,)),
        ("answer_len", np.int64),
        ("rx_log", np.uint8, (RX_LOG_BYTES,)),
        ("rx_len", np.int64),
        ("rx_count", np.int64),
        ("record", np.uint8, (RECORD_BYTES,)),
        ("record_len", np.int64),
    ],
    align=True,
)


class Flight(NamedTuple):
    """The records of one flight, as the compiled frame takes them (``frame_step``)."""

    memory: np.recarray  #: (1,) flight memory, advanced
    schedule: np.recarray  #: (1,) target schedule, advanced
    frame: np.recarray  #: (1,) this frame's inputs (written by the messages, the override)
    law: np.recarray  #: (1,) the flight law
    step: np.recarray  #: (1,) the step's outputs, written


@numba.njit(cache=True, error_model="numpy")
def step(link: np.ndarray, flight: Flight) -> None:
    """Fly the frame taken last (``frame_step.step_frame``); it becomes the one answered.

    Parameters
    ----------
    link : numpy.ndarray
        (1,) ``frame_messages.LINK``: the reported actuators are the frame's;
        ``stepped_us`` becomes the frame's time.
    flight : Flight
        The flight's records; ``frame`` holds the frame (and the shell's override).
    """
    k, f = link[0], flight.frame[0]
    f.reported[:] = k.reported
    step_frame(flight.memory, flight.schedule, flight.frame, flight.law, flight.step)
    k.has_stepped, k.stepped_us = True, f.time_us


@numba.njit(cache=True, error_model="numpy")
def fly(link: np.ndarray, table: np.ndarray, flight: Flight, io: np.ndarray) -> int:
    """Fly the frame taken last (:func:`step`), then pack its answer and onboard record.

    Parameters
    ----------
    link : numpy.ndarray
        (1,) ``frame_messages.LINK``, written.
    table : numpy.ndarray
        (1,) the codec table (``frame_messages.table``).
    flight : Flight
        The flight's records; ``frame`` holds the frame (and the shell's override).
    io : numpy.ndarray
        (1,) :data:`IO`: ``answer`` and ``record`` are written (``seq`` numbers the answer).

    Returns
    -------
    int
        The answer's length (``io.answer_len``); -1 where ``struct`` would refuse a value of
        the answer or the record (``io.record_len`` -1).
    """
    b = io[0]
    step(link, flight)
    b.answer_len = fm.pack_answer(link, table, flight.step, b.answer, b.seq)
    rejected = 0
    for c in flight.memory[0].rejections:
        rejected += c
    b.record_len = fm.pack_flight_record(link, table, flight.step, rejected, b.record)
    return -1 if b.record_len < 0 else b.answer_len


@numba.njit(cache=True, error_model="numpy")
def _unpack_frames(
    data: np.ndarray, n: int, link: np.ndarray, table: np.ndarray, io: np.ndarray
) -> int:
    """The frames of a datagram this path takes whole, unpacked into ``LINK.values``; or -1.

    Every frame a clean frame of a plant frame message from the plant's identity, each
    message at most once, a ``HIL_SENSOR`` only last (the message-by-message path takes
    the rest).
    """
    b, k = io[0], link[0]
    count = fc.scan_datagram(data, n, table, b.frames)
    seen = np.zeros(fm.N_INBOUND, dtype=np.bool_)
    for i in range(count):
        row = b.frames[i, fc.F_ROW]
        if row >= fm.N_INBOUND or seen[row] or (row == fm.R_SENSOR and i != count - 1):
            return -1
        seen[row] = True
        sender = b.frames[i, fc.F_SYS], b.frames[i, fc.F_COMP]
        if sender[0] != k.plant_sender[0] or sender[1] != k.plant_sender[1]:
            return -1
        start, length = b.frames[i, fc.F_START] + fc.HEADER_LEN, b.frames[i, fc.F_LEN]
        # (a time past 2**53 us is read as the nearest float: the time checks refuse it)
        fc.unpack_payload(data, start, length, table, row, k.values[row])
    return count


@numba.njit(cache=True, error_model="numpy")
def take_datagram(
    data: np.ndarray, n: int, link: np.ndarray, table: np.ndarray, flight: Flight, io: np.ndarray
) -> int:
    """Take a plant datagram: its messages in order, and its frame flown if allowed.

    Parameters
    ----------
    data : numpy.ndarray
        The datagram's bytes (uint8): frames from the link's one peer, checked by the link
        (a signed link's signatures verified).
    n : int
        Its length.
    link : numpy.ndarray
        (1,) ``frame_messages.LINK``, written.
    table : numpy.ndarray
        (1,) the codec table.
    flight : Flight
        The flight's records.
    io : numpy.ndarray
        (1,) :data:`IO`: ``rx_log`` holds the datagram's frames as tlog records, each
        behind its ``time_usec``; on ``FLOWN`` ``answer`` and ``record`` are written.

    Returns
    -------
    int
        ``DECLINED`` (nothing taken) for a datagram that is not only clean plant frame
        messages from the plant, with at most one ``HIL_SENSOR``, last; else the frame's
        action: ``FLOWN`` (``io.fly_now`` and a frame completed), ``frame_messages.FRAME``
        (a frame completed, for the shell to fly), ``RESEND``, ``DROP``, ``REFUSE`` or
        ``NONE`` (no ``HIL_SENSOR``). Refusals are in ``link.refused``.
    """
    k, b = link[0], io[0]
    k.n_refused = 0
    b.rx_len = b.rx_count = 0
    count = _unpack_frames(data, n, link, table, io)
    if count < 1:
        return DECLINED
    action = fm.NONE
    for i in range(count):
        row, start, end = b.frames[i, fc.F_ROW], b.frames[i, fc.F_START], b.frames[i, fc.F_END]
        pos = fm.stamp(b.rx_log, b.rx_len, int(min(k.values[row, 0], fm.LATEST_US)))
        b.rx_log[pos : pos + end - start] = data[start:end]
        b.rx_len = pos + end - start
        b.rx_count += 1
        action = fm.take_message(link, table, flight.frame, row)
    if action == fm.FRAME and b.fly_now:
        fly(link, table, flight, io)
        return FLOWN
    return action
