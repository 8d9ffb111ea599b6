"""The plant link's frame messages in compiled code: the sensor frame in, the answer out.

The plant sends, per frame, ``AOA_SSA`` and ``HIL_GPS`` when those sensors sampled, the
truth (``HIL_STATE_QUATERNION``) and the actuator positions (``ACTUATOR_OUTPUT_STATUS``),
and ``HIL_SENSOR`` last; ``HIL_SENSOR`` completes the frame. :func:`take_message` takes them
one at a time, as they arrive, into the flight computer's :data:`LINK` record and, on
``HIL_SENSOR``, writes the frame as the EKF's measurement vector into a
``frame_step.FRAME`` record. The home of the local NED frame is the first GPS fix.
:func:`pack_answer` packs the ``HIL_ACTUATOR_CONTROLS`` of a step and
:func:`pack_flight_record` the step's onboard record (``ATTITUDE``, ``AOA_SSA``,
``F16_CONTROLLER_STATUS``, for ``flight.tlog``). This is the one decoder and encoder of
these messages: the process, log replay and the in-process loops use it.

Nothing out of bounds gets through (:data:`~autopilot.mavlink.codec.field_bounds.FIELD_BOUNDS`):
a refused message is reported by the field that refused it (:data:`REFUSALS`, the
``refused`` of :data:`LINK`) and changes nothing else. A refused ``AOA_SSA``, ``HIL_GPS``
or ``ACTUATOR_OUTPUT_STATUS`` leaves the last good one in place; a refused ``HIL_SENSOR``
leaves the vanes and fix collected for the frame waiting for the real one (a forged frame
slipped in between a frame's messages must not take them away), unless they were what
made it refused. Which frame to fly is :func:`frame_action` (fly, resend the answer, drop
an old frame, refuse an implausible time; ``autopilot.flight.lockstep`` names the rule).
"""

from __future__ import annotations

import math
from types import ModuleType

import numba
import numpy as np

from autopilot.control import layout as ct
from autopilot.estimation import layout as el
from autopilot.flight.lockstep import MAX_FRAME_STEP_US
from autopilot.mavlink.codec.field_bounds import FIELD_BOUNDS, MAX_SAMPLE_AGE_US
from autopilot.mavlink.codec.telemetry import FLOAT32_MAX
from simlink import frame_codec as fc
from simlink.wire import CELSIUS_ZERO_K, GPS_FIX_3D, PA_PER_HPA, THROTTLE_CHANNEL, earth_radii_m

#: The messages of the frame and the step, and the fields each is read or written by (the
#: codec table's rows, in this order).
TABLE_SPEC = (
    (
        "HIL_SENSOR",
        ("time_usec", "xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro", "xmag", "ymag")
        + ("zmag", "abs_pressure", "diff_pressure", "temperature", "fields_updated"),
    ),
    ("AOA_SSA", ("time_usec", "AOA", "SSA")),
    ("HIL_GPS", ("time_usec", "lat", "lon", "alt", "vn", "ve", "vd", "fix_type")),
    ("HIL_STATE_QUATERNION", ("time_usec",)),
    ("ACTUATOR_OUTPUT_STATUS", ("time_usec", "active", "actuator")),
    ("HIL_ACTUATOR_CONTROLS", ("time_usec", "flags", "controls", "mode")),
    ("ATTITUDE", ("time_boot_ms", "roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed")),
    (
        "F16_CONTROLLER_STATUS",
        ("time_usec", "target", "y_c", "e1", "s", "m1_hat", "m2_hat", "u1", "u2")
        + ("surface_cmd", "rejected_samples", "controller", "mode"),
    ),
)
R_SENSOR, R_AOA, R_GPS, R_TRUTH, R_ACT, R_ANSWER, R_ATTITUDE, R_STATUS = range(8)
N_INBOUND = 5  #: rows 0..4 are the plant's frame messages
#: the plant's frame messages by name, and their rows
INBOUND_ROWS = {name: row for row, (name, _) in enumerate(TABLE_SPEC[:N_INBOUND])}
# The fields of each row, by their place in TABLE_SPEC.
HS_TIME, HS_ACC, HS_GYRO, HS_MAG, HS_ABS, HS_DIFF, HS_TEMP, HS_BITS = 0, 1, 4, 7, 10, 11, 12, 13
GP_TIME, GP_LAT, GP_LON, GP_ALT, GP_VEL, GP_FIX = 0, 1, 2, 3, 4, 7

