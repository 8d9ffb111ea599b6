"""The plant's frame messages in compiled code: the next frame out, the answer in.

:func:`encode_frame` packs a frame of the plant's record (``simulation.period``) as the
plant sends it: ``AOA_SSA`` and ``HIL_GPS`` when those sensors sampled, the truth
(``HIL_STATE_QUATERNION``), the actual surfaces and throttle (``ACTUATOR_OUTPUT_STATUS``)
and ``HIL_SENSOR`` last, each packed by :mod:`simlink.frame_codec`; the wire's units
(degrees, hPa, degC, 1e-7 deg, mm, cm/s, mG) and integer roundings are here only.
:func:`take_answer` takes the flight computer's ``HIL_ACTUATOR_CONTROLS``: the command is
refused whole, by the first control out of range (a surface beyond [-1, 1] of its limit,
the throttle beyond [0, 1], or not a number), or taken into the record. The plant process
and the in-process loops of ``gcs_tools`` use these, and nothing else, for these messages.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from simlink import frame_codec as fc
from simlink.wire import (
    CELSIUS_ZERO_K,
    GPS_FIX_3D,
    PA_PER_HPA,
    SEA_LEVEL_DENSITY_KG_M3,
    STANDARD_GRAVITY_M_S2,
    GeoOrigin,
    clip_int,
    earth_radii_m,
)
from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.mavlink.codec import wire
from sitl_plant.mavlink.codec.wire import UINT16_UNKNOWN
from sitl_plant.sensors import compiled as sc

DECLINED = -1  #: :func:`take_answer`: not a datagram of answers
MAX_REFUSED = 8  #: refused answers one datagram reports at the most

INBOUND = ("HIL_ACTUATOR_CONTROLS",)
ANSWER_FIELDS = ("time_usec", "controls")
#: the frame's messages in the order sent, ``HIL_SENSOR`` last (rows of the outbound table)
OUTBOUND = ("AOA_SSA", "HIL_GPS", "HIL_STATE_QUATERNION", "ACTUATOR_OUTPUT_STATUS", "HIL_SENSOR")
O_AOA, O_GPS, O_TRUTH, O_ACT, O_SENSOR = range(5)
N_OUTBOUND = 5
R_ANSWER = 5  #: the answer's row of the codec table, after the frame's messages
MAX_DATAGRAM = 512  #: a frame's datagram: five messages of at most 70 payload bytes
AOA_FIELDS = ("time_usec", "AOA", "SSA")
GPS_FIELDS = (
    "time_usec",
    "fix_type",
    "lat",
    "lon",
    "alt",
    "eph",
    "epv",
    "vel",
    "vn",
    "ve",
    "vd",
    "cog",
    "satellites_visible",
)
G_TIME, G_FIX, G_LAT, G_LON, G_ALT, G_EPH, G_EPV, G_VEL, G_VN, G_COG, G_SATS = (
    0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 12,
)  # fmt: skip
TRUTH_FIELDS = (
    "time_usec",
    "attitude_quaternion",
    "rollspeed",
    "lat",
    "lon",
    "alt",
    "vx",
    "ind_airspeed",
    "true_airspeed",
    "xacc",
)
Q_TIME, Q_QUAT, Q_RATES, Q_LAT, Q_LON, Q_ALT, Q_VEL, Q_IAS, Q_TAS, Q_ACC = range(10)
ACT_FIELDS = ("time_usec", "active", "actuator")
SENSOR_FIELDS = (
    "time_usec",
    "xacc",
    "xgyro",
    "xmag",
    "abs_pressure",
    "diff_pressure",
    "pressure_alt",
    "temperature",
    "fields_updated",
)
H_TIME, H_ACC, H_GYRO, H_MAG, H_ABS, H_DIFF, H_ALT, H_TEMP, H_BITS = range(9)

# Constants (vector ``k``).
K_LIMITS, K_STEP_S, K_ORIGIN_LAT, K_ORIGIN_LON, K_ORIGIN_M, K_ORIGIN_NCOS = 0, 3, 4, 5, 6, 7
K_PA_PER_HPA, K_CELSIUS_ZERO, K_TO_MG, K_SEA_DENSITY, K_FIX_3D, K_EPH, K_EPV = (
    8, 9, 10, 11, 12, 13, 14,
)  # fmt: skip
K_SATS, K_UNKNOWN16, K_IMU_BITS, K_MAG_BITS, K_BARO_BITS, K_PITOT_BITS = 15, 16, 17, 18, 19, 20
K_FC_SYS, K_FC_COMP, K_OWN_SYS, K_OWN_COMP = 21, 22, 23, 24
#: ``codec.wire``'s ISA constants and g: sea-level pressure Pa and temperature K, lapse
#: K/m, the troposphere's exponent, R J/(kg K), the tropopause's pressure Pa, temperature K
#: and height m, standard gravity m/s^2
K_ISA_SL_PA, K_ISA_SL_K, K_ISA_LAPSE, K_ISA_EXP, K_ISA_R = 25, 26, 27, 28, 29
K_ISA_TROP_PA, K_ISA_TROP_K, K_ISA_TROP_M, K_G = 30, 31, 32, 33
N_K = 34
MAX_FRAMES = 4  #: answers a datagram may hold

#: The plant's side of the link per call: scratch (frames, values), the identities, the
#: frame packed (``datagram``), and what an answer datagram held.
IO = np.dtype(
    [
        ("frames", np.int64, (MAX_FRAMES, fc.N_F)),
        ("values", np.float64, (N_OUTBOUND + 1, fc.MAX_VALUES)),
        ("sender", np.int64, (3,)),
        ("peer", np.int64, (2,)),
        ("datagram", np.uint8, (MAX_DATAGRAM,)),
        ("datagram_len", np.int64),
        ("messages", np.int64),
        ("any_time", np.bool_),
        ("answered", np.bool_),
        ("n_refused", np.int64),
        ("refused", np.int64, (MAX_REFUSED,)),
    ],
    align=True,
)


def table(dialect: Any) -> np.recarray:
    """The plant's codec table: the frame's messages (rows ``O_*``), then the answer.

    Parameters
    ----------
    dialect : module
        The stock dialect the plant speaks.

    Returns
    -------
    numpy.recarray
        (1,) ``simlink.frame_codec.codec_table`` of them.
    """
    fields = (AOA_FIELDS, GPS_FIELDS, TRUTH_FIELDS, ACT_FIELDS, SENSOR_FIELDS)
    spec = (*zip(OUTBOUND, fields, strict=True), (INBOUND[0], ANSWER_FIELDS))
    return fc.codec_table(dialect, spec)


def new_io(sender: tuple[int, int], peer: tuple[int, int], signed: bool) -> np.recarray:
    """The plant's :data:`IO` record.

    Parameters
    ----------
    sender : tuple of int
        Our system and component id.
    peer : tuple of int
        The flight computer's system and component id.
    signed : bool
        Whether our frames are packed for signing (the link is signed).

    Returns
    -------
    numpy.recarray
        (1,) the record.
    """
    r = np.zeros(1, dtype=IO).view(np.recarray)
    r[0].sender = (sender[0], sender[1], 1 if signed else 0)
    r[0].peer = peer
    return r


def encoder_constants(limits_rad: np.ndarray, origin: GeoOrigin) -> np.ndarray:
    """The frame encoder's constants ``K_*``: limits, the origin's geodesy, units, bits.

    Parameters
    ----------
    limits_rad : numpy.ndarray
        (3,) the surfaces' position limits, rad (the normalisation of their positions).
    origin : GeoOrigin
        Latitude and longitude of the plant's NED origin.

    Returns
    -------
    numpy.ndarray
        (N_K,) the constants.
    """
    o_m, o_n = earth_radii_m(origin.lat_deg)
    k = np.zeros(N_K)
    k[K_LIMITS : K_LIMITS + 3] = limits_rad
    k[K_ORIGIN_LAT], k[K_ORIGIN_LON] = origin.lat_deg, origin.lon_deg
    k[K_ORIGIN_M] = o_m
    k[K_ORIGIN_NCOS] = o_n * math.cos(math.radians(origin.lat_deg))
    k[K_PA_PER_HPA], k[K_CELSIUS_ZERO] = PA_PER_HPA, CELSIUS_ZERO_K
    k[K_TO_MG] = 1000.0 / STANDARD_GRAVITY_M_S2
    k[K_SEA_DENSITY], k[K_FIX_3D] = SEA_LEVEL_DENSITY_KG_M3, GPS_FIX_3D
    k[K_EPH] = clip_int(100.0 * wire.GPS_HDOP, 0, UINT16_UNKNOWN - 1)
    k[K_EPV] = clip_int(100.0 * wire.GPS_VDOP, 0, UINT16_UNKNOWN - 1)
    k[K_SATS] = clip_int(wire.GPS_SATELLITES, 0, 254)
    k[K_UNKNOWN16] = UINT16_UNKNOWN
    k[K_IMU_BITS], k[K_MAG_BITS] = wire.IMU_BITS, wire.MAG_BITS
    k[K_BARO_BITS], k[K_PITOT_BITS] = wire.BARO_BITS, wire.PITOT_BITS
    isa = wire
    k[K_ISA_SL_PA], k[K_ISA_SL_K] = isa.ISA_SEA_LEVEL_PA, isa.ISA_SEA_LEVEL_K
    k[K_ISA_LAPSE] = isa.ISA_LAPSE_K_M
    k[K_ISA_EXP] = isa.ISA_TROPOSPHERE_EXPONENT
    k[K_ISA_R] = isa.ISA_R_J_KG_K
    k[K_ISA_TROP_PA], k[K_ISA_TROP_K] = isa.ISA_TROPOPAUSE_PA, isa.ISA_TROPOPAUSE_K
    k[K_ISA_TROP_M], k[K_G] = isa.ISA_TROPOPAUSE_M, STANDARD_GRAVITY_M_S2
    return k


_INT16_MAX = 32767.0
_INT32_MAX = 2147483647.0
_FX, _V_NED = po.OUT_FX, po.TRUTH_V_NED.start


@numba.njit(cache=True, error_model="numpy")
def wire_int(v: float, low: float, high: float) -> tuple[float, bool]:
    """``simlink.wire.clip_int`` as a float (exact, as the codecs' integer fields carry it).

    Parameters
    ----------
    v : float
        The value before rounding.
    low, high : float
        The field's range (integers).

    Returns
    -------
    tuple
        (the nearest integer, half to even, saturated to the range, NaN as 0; False where
        Python's ``round`` would raise: an infinity).
    """
    if math.isnan(v):
        return 0.0, True
    if math.isinf(v):
        return 0.0, False
    return min(max(np.rint(v), low), high), True


@numba.njit(cache=True, error_model="numpy")
def _lat_lon_alt(north: float, east: float, down: float, k: np.ndarray) -> tuple[Any, ...]:
    """The wire position of a NED position: (lat 1e-7 deg, lon, alt mm MSL, ok).

    Flat earth about the origin (its radii in ``k``), the longitude wrapped to [-180, 180);
    an infinite east offset is refused (``ok`` False) as an infinite north or down is, not
    wrapped into a NaN that the wire would carry as 0.
    """
    lat_deg = k[K_ORIGIN_LAT] + math.degrees(north / k[K_ORIGIN_M])
    lon_deg = k[K_ORIGIN_LON] + math.degrees(east / k[K_ORIGIN_NCOS])
    lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
    lat, ok1 = wire_int(lat_deg * 1e7, -900_000_000.0, 900_000_000.0)
    lon, ok2 = wire_int(lon_deg * 1e7, -1_800_000_000.0, 1_800_000_000.0)
    alt, ok3 = wire_int(-1000.0 * down, -_INT32_MAX, _INT32_MAX)
    return lat, lon, alt, ok1 and ok2 and ok3 and not math.isinf(east)


@numba.njit(cache=True, error_model="numpy")
def _pressure_altitude_m(p: float, k: np.ndarray) -> float:
    """ISA 1976 pressure altitude of a static pressure, m (``codec.wire``'s atmosphere in ``k``)."""
    if not p > 0.0:
        return math.nan
    if p >= k[K_ISA_TROP_PA]:
        ratio = p / k[K_ISA_SL_PA]
        return float(k[K_ISA_SL_K] / k[K_ISA_LAPSE] * (ratio ** k[K_ISA_EXP] - 1.0))
    scale_height_m = k[K_ISA_R] * k[K_ISA_TROP_K] / k[K_G]
    return float(k[K_ISA_TROP_M] - scale_height_m * math.log(p / k[K_ISA_TROP_PA]))


@numba.njit(cache=True, error_model="numpy")
def _aoa_values(v: np.ndarray, j: np.ndarray, t: int, s: np.ndarray) -> bool:
    """``AOA_SSA``'s values (deg), if the vanes sampled."""
    if not s[sc.S_HAS_VANES] > 0.0:  # (NaN: absent)
        return False
    v[j[0]] = float(t)
    v[j[1]] = math.degrees(s[sc.S_VANES])
    v[j[2]] = math.degrees(s[sc.S_VANES + 1])
    return True


@numba.njit(cache=True, error_model="numpy")
def _gps_values(v: np.ndarray, j: np.ndarray, s: np.ndarray, k: np.ndarray) -> int:
    """``HIL_GPS``'s values (1e-7 deg, mm, cm/s, cdeg): 1, 0 if no fix arrived, -1 unpackable."""
    if not s[sc.S_HAS_GPS] > 0.0:
        return 0
    v[j[G_TIME]] = s[sc.S_GPS_T]
    v[j[G_FIX]] = k[K_FIX_3D]
    p = sc.S_GPS_P
    lat, lon, alt, ok = _lat_lon_alt(s[p], s[p + 1], s[p + 2], k)
    v[j[G_LAT]], v[j[G_LON]], v[j[G_ALT]] = lat, lon, alt
    vn, ve = s[sc.S_GPS_V], s[sc.S_GPS_V + 1]
    v[j[G_EPH]], v[j[G_EPV]] = k[K_EPH], k[K_EPV]
    vel, ok_v = wire_int(100.0 * math.hypot(vn, ve), 0.0, k[K_UNKNOWN16] - 1.0)
    ok = ok and ok_v
    v[j[G_VEL]] = vel
    for a in range(3):
        w, ok_a = wire_int(100.0 * s[sc.S_GPS_V + a], -_INT16_MAX, _INT16_MAX)
        v[j[G_VN] + a] = w
        ok = ok and ok_a
    if vel == 0.0:
        v[j[G_COG]] = k[K_UNKNOWN16]
    else:
        cog = math.degrees(math.atan2(ve, vn)) % 360.0 * 100.0
        if not math.isfinite(cog):
            ok = False
        else:
            v[j[G_COG]] = np.rint(cog) % 36000.0
    v[j[G_SATS]] = k[K_SATS]
    return 1 if ok else -1


@numba.njit(cache=True, error_model="numpy")
def _truth_values(v: np.ndarray, j: np.ndarray, p: np.record, k: np.ndarray) -> bool:
    """``HIL_STATE_QUATERNION``'s values (the truth, for logs); False where unpackable."""
    x, tr = p.x, p.truth
    v[j[Q_TIME]] = float(p.time_us)
    for a in range(4):
        v[j[Q_QUAT] + a] = x[sl.QW + a]
    for a in range(3):
        v[j[Q_RATES] + a] = x[sl.P + a]
    lat, lon, alt, ok = _lat_lon_alt(x[sl.NORTH], x[sl.EAST], x[sl.DOWN], k)
    v[j[Q_LAT]], v[j[Q_LON]], v[j[Q_ALT]] = lat, lon, alt
    for a in range(3):
        w, ok_a = wire_int(100.0 * tr[_V_NED + a], -_INT16_MAX, _INT16_MAX)
        v[j[Q_VEL] + a] = w
        ok = ok and ok_a
    # equivalent airspeed: V sqrt(rho / rho0), rho = p / (R T)
    density = tr[po.OUT_P_STATIC] / (k[K_ISA_R] * tr[po.TRUTH_TEMPERATURE])
    airspeed = tr[po.OUT_AIRSPEED]
    ias = airspeed * math.sqrt(max(density, 0.0) / k[K_SEA_DENSITY])
    w1, ok1 = wire_int(100.0 * ias, 0.0, k[K_UNKNOWN16])
    w2, ok2 = wire_int(100.0 * airspeed, 0.0, k[K_UNKNOWN16])
    v[j[Q_IAS]], v[j[Q_TAS]] = w1, w2
    ok = ok and ok1 and ok2
    for a in range(3):
        w, ok_a = wire_int(k[K_TO_MG] * tr[_FX + a], -_INT16_MAX, _INT16_MAX)
        v[j[Q_ACC] + a] = w
        ok = ok and ok_a
    return ok


@numba.njit(cache=True, error_model="numpy")
def _actuator_values(v: np.ndarray, j: np.ndarray, p: np.record, k: np.ndarray) -> None:
    """``ACTUATOR_OUTPUT_STATUS``'s values: surfaces / limit, the throttle flown."""
    v[j[0]] = float(p.time_us)
    v[j[1]] = 15.0  # (1 << 4) - 1: three surfaces and the throttle
    for a in range(3):
        v[j[2] + a] = p.x[sl.ELEVATOR + a] / k[K_LIMITS + a]
    v[j[2] + 3] = p.command[3]


@numba.njit(cache=True, error_model="numpy")
def _sensor_values(v: np.ndarray, j: np.ndarray, t: int, s: np.ndarray, k: np.ndarray) -> None:
    """``HIL_SENSOR``'s values (SI but hPa and degC) and its ``fields_updated`` bits."""
    bits = np.int64(k[K_IMU_BITS])
    v[j[H_TIME]] = float(t)
    for a in range(3):
        v[j[H_ACC] + a] = s[sc.S_ACC + a]
        v[j[H_GYRO] + a] = s[sc.S_GYRO + a]
    if s[sc.S_HAS_MAG] > 0.0:
        bits |= np.int64(k[K_MAG_BITS])
        for a in range(3):
            v[j[H_MAG] + a] = s[sc.S_MAG + a]
    if s[sc.S_HAS_BARO] > 0.0:
        bits |= np.int64(k[K_BARO_BITS])
        pressure = s[sc.S_BARO_P]
        v[j[H_ABS]] = pressure / k[K_PA_PER_HPA]
        v[j[H_ALT]] = _pressure_altitude_m(pressure, k)
        v[j[H_TEMP]] = s[sc.S_BARO_T] - k[K_CELSIUS_ZERO]
    if s[sc.S_HAS_PITOT] > 0.0:
        bits |= np.int64(k[K_PITOT_BITS])
        v[j[H_DIFF]] = s[sc.S_PITOT] / k[K_PA_PER_HPA]
    v[j[H_BITS]] = float(bits)


@numba.njit(cache=True, error_model="numpy")
def _frame_values(m: int, p: np.record, t: np.record, k: np.ndarray, v: np.ndarray) -> int:
    """The values of the frame's ``m``-th message: 1, 0 if it is not sent, -1 unpackable."""
    v[:] = 0.0
    j, s = t.field[m], p.samples
    if m == O_AOA:
        return 1 if _aoa_values(v, j, p.time_us, s) else 0
    if m == O_GPS:
        return _gps_values(v, j, s, k)
    if m == O_TRUTH:
        return 1 if _truth_values(v, j, p, k) else -1
    if m == O_ACT:
        _actuator_values(v, j, p, k)
        return 1
    _sensor_values(v, j, p.time_us, s, k)
    return 1


@numba.njit(cache=True, error_model="numpy")
def frame_values(
    plant: np.ndarray, model: np.ndarray, table: np.ndarray, io: np.ndarray, m: int
) -> int:
    """The values of the frame's ``m``-th message (rows ``O_*``) into ``io.values[m]``.

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record (``simulation.period``), at the frame's time.
    model : numpy.ndarray
        (1,) its model record (the encoder's constants ``k``).
    table : numpy.ndarray
        (1,) the codec table (:func:`table`).
    io : numpy.ndarray
        (1,) :data:`IO`, written.
    m : int
        The message's row.

    Returns
    -------
    int
        1; 0 if the message is not sent this frame (the vanes or the GPS did not sample);
        -1 where ``round`` would refuse a value (an infinite integer field).
    """
    return _frame_values(m, plant[0], table[0], model[0].k, io[0].values[m])


@numba.njit(cache=True, error_model="numpy")
def encode_frame(
    plant: np.ndarray, model: np.ndarray, table: np.ndarray, io: np.ndarray, seq: int
) -> int:
    """The datagram of the plant's frame, as the plant sends it, into ``io``.

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record (``simulation.period``), at the frame's time.
    model : numpy.ndarray
        (1,) its model record (the encoder's constants ``k``).
    table : numpy.ndarray
        (1,) the codec table (:func:`table`).
    io : numpy.ndarray
        (1,) :data:`IO`: ``datagram`` and ``messages`` written.
    seq : int
        The first frame's sequence number.

    Returns
    -------
    int
        The datagram's length; -1 where ``struct`` or ``round`` would refuse a value.
    """
    b = io[0]
    pos, count = 0, 0
    for m in range(N_OUTBOUND):
        sent = frame_values(plant, model, table, io, m)
        if sent < 0:
            return -1
        if sent == 0:
            continue
        pos = fc.pack_message(b.datagram, pos, b.values[m], table, m, (seq + count) % 256, b.sender)
        if pos < 0:
            return -1
        count += 1
    b.datagram_len, b.messages = pos, count
    return pos


@numba.njit(cache=True, error_model="numpy")
def _refused(v: np.ndarray, c0: int) -> int:
    """The first control out of range (0..3: ``actuators.CONTROL_NAMES``), or -1."""
    for a in range(4):
        c = v[c0 + a]
        low = 0.0 if a == 3 else -1.0
        if not (math.isfinite(c) and low <= c <= 1.0):
            return a
    return -1


@numba.njit(cache=True, error_model="numpy")
def take_values(plant: np.ndarray, model: np.ndarray, table: np.ndarray, io: np.ndarray) -> bool:
    """The answer in ``io.values[R_ANSWER]``: refused (``io.refused``) or taken (``command``).

    In lockstep (``io.any_time`` False) an answer to another frame than the plant's is
    passed over (neither refused nor taken).

    Parameters
    ----------
    plant : numpy.ndarray
        (1,) the plant's record: ``command`` written when the answer is taken.
    model : numpy.ndarray
        (1,) its model record (the surface limits).
    table : numpy.ndarray
        (1,) the codec table.
    io : numpy.ndarray
        (1,) :data:`IO`: ``answered`` set if the answer to the plant's frame was taken.

    Returns
    -------
    bool
        Whether the answer was taken.
    """
    p, k, b = plant[0], model[0].k, io[0]
    v, ix = b.values[R_ANSWER], table[0].field[R_ANSWER]
    mine = v[ix[0]] == float(p.time_us)
    if not (b.any_time or mine):
        return False
    bad = _refused(v, ix[1])
    if bad >= 0:
        if b.n_refused < MAX_REFUSED:
            b.refused[b.n_refused] = bad
        b.n_refused += 1
        return False
    for a in range(3):  # surfaces: control x limit
        p.command[a] = v[ix[1] + a] * k[K_LIMITS + a]
    p.command[3] = v[ix[1] + 3]
    b.answered = b.answered or mine
    return True


@numba.njit(cache=True, error_model="numpy")
def take_answer(
    data: np.ndarray, n: int, plant: np.ndarray, model: np.ndarray, table: np.ndarray,
    io: np.ndarray,
) -> int:  # fmt: skip
    """Take the flight computer's ``HIL_ACTUATOR_CONTROLS`` of a datagram, if it holds one.

    In lockstep (``io.any_time`` False) only an answer to the frame of the plant's time is
    looked at, and the first one in range is taken; in real time every answer in range is
    taken, the last one staying in force (:func:`take_values`).

    Parameters
    ----------
    data : numpy.ndarray
        The datagram's bytes (uint8), checked by the link.
    n : int
        Its length.
    plant : numpy.ndarray
        (1,) the plant's record: ``command`` written when an answer is taken.
    model : numpy.ndarray
        (1,) its model record (the surface limits).
    table : numpy.ndarray
        (1,) the codec table.
    io : numpy.ndarray
        (1,) :data:`IO`: ``refused`` lists the refused answers' first control out of
        range; ``answered`` whether an answer to the plant's frame was taken.

    Returns
    -------
    int
        ``DECLINED`` for a datagram that is not only answers from the flight computer
        (the link's parser takes it), else how many frames it held.
    """
    b = io[0]
    b.n_refused = 0
    b.answered = False
    count = fc.scan_datagram(data, n, table, b.frames)
    for i in range(count):
        if b.frames[i, fc.F_ROW] != R_ANSWER:
            return DECLINED
        if b.frames[i, fc.F_SYS] != b.peer[0] or b.frames[i, fc.F_COMP] != b.peer[1]:
            return DECLINED
    if count < 1:
        return DECLINED
    for i in range(count):
        start = b.frames[i, fc.F_START] + fc.HEADER_LEN
        fc.unpack_payload(data, start, b.frames[i, fc.F_LEN], table, R_ANSWER, b.values[R_ANSWER])
        if take_values(plant, model, table, io) and not b.any_time:
            break
    return count
