"""The plant's frame messages from its compiled encoder, as pymavlink messages, for tests.

The plant packs a frame's ``AOA_SSA``, ``HIL_GPS``, ``HIL_STATE_QUATERNION``,
``ACTUATOR_OUTPUT_STATUS`` and ``HIL_SENSOR`` in compiled code from its record
(:func:`sitl_plant.mavlink.codec.frame_messages.encode_frame` over
``sitl_plant.simulation.period``) and takes the flight computer's
``HIL_ACTUATOR_CONTROLS`` the same way (``take_answer``). :func:`frame_messages` builds
that record from typed samples and truth, runs the encoder and parses its datagram with
pymavlink; :func:`take` hands the encoder's answer path a packed ``HIL_ACTUATOR_CONTROLS``.
The records are built as ``gcs_tools.offline.run`` and the plant server build them: the
model record of the shipped plant model with the encoder's constants, the codec table of
the plant's dialect, the link record of the plant's identity.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from sitl_plant.dynamics import state_layout as sl
from sitl_plant.mavlink.codec import DIALECT, GeoOrigin
from sitl_plant.mavlink.codec import frame_messages as pm
from sitl_plant.messages import ImuSample, SensorFrame, SensorTruth
from sitl_plant.sensors import compiled as sc
from sitl_plant.sensors.suite import truth_vectors
from sitl_plant.simulation import period

LIMITS_RAD = np.radians([25.0, 21.5, 30.0])  #: the shipped plant's surface limits, rad
ORIGIN = GeoOrigin(lat_deg=47.3977, lon_deg=8.5456)  #: a NED origin for the tests
PLANT_IDS = (1, 51)  #: the plant's system and component id
AUTOPILOT_IDS = (1, 1)  #: the flight computer's (the plant's peer)
_PLANT_TOML = Path(__file__).resolve().parents[1] / "configs" / "plant.toml"


@functools.cache
def _plant_model() -> Any:
    """The shipped plant model (its packed tables fill the model record)."""
    from sitl_plant.config import build_model, load_plant_config

    return build_model(load_plant_config(_PLANT_TOML))


def model_record(limits_rad: Sequence[float], origin: GeoOrigin) -> np.recarray:
    """The plant's model record with the encoder's constants of ``limits_rad``, ``origin``.

    Parameters
    ----------
    limits_rad : sequence of float
        (3,) elevator, aileron, rudder position limits, rad.
    origin : GeoOrigin
        The plant's NED origin.

    Returns
    -------
    numpy.recarray
        (1,) ``period.model_record`` of the shipped model, without sensors, one step.
    """
    k = pm.encoder_constants(np.asarray(limits_rad, dtype=float), origin)
    return period.model_record(_plant_model(), None, 1, k)


def raw_samples(frame: SensorFrame) -> np.ndarray:
    """The raw-sample vector (``sensors.compiled.S_*``) of a frame (``samples_of`` reversed).

    Parameters
    ----------
    frame : SensorFrame
        The samples; each but the fix stamped with the frame time (the vector has no
        other time).

    Returns
    -------
    numpy.ndarray
        (N_S,) the samples; NaN for a sensor that did not sample, its flag 1.0 if it did.
    """
    s = np.full(sc.N_S, np.nan)
    s[sc.S_ACC : sc.S_ACC + 3] = frame.imu.specific_force_b_m_s2
    s[sc.S_GYRO : sc.S_GYRO + 3] = frame.imu.omega_b_rad_s
    stamped = [frame.imu, frame.mag, frame.baro, frame.pitot, frame.vanes]
    if any(x is not None and x.time_us != frame.time_us for x in stamped):
        raise ValueError("a sample of the raw vector carries the frame time only")
    if frame.mag is not None:
        s[sc.S_MAG : sc.S_MAG + 3], s[sc.S_HAS_MAG] = frame.mag.field_b_gauss, 1.0
    if frame.baro is not None:
        s[sc.S_BARO_P], s[sc.S_BARO_T] = frame.baro.static_pressure_pa, frame.baro.temperature_k
        s[sc.S_HAS_BARO] = 1.0
    if frame.pitot is not None:
        s[sc.S_PITOT], s[sc.S_HAS_PITOT] = frame.pitot.differential_pressure_pa, 1.0
    if frame.vanes is not None:
        s[sc.S_VANES], s[sc.S_VANES + 1] = frame.vanes.alpha_rad, frame.vanes.beta_rad
        s[sc.S_HAS_VANES] = 1.0
    if frame.gps is not None:
        s[sc.S_GPS_P : sc.S_GPS_P + 3] = frame.gps.position_ned_m
        s[sc.S_GPS_V : sc.S_GPS_V + 3] = frame.gps.velocity_ned_m_s
        s[sc.S_GPS_T], s[sc.S_HAS_GPS] = frame.gps.time_us, 1.0
    return s


def at_rest(time_us: int = 0, **changes: Any) -> SensorTruth:
    """A true state at rest at the origin, level, in ISA sea-level air, ``changes`` made.

    Parameters
    ----------
    time_us : int, optional
        Its time, us.
    **changes
        ``SensorTruth`` fields replaced.

    Returns
    -------
    SensorTruth
        101325 Pa, 288.15 K, identity quaternion, everything else zero.
    """
    base: dict[str, Any] = dict(
        time_us=time_us,
        quaternion_bn=np.array([1.0, 0.0, 0.0, 0.0]),
        omega_b_rad_s=np.zeros(3),
        omega_dot_b_rad_s2=np.zeros(3),
        specific_force_b_m_s2=np.zeros(3),
        position_ned_m=np.zeros(3),
        velocity_ned_m_s=np.zeros(3),
        static_pressure_pa=101325.0,
        temperature_k=288.15,
        mach=0.0,
        airspeed_m_s=0.0,
        alpha_rad=0.0,
        beta_rad=0.0,
    )
    return SensorTruth(**{**base, **changes})


def plant_record(
    samples: SensorFrame | None,
    truth: SensorTruth | tuple[np.ndarray, np.ndarray] | None,
    surfaces_rad: Sequence[float],
    throttle: float,
    time_us: int | None = None,
) -> np.recarray:
    """The plant's record (``period.plant_dtype``) at a frame, as the encoder reads it.

    Parameters
    ----------
    samples : SensorFrame or None
        The frame's samples (``p.samples``); None: the IMU reading zeros, nothing else.
    truth : SensorTruth or tuple of numpy.ndarray or None
        The true state, or its ``(x, y)`` (packed state, ``compute_sensor_truth`` vector);
        None: :func:`at_rest`.
    surfaces_rad : sequence of float
        (3,) actual elevator, aileron, rudder, rad (the state's servo positions).
    throttle : float
        The throttle held (``command[3]``).
    time_us : int, optional
        The frame time; default the samples', else the truth's.

    Returns
    -------
    numpy.recarray
        (1,) the record.
    """
    if time_us is None:
        if samples is not None:
            time_us = samples.time_us
        elif isinstance(truth, SensorTruth):
            time_us = truth.time_us
        else:
            time_us = 0
    if samples is None:
        samples = SensorFrame(time_us, ImuSample(time_us, np.zeros(3), np.zeros(3)))
    if samples.time_us != time_us:
        raise ValueError("the record has one time: the samples' frame time")
    if truth is None:
        truth = at_rest(time_us)
    x, y = truth_vectors(truth) if isinstance(truth, SensorTruth) else truth
    x = np.array(x, dtype=float)
    x[sl.ELEVATOR : sl.RUDDER + 1] = surfaces_rad
    command = np.array([*surfaces_rad, throttle], dtype=float)
    record = period.start_record(time_us, x, command, None, None)
    record[0].truth, record[0].samples = y, raw_samples(samples)
    return record


def encode(
    record: np.recarray,
    limits_rad: Sequence[float] = LIMITS_RAD,
    origin: GeoOrigin = ORIGIN,
    *,
    sender: tuple[int, int] = PLANT_IDS,
    seq: int = 0,
) -> bytes:
    """The datagram the plant's compiled encoder packs of a record.

    Parameters
    ----------
    record : numpy.recarray
        (1,) the plant's record (:func:`plant_record`).
    limits_rad : sequence of float, optional
        (3,) the surfaces' position limits, rad.
    origin : GeoOrigin, optional
        The plant's NED origin.
    sender : tuple of int, optional
        The plant's system and component id.
    seq : int, optional
        The first message's sequence number.

    Returns
    -------
    bytes
        The datagram (unsigned).

    Raises
    ------
    OverflowError
        Where the encoder refuses the frame (returns -1), as the plant server does.
    """
    io = pm.new_io(sender, AUTOPILOT_IDS, False)
    model, table = model_record(limits_rad, origin), pm.table(DIALECT)
    n = pm.encode_frame(record, model, table, io, seq)
    if n < 0:
        raise OverflowError("the plant's encoder refused the frame")
    assert n == io[0].datagram_len
    return io[0].datagram[:n].tobytes()


def parse(datagram: bytes, dialect: ModuleType = DIALECT) -> list[Any]:
    """A datagram's messages, parsed by a fresh pymavlink parser of ``dialect``.

    Parameters
    ----------
    datagram : bytes
        Back-to-back MAVLink 2 frames.
    dialect : module, optional
        The pymavlink dialect that reads them.

    Returns
    -------
    list of MAVLink_message
        The messages (``get_msgbuf`` their bytes as received); every byte belongs to one.
    """
    rx = dialect.MAVLink(None)
    messages = rx.parse_buffer(datagram) or []
    assert sum(len(m.get_msgbuf()) for m in messages) == len(datagram)
    assert rx.total_receive_errors == 0
    return messages


def frame_messages(
    samples: SensorFrame | None = None,
    truth: SensorTruth | tuple[np.ndarray, np.ndarray] | None = None,
    surfaces_rad: Sequence[float] = (0.0, 0.0, 0.0),
    throttle: float = 0.0,
    limits_rad: Sequence[float] = LIMITS_RAD,
    origin: GeoOrigin = ORIGIN,
    *,
    time_us: int | None = None,
    sender: tuple[int, int] = PLANT_IDS,
    seq: int = 0,
    dialect: ModuleType = DIALECT,
) -> list[Any]:
    """The messages of one plant frame: built, encoded by the plant, parsed by pymavlink.

    Parameters
    ----------
    samples, truth, surfaces_rad, throttle, time_us
        The frame (:func:`plant_record`).
    limits_rad, origin, sender, seq
        The encoder's constants and identity (:func:`encode`).
    dialect : module, optional
        The dialect that parses the datagram (the flight computer's, to read it as it does).

    Returns
    -------
    list of MAVLink_message
        In the order sent, ``HIL_SENSOR`` last.
    """
    record = plant_record(samples, truth, surfaces_rad, throttle, time_us)
    datagram = encode(record, limits_rad, origin, sender=sender, seq=seq)
    return parse(datagram, dialect)


def by_type(messages: Sequence[Any]) -> dict[str, Any]:
    """The messages by type (each type once in a frame).

    Parameters
    ----------
    messages : sequence of MAVLink_message
        A frame's messages.

    Returns
    -------
    dict
        ``{type: message}``, in the order sent.
    """
    return {m.get_type(): m for m in messages}


class Answer(NamedTuple):
    """What the plant made of a datagram of ``HIL_ACTUATOR_CONTROLS``."""

    frames: int  #: frames it held; ``frame_messages.DECLINED`` if not only answers
    command: np.ndarray | None  #: (4,) the command taken (rad, rad, rad, throttle), or None
    refused: tuple[int, ...]  #: each refused answer's first control out of range (0..3)


def take(
    msg: Any,
    limits_rad: Sequence[float] = LIMITS_RAD,
    time_us: int | None = None,
    *,
    sender: tuple[int, int] = AUTOPILOT_IDS,
    any_time: bool = False,
) -> Answer:
    """Hand the plant's compiled answer path a ``HIL_ACTUATOR_CONTROLS``.

    Parameters
    ----------
    msg : MAVLink_message
        The answer; packed here with pymavlink from ``sender``.
    limits_rad : sequence of float, optional
        (3,) the plant's surface limits, rad.
    time_us : int, optional
        The plant's frame time; default the answer's ``time_usec`` (it answers the frame).
    sender : tuple of int, optional
        The system and component it comes from (the plant's peer is :data:`AUTOPILOT_IDS`).
    any_time : bool, optional
        Real time: an answer to any frame is taken.

    Returns
    -------
    Answer
        The frames, the command taken (None if none was) and the refusals.
    """
    data = bytes(msg.pack(DIALECT.MAVLink(None, srcSystem=sender[0], srcComponent=sender[1])))
    time_us = int(msg.time_usec) if time_us is None else time_us
    record = period.start_record(time_us, np.zeros(sl.N_STATES), np.full(4, np.nan), None, None)
    io = pm.new_io(PLANT_IDS, AUTOPILOT_IDS, False)
    io[0].any_time = any_time
    model = model_record(limits_rad, ORIGIN)
    buf = np.frombuffer(data, dtype=np.uint8)
    frames = pm.take_answer(buf, len(data), record, model, pm.table(DIALECT), io)
    command = record[0].command.copy()
    refused = tuple(int(i) for i in io[0].refused[: min(io[0].n_refused, pm.MAX_REFUSED)])
    return Answer(int(frames), None if np.isnan(command).all() else command, refused)