#: What a refused message is counted by (the index is ``LINK.refused``'s code): the
#: bounded fields, then the sample times judged against their frame.
REFUSALS = (
    *(f"HIL_SENSOR.{n}" for n in ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro")),
    *(f"HIL_SENSOR.{n}" for n in ("xmag", "ymag", "zmag")),
    "HIL_SENSOR.temperature",
    "HIL_SENSOR.abs_pressure",
    "HIL_SENSOR.diff_pressure",
    "AOA_SSA.AOA",
    "AOA_SSA.SSA",
    *(f"HIL_GPS.{n}" for n in ("lat", "lon", "alt", "vn", "ve", "vd")),
    *(f"ACTUATOR_OUTPUT_STATUS.{n}" for n in ("elevator", "aileron", "rudder", "throttle")),
    "HIL_SENSOR.time_usec",
    "AOA_SSA.time_usec",
    "HIL_GPS.time_usec",
)
B_ACC, B_GYRO, B_MAG, B_TEMP, B_ABS, B_DIFF, B_AOA, B_SSA = 0, 3, 6, 9, 10, 11, 12, 13
B_LAT, B_LON, B_ALT, B_VEL, B_SURF, B_THROTTLE = 14, 15, 16, 17, 20, 23
B_SENSOR_TIME, B_AOA_TIME, B_GPS_TIME = 24, 25, 26
N_BOUNDED = 24  #: REFUSALS with a value bound (the rest are times)
MAX_REFUSALS = 16  #: refusals one call reports at the most

#: a frame time beyond this is refused outright (its int64 would wrap), us
LATEST_US = float(2**62)
FLY, RESEND, DROP, REFUSE = 0, 1, 2, 3  #: :func:`frame_action`, as ``lockstep.FrameAction``
NONE, FRAME = 4, 5  #: :func:`take_message`: no frame completed; a frame to fly written

#: The flight computer's side of the plant link: the constants of the wire (set once), the
#: frame being assembled, and the identity and mode the answer and the record carry.
LINK = np.dtype(
    [
        ("limits_rad", np.float64, (3,)),
        ("bounds", np.float64, (N_BOUNDED, 2)),
        ("mag_bits", np.int64),
        ("abs_bit", np.int64),
        ("diff_bit", np.int64),
        ("temp_bit", np.int64),
        ("answer_mode", np.int64),
        ("plant_sender", np.int64, (2,)),
        ("sender", np.int64, (3,)),
        ("controller_id", np.int64),
        ("flight_mode", np.int64),
        ("home_set", np.bool_),
        ("home", np.float64, (5,)),
        ("vanes_set", np.bool_),
        ("vanes", np.float64, (3,)),
        ("gps_set", np.bool_),
        ("gps", np.float64, (8,)),
        ("reported", np.float64, (4,)),
        ("has_accepted", np.bool_),
        ("accepted_us", np.int64),
        ("has_stepped", np.bool_),
        ("stepped_us", np.int64),
        ("time_us", np.int64),
        ("n_refused", np.int64),
        ("refused", np.int64, (MAX_REFUSALS,)),
        ("values", np.float64, (len(TABLE_SPEC), fc.MAX_VALUES)),
    ],
    align=True,
)
H_LAT, H_LON, H_MERIDIAN, H_PRIME, H_COS = range(5)  #: ``LINK.home``


def new_link(dialect: ModuleType, limits_rad: np.ndarray, ids: tuple[int, ...]) -> np.recarray:
    """The flight computer's :data:`LINK` record, nothing assembled yet.

    Parameters
    ----------
    dialect : module
        The vehicle's dialect (its ``HIL_SENSOR`` bits and mode flags).
    limits_rad : numpy.ndarray
        (3,) elevator, aileron, rudder position limits, rad (the plant's).
    ids : tuple of int
        (plant system, plant component, our system, our component) ids.

    Returns
    -------
    numpy.recarray
        (1,) the record.
    """
    r = np.zeros(1, dtype=LINK).view(np.recarray)
    k = r[0]
    k.limits_rad = limits_rad
    k.bounds = [(FIELD_BOUNDS[n].low, FIELD_BOUNDS[n].high) for n in REFUSALS[:N_BOUNDED]]
    k.mag_bits = (
        dialect.HIL_SENSOR_UPDATED_XMAG
        | dialect.HIL_SENSOR_UPDATED_YMAG
        | dialect.HIL_SENSOR_UPDATED_ZMAG
    )
    k.abs_bit = dialect.HIL_SENSOR_UPDATED_ABS_PRESSURE
    k.diff_bit = dialect.HIL_SENSOR_UPDATED_DIFF_PRESSURE
    k.temp_bit = dialect.HIL_SENSOR_UPDATED_TEMPERATURE
    k.answer_mode = dialect.MAV_MODE_FLAG_HIL_ENABLED | dialect.MAV_MODE_FLAG_SAFETY_ARMED
    k.plant_sender = ids[0:2]
    k.sender = (ids[2], ids[3], 0)
    k.reported = math.nan
    return r


def table(dialect: ModuleType) -> np.recarray:
    """The codec table of :data:`TABLE_SPEC` (``simlink.frame_codec.codec_table``).

    Parameters
    ----------
    dialect : module
        The vehicle's dialect.

    Returns
    -------
    numpy.recarray
        (1,) read-only.
    """
    t = fc.codec_table(dialect, TABLE_SPEC)
    if any(t[0].field[r, 0] != 0 for r in range(N_INBOUND)):
        raise ValueError("a plant frame message's time_usec is not its first wire value")
    return t


@numba.njit(cache=True, error_model="numpy")
def frame_action(time_us: int, k: np.record) -> int:
    """Fly, resend, drop or refuse a frame, from its time and the frames before it.

    REFUSE a negative time or one more than ``MAX_FRAME_STEP_US`` past the newest accepted
    frame (flown or, while disarmed, only seen; the first frame is accepted at any time
    >= 0); else FLY a frame newer than the one answered (or the first), RESEND for the
    same time, DROP an older one (:mod:`autopilot.flight.lockstep` says why).

    Parameters
    ----------
    time_us : int
        The frame's ``time_usec``.
    k : numpy.record
        The :data:`LINK` record (``accepted_us``, ``stepped_us``).

    Returns
    -------
    int
        ``FLY``, ``RESEND``, ``DROP`` or ``REFUSE``.
    """
    has_newest = k.has_accepted or k.has_stepped
    newest = k.accepted_us if k.has_accepted else k.stepped_us
    if time_us < 0 or (has_newest and time_us - newest > MAX_FRAME_STEP_US):
        return REFUSE
    if not k.has_stepped or time_us > k.stepped_us:
        return FLY
    return RESEND if time_us == k.stepped_us else DROP


@numba.njit(cache=True, error_model="numpy")
def _refuse(k: np.record, code: int) -> bool:
    """Report a refusal (by :data:`REFUSALS` code); always False (the message is refused)."""
    if k.n_refused < MAX_REFUSALS:
        k.refused[k.n_refused] = code
    k.n_refused += 1
    return False


@numba.njit(cache=True, error_model="numpy")
def _bounded(k: np.record, code: int, v: float) -> bool:
    """Finite and in the field's closed bound (``field_bounds.FIELD_BOUNDS``), else refused."""
    if k.bounds[code, 0] <= v <= k.bounds[code, 1]:
        return True
    return _refuse(k, code)


@numba.njit(cache=True, error_model="numpy")
def _timely(k: np.record, code: int, sample_us: float, frame_us: int) -> bool:
    """A sample's time: at most ``MAX_SAMPLE_AGE_US`` older than its frame, not newer."""
    if frame_us - MAX_SAMPLE_AGE_US <= sample_us <= frame_us:
        return True
    return _refuse(k, code)


@numba.njit(cache=True, error_model="numpy")
def _take_vanes(k: np.record, v: np.ndarray, ix: np.ndarray) -> None:
    """An ``AOA_SSA``: kept for its frame if both angles are in bounds."""
    if _bounded(k, B_AOA, v[ix[1]]) and _bounded(k, B_SSA, v[ix[2]]):
        k.vanes[0], k.vanes[1], k.vanes[2] = v[ix[0]], v[ix[1]], v[ix[2]]
        k.vanes_set = True


@numba.njit(cache=True, error_model="numpy")
def _fix_in_bounds(k: np.record, g: np.ndarray) -> bool:
    """``decode_hil_gps``'s checks of a fix (``GPS`` layout of :data:`LINK`): lat .. vd."""
    if g[7] < GPS_FIX_3D:
        return True  # no 3-D fix: no sample, nothing read
    for a in range(6):
        if not _bounded(k, B_LAT + a, g[1 + a]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _take_gps(k: np.record, v: np.ndarray, ix: np.ndarray) -> None:
    """A ``HIL_GPS``: kept for its frame if in bounds; the first one sets the home."""
    g = np.empty(8)
    for a in range(8):
        g[a] = v[ix[a]]
    if not k.home_set and not (_bounded(k, B_LAT, g[1]) and _bounded(k, B_LON, g[2])):
        return
    if not _fix_in_bounds(k, g):
        return
    if not k.home_set:
        lat_deg, lon_deg = g[1] * 1e-7, g[2] * 1e-7
        meridian_m, prime_m = earth_radii_m(lat_deg)
        k.home[H_LAT], k.home[H_LON] = lat_deg, lon_deg
        k.home[H_MERIDIAN], k.home[H_PRIME] = meridian_m, prime_m
        k.home[H_COS] = math.cos(math.radians(lat_deg))
        k.home_set = True
    k.gps[:] = g
    k.gps_set = True


@numba.njit(cache=True, error_model="numpy")
def _take_actuators(k: np.record, v: np.ndarray, ix: np.ndarray) -> None:
    """An ``ACTUATOR_OUTPUT_STATUS``: the reported surfaces (rad) and throttle (NaN: none)."""
    a0 = ix[2]
    throttle = math.nan
    if np.int64(v[ix[1]]) & (1 << THROTTLE_CHANNEL):
        throttle = v[a0 + THROTTLE_CHANNEL]
        if not _bounded(k, B_THROTTLE, throttle):
            return
    for a in range(3):
        if not _bounded(k, B_SURF + a, v[a0 + a]):
            return
    for a in range(3):
        k.reported[a] = v[a0 + a] * k.limits_rad[a]
    k.reported[3] = throttle


@numba.njit(cache=True, error_model="numpy")
def _sensor_in_bounds(k: np.record, v: np.ndarray, ix: np.ndarray) -> bool:
    """``HIL_SENSOR``'s bounds: accel, gyro, then what its ``fields_updated`` bits hold.

    The magnetometer, temperature, static and impact pressure are checked when their bits
    say they sampled; the others are not read.
    """
    for a in range(3):
        if not _bounded(k, B_ACC + a, v[ix[HS_ACC + a]]):
            return False
    for a in range(3):
        if not _bounded(k, B_GYRO + a, v[ix[HS_GYRO + a]]):
            return False
    bits = np.int64(v[ix[HS_BITS]])
    if bits & k.mag_bits == k.mag_bits:
        for a in range(3):
            if not _bounded(k, B_MAG + a, v[ix[HS_MAG + a]]):
                return False
    if bits & k.abs_bit:
        if bits & k.temp_bit and not _bounded(k, B_TEMP, v[ix[HS_TEMP]]):
            return False
        if not _bounded(k, B_ABS, v[ix[HS_ABS]]):
            return False
    return not (bits & k.diff_bit) or _bounded(k, B_DIFF, v[ix[HS_DIFF]])


@numba.njit(cache=True, error_model="numpy")
def _write_sensors(k: np.record, v: np.ndarray, ix: np.ndarray, f: np.record) -> None:
    """The ``HIL_SENSOR``'s samples into the frame's measurement vector (SI)."""
    bits = np.int64(v[ix[HS_BITS]])
    for a in range(3):
        f.meas[el.MZ_GYRO.start + a] = v[ix[HS_GYRO + a]]
        f.meas[el.MZ_ACCEL.start + a] = v[ix[HS_ACC + a]]
    if bits & k.mag_bits == k.mag_bits:
        for a in range(3):
            f.meas[el.MZ_MAG.start + a] = v[ix[HS_MAG + a]]
        f.present[el.SRC_MAG] = 1.0
    if bits & k.abs_bit:
        temperature_k = math.nan
        if bits & k.temp_bit:
            temperature_k = v[ix[HS_TEMP]] + CELSIUS_ZERO_K
        f.meas[el.MZ_BARO_P] = v[ix[HS_ABS]] * PA_PER_HPA
        f.meas[el.MZ_BARO_T] = temperature_k
        f.present[el.SRC_BARO] = 1.0
    if bits & k.diff_bit:
        f.meas[el.MZ_PITOT] = v[ix[HS_DIFF]] * PA_PER_HPA
        f.present[el.SRC_PITOT] = 1.0


@numba.njit(cache=True, error_model="numpy")
def _write_fix(k: np.record, t: int, f: np.record) -> None:
    """The kept 3-D fix into the frame: NED position about the home, velocity, age."""
    g, h = k.gps, k.home
    lat_deg, lon_deg = g[1] * 1e-7, g[2] * 1e-7
    dlon = (lon_deg - h[H_LON] + 180.0) % 360.0 - 180.0
    f.meas[el.MZ_GPS_P.start] = math.radians(lat_deg - h[H_LAT]) * h[H_MERIDIAN]
    f.meas[el.MZ_GPS_P.start + 1] = math.radians(dlon) * h[H_PRIME] * h[H_COS]
    f.meas[el.MZ_GPS_P.start + 2] = -g[3] * 1e-3
    for a in range(3):
        f.meas[el.MZ_GPS_V.start + a] = g[4 + a] * 0.01
    f.meas[el.MZ_GPS_AGE] = (t - np.int64(g[0])) * 1e-6
    f.present[el.SRC_GPS] = 1.0


@numba.njit(cache=True, error_model="numpy")
def _complete(k: np.record, t: int, f: np.record) -> bool:
    """The kept vanes and fix into the frame of ``t``; False if one is refused (dropped)."""
    if k.vanes_set:
        if not _timely(k, B_AOA_TIME, k.vanes[0], t):
            k.vanes_set = False
            return False
        f.meas[el.MZ_VANES.start] = math.radians(k.vanes[1])
        f.meas[el.MZ_VANES.start + 1] = math.radians(k.vanes[2])
        f.present[el.SRC_VANES] = 1.0
    if k.gps_set and k.gps[7] >= GPS_FIX_3D:
        if not _timely(k, B_GPS_TIME, k.gps[0], t):
            k.gps_set = False
            return False
        _write_fix(k, t, f)
    return True


@numba.njit(cache=True, error_model="numpy")
def _take_sensor(k: np.record, v: np.ndarray, ix: np.ndarray, f: np.record) -> int:
    """A ``HIL_SENSOR``: the frame's action, and on ``FRAME`` the frame written into ``f``."""
    if not _sensor_in_bounds(k, v, ix):
        return REFUSE
    if not v[ix[HS_TIME]] < LATEST_US:
        _refuse(k, B_SENSOR_TIME)
        return REFUSE
    t = int(v[ix[HS_TIME]])
    k.time_us = t
    action = frame_action(t, k)
    if action == REFUSE:
        _refuse(k, B_SENSOR_TIME)
        return REFUSE
    if action != FLY:  # a resend or an old frame: its vanes and fix came with it
        k.vanes_set = k.gps_set = False
        return action
    f.time_us = t
    f.meas[:] = np.nan
    f.present[:] = 0.0
    f.estimate_given = False  # measured (the shell gives the estimate of the filter's start)
    if not _complete(k, t, f):
        return REFUSE
    _write_sensors(k, v, ix, f)
    k.vanes_set = k.gps_set = False
    k.has_accepted, k.accepted_us = True, t
    return FRAME


@numba.njit(cache=True, error_model="numpy")
def take_message(link: np.ndarray, table: np.ndarray, frame: np.ndarray, row: int) -> int:
    """Take one plant frame message (its values unpacked into ``LINK.values[row]``).

    Parameters
    ----------
    link : numpy.ndarray
        (1,) :data:`LINK` record, written.
    table : numpy.ndarray
        (1,) the codec table (:func:`table`).
    frame : numpy.ndarray
        (1,) ``frame_step.FRAME`` record: the frame written on ``FRAME``.
    row : int
        The message's table row (``R_SENSOR`` .. ``R_ACT``).

    Returns
    -------
    int
        ``NONE`` for a message that completes no frame; for ``HIL_SENSOR`` its action:
        ``FRAME`` (a frame to fly, in ``frame``), ``RESEND``, ``DROP`` or ``REFUSE``.
        Refusals are appended to ``LINK.refused``.
    """
    k, t, f = link[0], table[0], frame[0]
    v, ix = k.values[row], t.field[row]
    if row == R_SENSOR:
        return _take_sensor(k, v, ix, f)
    if row == R_AOA:
        _take_vanes(k, v, ix)
    elif row == R_GPS:
        _take_gps(k, v, ix)
    elif row == R_ACT:
        _take_actuators(k, v, ix)
    return NONE


@numba.njit(cache=True, error_model="numpy")
def _wire_float(v: float) -> float:
    """``telemetry.wire_float``: a finite value beyond float32's range saturated."""
    if math.isfinite(v) and abs(v) > FLOAT32_MAX:
        return math.copysign(FLOAT32_MAX, v)
    return v


@numba.njit(cache=True, error_model="numpy")
def answer_values(link: np.ndarray, table: np.ndarray, step: np.ndarray) -> None:
    """The step's ``HIL_ACTUATOR_CONTROLS`` values, into ``LINK.values[R_ANSWER]``.

    ``controls[0..2]`` = surface / limit, ``controls[3]`` = throttle (beyond float32's range
    saturated), the rest zero; ``mode`` HIL enabled and armed; ``time_usec`` the frame
    answered last.

    Parameters
    ----------
    link : numpy.ndarray
        (1,) :data:`LINK` record (``stepped_us``, limits), written.
    table : numpy.ndarray
        (1,) the codec table.
    step : numpy.ndarray
        (1,) ``frame_step.STEP`` record of that frame.
    """
    k, t, o = link[0], table[0], step[0]
    ix = t.field[R_ANSWER]
    v = k.values[R_ANSWER]
    v[:] = 0.0
    v[ix[0]] = float(max(k.stepped_us, 0))
    v[ix[3]] = float(k.answer_mode)
    for a in range(3):
        v[ix[2] + a] = _wire_float(o.command_rad[a] / k.limits_rad[a])
    v[ix[2] + 3] = _wire_float(o.throttle_frac)


@numba.njit(cache=True, error_model="numpy")
def pack_answer(
    link: np.ndarray, table: np.ndarray, step: np.ndarray, out: np.ndarray, seq: int
) -> int:
    """The step's ``HIL_ACTUATOR_CONTROLS`` (:func:`answer_values`), packed at ``out[0]``.

    Parameters
    ----------
    link : numpy.ndarray
        (1,) :data:`LINK` record (``stepped_us``, limits, our identity).
    table : numpy.ndarray
        (1,) the codec table.
    step : numpy.ndarray
        (1,) ``frame_step.STEP`` record of that frame.
    out : numpy.ndarray
        Bytes (uint8), written.
    seq : int
        The frame's sequence number.

    Returns
    -------
    int
        The frame's length; -1 where ``struct`` would refuse a value.
    """
    answer_values(link, table, step)
    k = link[0]
    return fc.pack_message(out, 0, k.values[R_ANSWER], table, R_ANSWER, seq, k.sender)


@numba.njit(cache=True, error_model="numpy")
def ieee_remainder(x: float, p: float) -> float:
    """``math.remainder(x, p)`` for finite ``x`` and ``0 < p < 1e300`` (exact, as IEEE 754).

    The remainder is exact, so any correct computation gives ``math.remainder``'s bits:
    this is fdlibm's reduction (``fmod`` by ``2 p``, then at most two exact subtractions
    of ``p``), with the sign of ``x`` kept (a zero result is a zero of ``x``'s sign).

    Parameters
    ----------
    x : float
        A finite value.
    p : float
        A positive finite divisor.

    Returns
    -------
    float
        ``x - n p`` with ``n`` the integer nearest ``x / p`` (ties to even).
    """
    negative = math.copysign(1.0, x) < 0.0
    r = abs(np.fmod(x, p + p))  # C fmod: exact
    if r + r > p:
        r -= p
        if r + r >= p:
            r -= p
    return float(-r if negative else r)


#: the controller output each status array carries (``layout.output_view``), after target
_STATUS_OUTPUTS = (
    ct.OUT_YC.start,
    ct.OUT_E1.start,
    ct.OUT_S.start,
    ct.OUT_M1.start,
    ct.OUT_M2.start,
    ct.OUT_U1.start,
    ct.OUT_U2.start,
    ct.OUT_CMD.start,
)
_EST_RATES = el.EST_RATES.start
_STAMP_LEN = 8  #: a tlog record's big-endian time stamp
_RECORD_SENDER = np.array([1, 1, 0], dtype=np.int64)  #: ``pack_for_log``'s identity


@numba.njit(cache=True, error_model="numpy")
def stamp(out: np.ndarray, pos: int, time_us: int) -> int:
    """A tlog record's big-endian time stamp (negative times as 0) at ``out[pos]``.

    Parameters
    ----------
    out : numpy.ndarray
        Bytes (uint8), written.
    pos : int
        Where the stamp goes.
    time_us : int
        The record's time, us.

    Returns
    -------
    int
        The position after it.
    """
    v = max(time_us, 0)
    for b in range(_STAMP_LEN):
        out[pos + _STAMP_LEN - 1 - b] = (v >> (8 * b)) & 0xFF
    return pos + _STAMP_LEN


@numba.njit(cache=True, error_model="numpy")
def _record_values(k: np.record, t: np.record, o: np.record, m: int, rejected: int) -> None:
    """The values of the record's ``m``-th message (ATTITUDE, AOA_SSA, the status)."""
    row = (R_ATTITUDE, R_AOA, R_STATUS)[m]
    v, j, est, time_us = k.values[row], t.field[row], o.estimate, k.stepped_us
    v[:] = 0.0
    if m == 0:
        v[j[0]] = float((time_us // 1000) % 4294967296)
        v[j[1]] = _wire_float(est[el.EST_PHI])
        v[j[2]] = _wire_float(est[el.EST_THETA])
        psi = est[el.EST_PSI]
        v[j[3]] = ieee_remainder(psi, 2.0 * math.pi) if math.isfinite(psi) else math.nan
        for a in range(3):
            v[j[4 + a]] = _wire_float(est[_EST_RATES + a])
    elif m == 1:
        v[j[0]] = float(time_us)
        v[j[1]] = _wire_float(math.degrees(est[el.EST_ALPHA]))
        v[j[2]] = _wire_float(math.degrees(est[el.EST_BETA]))
    else:
        v[j[0]] = float(time_us)
        for a in range(3):
            v[j[1] + a] = _wire_float(o.target_rad[a])
        for q in range(8):
            for a in range(3):
                v[j[2 + q] + a] = _wire_float(o.diagnostics[_STATUS_OUTPUTS[q] + a])
        v[j[10]] = float(min(rejected, 65535))
        v[j[11]] = float(k.controller_id)
        v[j[12]] = float(k.flight_mode)


@numba.njit(cache=True, error_model="numpy")
def pack_flight_record(
    link: np.ndarray, table: np.ndarray, step: np.ndarray, rejected: int, out: np.ndarray
) -> int:
    """The step's onboard record for ``flight.tlog``, as tlog records at ``out[0]``.

    ``ATTITUDE`` (the estimate's attitude and rates, yaw wrapped to [-pi, pi]), ``AOA_SSA``
    (deg) and ``F16_CONTROLLER_STATUS`` (target, the controller's outputs, the rejected
    samples saturated at 65535, the controller and the failsafe mode it was flown in),
    each behind its time stamp, packed with sequence number 0 from system 1, component 1.

    Parameters
    ----------
    link : numpy.ndarray
        (1,) :data:`LINK` record (``stepped_us``, ``controller_id``, ``flight_mode``).
    table : numpy.ndarray
        (1,) the codec table.
    step : numpy.ndarray
        (1,) ``frame_step.STEP`` record of the step.
    rejected : int
        Samples the estimator has rejected so far, all sources.
    out : numpy.ndarray
        Bytes (uint8), written.

    Returns
    -------
    int
        The length written; -1 where ``struct`` would refuse a value.
    """
    k, t, o = link[0], table[0], step[0]
    pos = 0
    for m in range(3):
        _record_values(k, t, o, m, rejected)
        pos = stamp(out, pos, k.stepped_us)
        row = (R_ATTITUDE, R_AOA, R_STATUS)[m]
        pos = fc.pack_message(out, pos, k.values[row], table, row, 0, _RECORD_SENDER)
        if pos < 0:
            return -1
    return pos
