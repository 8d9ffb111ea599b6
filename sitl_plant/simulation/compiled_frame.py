"""A lockstep frame of the plant compiled: the answer's bytes in, the next frame's bytes out.

:func:`answer_and_advance` is what the plant process does between two sensor frames, from
the flight computer's ``HIL_ACTUATOR_CONTROLS`` datagram to the datagram of the next
frame, with no Python between: the answer is checked as the server checks it (the frame it
answers, every control in range: ``codec.refused_control``) and decoded
(``codec.decode_actuator_controls``); the aircraft advances by the RK4 kernels of
:func:`sitl_plant.simulation.model.step`; the sensors sample the new state
(:func:`sitl_plant.sensors.compiled.sample_packed`, drawing from noise drawn beforehand);
and the frame's messages are encoded as ``codec.encode_frame_messages`` encodes them and
packed by :mod:`simlink.frame_codec` as the endpoint packs them.

An answer it cannot take (another message, another sender, another frame's time, a
control out of range) it declines before anything is written, and the server's Python
path decides about it as always. ``tests/sitl_plant/test_frame_lane.py`` holds the two
paths equal byte for byte.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from simlink import frame_codec as fc
from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.integrate import advance_packed
from sitl_plant.dynamics.outputs import compute_sensor_truth
from sitl_plant.sensors import compiled as sc

TAKEN, DECLINED, UNPACKABLE = 0, 1, 2  #: codes of :func:`answer_and_advance`

INBOUND = ("HIL_ACTUATOR_CONTROLS",)
ANSWER_FIELDS = ("time_usec", "controls")
#: the frame's messages in the order sent, ``HIL_SENSOR`` last (rows of the outbound table)
OUTBOUND = ("AOA_SSA", "HIL_GPS", "HIL_STATE_QUATERNION", "ACTUATOR_OUTPUT_STATUS", "HIL_SENSOR")
O_AOA, O_GPS, O_TRUTH, O_ACT, O_SENSOR = range(5)
R_ANSWER = 5  #: the answer's row of the codec table, after the frame's messages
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
#: ``codec.air_data``'s ISA constants and g: sea-level pressure Pa and temperature K, lapse
#: K/m, the troposphere's exponent, R J/(kg K), the tropopause's pressure Pa, temperature K
#: and height m, standard gravity m/s^2
K_ISA_SL_PA, K_ISA_SL_K, K_ISA_LAPSE, K_ISA_EXP, K_ISA_R = 25, 26, 27, 28, 29
K_ISA_TROP_PA, K_ISA_TROP_K, K_ISA_TROP_M, K_G = 30, 31, 32, 33
N_K = 34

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
    """``codec.wire.lat_lon_alt``: (lat 1e-7 deg, lon, alt mm, ok)."""
    lat_deg = k[K_ORIGIN_LAT] + math.degrees(north / k[K_ORIGIN_M])
    lon_deg = k[K_ORIGIN_LON] + math.degrees(east / k[K_ORIGIN_NCOS])
    lon_deg = (lon_deg + 180.0) % 360.0 - 180.0
    lat, ok1 = wire_int(lat_deg * 1e7, -900_000_000.0, 900_000_000.0)
    lon, ok2 = wire_int(lon_deg * 1e7, -1_800_000_000.0, 1_800_000_000.0)
    alt, ok3 = wire_int(-1000.0 * down, -_INT32_MAX, _INT32_MAX)
    return lat, lon, alt, ok1 and ok2 and ok3


@numba.njit(cache=True, error_model="numpy")
def _pressure_altitude_m(p: float, k: np.ndarray) -> float:
    """``codec.air_data.pressure_altitude_m`` (its constants in ``k``)."""
    if not p > 0.0:
        return math.nan
    if p >= k[K_ISA_TROP_PA]:
        ratio = p / k[K_ISA_SL_PA]
        return float(k[K_ISA_SL_K] / k[K_ISA_LAPSE] * (ratio ** k[K_ISA_EXP] - 1.0))
    scale_height_m = k[K_ISA_R] * k[K_ISA_TROP_K] / k[K_G]
    return float(k[K_ISA_TROP_M] - scale_height_m * math.log(p / k[K_ISA_TROP_PA]))


@numba.njit(cache=True, error_model="numpy")
def encode_frame(  # noqa: PLR0913, PLR0915 - one message's fields after another
    t: int,
    x: np.ndarray,
    tr: np.ndarray,
    s: np.ndarray,
    throttle: float,
    k: np.ndarray,
    outbound: tuple[Any, ...],
    values: tuple[np.ndarray, ...],
    out: np.ndarray,
    seq: int,
) -> tuple[int, int]:
    """The datagram of a frame, as ``codec.encode_frame_messages`` and ``send_many`` give it.

    Parameters
    ----------
    t : int
        The frame's time, us.
    x, tr, s : numpy.ndarray
        The aircraft's state, its sensor truth and the frame's raw samples (``S_*``).
    throttle : float
        The throttle in force.
    k : numpy.ndarray
        Constants ``K_*``.
    outbound : tuple
        (the codec table, rows :data:`OUTBOUND` then the answer; our (3,) identity: system,
        component, incompatibility flags).
    values : tuple of numpy.ndarray
        Scratch value vectors, one per message.
    out : numpy.ndarray
        The datagram's bytes, written.
    seq : int
        The first frame's sequence number.

    Returns
    -------
    tuple of int
        (length, messages); length -1 where ``struct`` or ``round`` would raise.
    """
    table, sender = outbound[0], outbound[1]
    pos, count = 0, 0
    for m in range(5):
        v = values[m]
        v[:] = 0.0
        j = table[0].field[m]
        ok = True
        if m == O_AOA:
            if not s[sc.S_HAS_VANES] > 0.0:  # (NaN: absent)
                continue
            v[j[0]] = float(t)
            v[j[1]] = math.degrees(s[sc.S_VANES])
            v[j[2]] = math.degrees(s[sc.S_VANES + 1])
        elif m == O_GPS:
            if not s[sc.S_HAS_GPS] > 0.0:
                continue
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
        elif m == O_TRUTH:
            v[j[Q_TIME]] = float(t)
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
            # equivalent_airspeed_m_s: V sqrt(rho / rho0), rho = p / (R T)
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
        elif m == O_ACT:
            v[j[0]] = float(t)
            v[j[1]] = 15.0  # (1 << 4) - 1: three surfaces and the throttle
            for a in range(3):
                v[j[2] + a] = x[sl.ELEVATOR + a] / k[K_LIMITS + a]
            v[j[2] + 3] = throttle
        else:  # HIL_SENSOR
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
                p = s[sc.S_BARO_P]
                v[j[H_ABS]] = p / k[K_PA_PER_HPA]
                v[j[H_ALT]] = _pressure_altitude_m(p, k)
                v[j[H_TEMP]] = s[sc.S_BARO_T] - k[K_CELSIUS_ZERO]
            if s[sc.S_HAS_PITOT] > 0.0:
                bits |= np.int64(k[K_PITOT_BITS])
                v[j[H_DIFF]] = s[sc.S_PITOT] / k[K_PA_PER_HPA]
            v[j[H_BITS]] = float(bits)
        if not ok:
            return -1, count
        pos = fc.pack_message(out, pos, v, table, m, (seq + count) % 256, sender)
        if pos < 0:
            return -1, count
        count += 1
    return pos, count


@numba.njit(cache=True, error_model="numpy")
def answer_and_advance(  # noqa: PLR0913 - the answer's bytes, the plant's memory and its lane
    data: np.ndarray,
    n: int,
    memory: tuple[Any, ...],
    fixed: tuple[Any, ...],
    buffers: tuple[Any, ...],
) -> tuple[int, int, int, int]:
    """Take the flight computer's answer, fly the period and encode the next frame.

    Parameters
    ----------
    data : numpy.ndarray
        The answer datagram's bytes (uint8); ``n`` of them.
    n : int
        Its length.
    memory : tuple
        (x, scalars: int64 [time us, envelope exceeded, sequence number], command (4,),
        sensor truth, raw samples, ``ss``, ``sn``, GPS ring times and values, draws
        cursor, draws ``z``); updated in place when taken.
    fixed : tuple
        (plant params, tables, engine; integration steps per frame, step us; ``k``; the
        sensors' ``sc`` and ``sp``; the answer's id table, slots and field index;
        :func:`encode_frame`'s ``outbound``).
    buffers : tuple
        (frame records, answer values, outbound values (5), datagram bytes).

    Returns
    -------
    tuple of int
        (code ``TAKEN`` / ``DECLINED`` / ``UNPACKABLE``, datagram length, messages in it,
        draws used). ``DECLINED`` writes nothing; ``UNPACKABLE`` (a value ``struct`` or
        ``round`` would refuse, or a full GPS ring) has flown the period and cannot send
        its frame.
    """
    x, scalars, command, tr, s = memory[0], memory[1], memory[2], memory[3], memory[4]
    ss, sn, gps_t, gps_pv, cursor, z = (
        memory[5],
        memory[6],
        memory[7],
        memory[8],
        memory[9],
        memory[10],
    )
    params, tables, engine, n_sub, step_us = fixed[0], fixed[1], fixed[2], fixed[3], fixed[4]
    k, s_c, s_p, outbound = fixed[5], fixed[6], fixed[7], fixed[8]
    table = outbound[0]
    a_ix = table[0].field[R_ANSWER]
    frames, a_values, values, out = buffers[0], buffers[1], buffers[2], buffers[3]
    count = fc.scan_datagram(data, n, table, frames)
    if count != 1 or frames[0, fc.F_ROW] != R_ANSWER or data[2] != 0:
        return DECLINED, 0, 0, 0
    if frames[0, fc.F_SYS] != k[K_FC_SYS] or frames[0, fc.F_COMP] != k[K_FC_COMP]:
        return DECLINED, 0, 0, 0
    start = frames[0, fc.F_START] + fc.HEADER_LEN
    if not fc.unpack_payload(data, start, frames[0, fc.F_LEN], table, R_ANSWER, a_values):
        return DECLINED, 0, 0, 0
    t = scalars[0]
    if a_values[a_ix[0]] != float(t):
        return DECLINED, 0, 0, 0
    c0 = a_ix[1]
    for a in range(4):  # refused_control: surfaces in [-1, 1], the throttle in [0, 1]
        v = a_values[c0 + a]
        low = 0.0 if a == 3 else -1.0
        if not (math.isfinite(v) and low <= v <= 1.0):
            return DECLINED, 0, 0, 0
    for a in range(3):  # decode_actuator_controls
        command[a] = a_values[c0 + a] * k[K_LIMITS + a]
    command[3] = a_values[c0 + 3]
    # model.step, then sensor_truth and the sensors at the new time
    y, inside = advance_packed(x, command, t * 1e-6, k[K_STEP_S], n_sub, params, tables, engine)
    x[:] = y
    t = t + n_sub * step_us
    scalars[0] = t
    if not inside:
        scalars[1] = 1
    tr[:] = compute_sensor_truth(x, command, t * 1e-6, params, tables, engine)
    used = cursor[sc.CUR_DRAW]
    s_next, ok = sc.sample_packed(t, x, tr, ss, sn, gps_t, gps_pv, cursor, z, s_c, s_p)
    s[:] = s_next
    used = cursor[sc.CUR_DRAW] - used
    if not ok:
        return UNPACKABLE, 0, 0, used
    length, messages = encode_frame(t, x, tr, s, command[3], k, outbound, values, out, scalars[2])
    if length < 0:
        return UNPACKABLE, 0, 0, used
    return TAKEN, length, messages, used
