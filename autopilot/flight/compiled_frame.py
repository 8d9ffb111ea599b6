"""A lockstep frame flown in compiled code: the plant's datagram in, the answer's bytes out.

:func:`fly_datagram` is what the flight-computer process does with a sensor frame, from the
datagram's bytes to the ``HIL_ACTUATOR_CONTROLS`` frame's bytes, with no Python between:
:func:`decode_datagram` checks the frames (:func:`simlink.frame_codec.scan_datagram`), their
sender and every field's bound, and builds the EKF's measurement vector as
``codec.complete_frame`` then ``estimation.packing.pack_frame`` do; the filter's
``frame_kernel``, the controller's kernels and the onboard actuator model then run as
:func:`autopilot.flight.step.flight_step` runs them; the command is normalised and packed
as ``codec.encode_surface_command`` and the endpoint do; the plant link's log records of
the answer and of the datagram's frames, and the step's onboard record
(``gcs_protocol.flight_record``), are laid out as ``TlogWriter`` writes them.

It flies only what the Python path would fly to the same numbers and decides nothing the
Python path decides otherwise: a datagram that is anything but the plant's frame (each of
its messages at most once, ``HIL_SENSOR`` last, from the pinned plant), a field out of
bounds, a sample implausibly timed, a frame that is not the next one, or a target due at
this frame, is declined (:data:`DECLINED`) before anything is written, and the
caller hands it to the Python path, which counts and decides as always. The shell
(``autopilot/runtime/frame_lane.py``) chooses when it may be asked at all (armed, engaged,
normal mode, no parameter change pending) and rebuilds the Python state from what it
returns, so every reader of that state sees what the Python path would have left.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control import layout as ct
from autopilot.control.actuator_model import actuator_kernel
from autopilot.estimation import layout as el
from autopilot.estimation.ekf import frame_kernel
from simlink import frame_codec as fc
from simlink.borrowed import borrowed

FLOWN, DECLINED = 0, 1  #: codes of :func:`fly_datagram`

#: the messages a plant frame may carry, in the rows of the lane's id table
INBOUND = ("HIL_SENSOR", "AOA_SSA", "HIL_GPS", "HIL_STATE_QUATERNION", "ACTUATOR_OUTPUT_STATUS")
R_SENSOR, R_AOA, R_GPS, R_TRUTH, R_ACT = range(5)
ANSWER = "HIL_ACTUATOR_CONTROLS"

#: the fields each message's index vector names, in order (``MessageLayout.index``)
SENSOR_FIELDS = (
    "time_usec",
    "xacc",
    "yacc",
    "zacc",
    "xgyro",
    "ygyro",
    "zgyro",
    "xmag",
    "ymag",
    "zmag",
    "abs_pressure",
    "diff_pressure",
    "temperature",
    "fields_updated",
)
HS_TIME, HS_ACC, HS_GYRO, HS_MAG, HS_ABS, HS_DIFF, HS_TEMP, HS_BITS = 0, 1, 4, 7, 10, 11, 12, 13
AOA_FIELDS = ("time_usec", "AOA", "SSA")
GPS_FIELDS = ("time_usec", "lat", "lon", "alt", "vn", "ve", "vd", "fix_type")
GP_TIME, GP_LAT, GP_LON, GP_ALT, GP_VEL, GP_FIX = 0, 1, 2, 3, 4, 7
ACT_FIELDS = ("time_usec", "active", "actuator")
ANSWER_FIELDS = ("time_usec", "flags", "controls", "mode")

#: the bounds' rows (``field_bounds.FIELD_BOUNDS`` keys), in order
BOUND_FIELDS = (
    *(f"HIL_SENSOR.{n}" for n in ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro")),
    *(f"HIL_SENSOR.{n}" for n in ("xmag", "ymag", "zmag")),
    "HIL_SENSOR.temperature",
    "HIL_SENSOR.abs_pressure",
    "HIL_SENSOR.diff_pressure",
    "AOA_SSA.AOA",
    "AOA_SSA.SSA",
    *(f"HIL_GPS.{n}" for n in ("lat", "lon", "alt", "vn", "ve", "vd")),
    *(f"ACTUATOR_OUTPUT_STATUS.{n}" for n in ("elevator", "aileron", "rudder", "throttle")),
)
B_ACC, B_GYRO, B_MAG, B_TEMP, B_ABS, B_DIFF, B_AOA, B_SSA = 0, 3, 6, 9, 10, 11, 12, 13
B_LAT, B_LON, B_ALT, B_VEL, B_SURF, B_THROTTLE = 14, 15, 16, 17, 20, 23

# Constants (vector ``k``).
K_LIMITS, K_PA_PER_HPA, K_CELSIUS_ZERO, K_MAX_AGE_US, K_MAX_STEP_US = 0, 3, 4, 5, 6
K_HOME_LAT, K_HOME_LON, K_HOME_M, K_HOME_N, K_HOME_COS, K_F32_MAX = 7, 8, 9, 10, 11, 12
K_MODE, K_PLANT_SYS, K_PLANT_COMP, K_OWN_SYS, K_OWN_COMP = 13, 14, 15, 16, 17
K_MAG_BITS, K_ABS_BIT, K_DIFF_BIT, K_TEMP_BIT, K_FIX_3D, K_THROTTLE_CH = 18, 19, 20, 21, 22, 23
K_CONTROLLER_ID, K_FLIGHT_MODE = 24, 25  #: the record's F16_CONTROLLER and F16_FLIGHT_MODE
N_K = 26

#: the onboard record of a step (``gcs_protocol.flight_record``), in order
RECORD = ("ATTITUDE", "AOA_SSA", "F16_CONTROLLER_STATUS")
ATTITUDE_FIELDS = ("time_boot_ms", "roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed")
STATUS_FIELDS = (
    "time_usec",
    "target",
    "y_c",
    "e1",
    "s",
    "m1_hat",
    "m2_hat",
    "u1",
    "u2",
    "surface_cmd",
    "rejected_samples",
    "controller",
    "mode",
)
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
_REJECTED = (
    int(el.FusionStatus.REJECTED_GATE),
    int(el.FusionStatus.REJECTED_NONFINITE),
    int(el.FusionStatus.REJECTED_STALE),
)

_CMD0, _CMD1, _VALID = ct.OUT_CMD.start, ct.OUT_CMD.stop, ct.OUT_VALID.start
_MZ_GYRO, _MZ_ACCEL, _MZ_MAG = el.MZ_GYRO.start, el.MZ_ACCEL.start, el.MZ_MAG.start
_MZ_VANES, _MZ_GPS_P, _MZ_GPS_V = el.MZ_VANES.start, el.MZ_GPS_P.start, el.MZ_GPS_V.start
_EST_RATES = el.EST_RATES.start
_SRC_VANES, _SRC_GPS, _SRC_MAG = int(el.Source.VANES), int(el.Source.GPS), int(el.Source.MAG)
_SRC_BARO, _SRC_PITOT = int(el.Source.BARO), int(el.Source.PITOT)
_STAMP_LEN = 8  #: a tlog record's big-endian time stamp


@numba.njit(cache=True, error_model="numpy")
def controller_step(
    kind: int,
    ctrl: np.ndarray,
    inp: np.ndarray,
    init: bool,
    law: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float],
) -> tuple[np.ndarray, np.ndarray]:
    """The controller's (re-)engagement if ``init``, then its step (as ``flight_step``).

    Parameters
    ----------
    kind : int
        0 for the TSMC, 1 for the baseline.
    ctrl : numpy.ndarray
        The controller's state before the step (ignored when ``init``).
    inp : numpy.ndarray
        (N_INPUT,) the step's input, record ``ControlInput``.
    init : bool
        True to (re-)engage from ``inp`` first, bumplessly.
    law : tuple
        (gains, onboard model, Morelli coefficients, actuator params, dt_s).

    Returns
    -------
    tuple of numpy.ndarray
        The new controller state and the (N_OUTPUT,) output.
    """
    gains, model, morelli, _, dt_s = law
    if kind == 0:
        if init:
            ctrl = attitude_controller.initial_state_kernel(inp, gains, model, morelli)
        return attitude_controller.tsmc_step_kernel(ctrl, inp, dt_s, gains, model, morelli)
    if init:
        ctrl = baseline_backstepping.initial_state_kernel(inp, gains, model, morelli)
    return baseline_backstepping.baseline_step_kernel(ctrl, inp, dt_s, gains, model, morelli)


@numba.njit(cache=True, error_model="numpy")
def controller_input(
    est: np.ndarray, throttle: float, target: np.ndarray, surfaces: np.ndarray
) -> np.ndarray:
    """``flight.step.controller_input`` of the EKF's estimate vector (layout ``EST_*``).

    Parameters
    ----------
    est : numpy.ndarray
        (N_EST,) the estimate: angles, rates, airspeed, altitude, qbar.
    throttle : float
        The throttle held, 0..1.
    target : numpy.ndarray
        (3,) alpha, beta, phi targets, rad.
    surfaces : numpy.ndarray
        (3,) the onboard actuator model's deflections, rad.

    Returns
    -------
    numpy.ndarray
        (N_INPUT,) record ``ControlInput``.
    """
    inp = np.empty(ct.N_INPUT)
    inp[0:5] = est[0:5]
    inp[5:8] = est[_EST_RATES : _EST_RATES + 3]
    inp[8] = est[el.EST_AIRSPEED]
    inp[9] = est[el.EST_QBAR]
    inp[10] = throttle
    inp[11:14] = target
    inp[14:17] = surfaces
    return inp


@numba.njit(cache=True, error_model="numpy")
def _in(v: float, bounds: np.ndarray, row: int) -> bool:
    """``field_bounds.checked``: finite and inside the row's closed range (NaN is not)."""
    return bool(bounds[row, 0] <= v <= bounds[row, 1])


@numba.njit(cache=True, error_model="numpy")
def _sample_time_ok(sample_us: float, frame_us: float, k: np.ndarray) -> bool:
    """``field_bounds.checked_sample_time``."""
    return bool(frame_us - k[K_MAX_AGE_US] <= sample_us <= frame_us)


@numba.njit(cache=True, error_model="numpy")
def decode_datagram(  # noqa: PLR0911, PLR0912, PLR0913, PLR0915 - one check per field
    data: np.ndarray,
    n: int,
    wire: tuple[Any, ...],
    k: np.ndarray,
    answered_us: int,
    frames: np.ndarray,
    values: tuple[np.ndarray, ...],
) -> tuple[bool, int, Any, np.ndarray, np.ndarray, np.ndarray]:
    """The plant frame of a datagram as the flight computer decodes it, or not at all.

    Parameters
    ----------
    data : numpy.ndarray
        The datagram's bytes (uint8); ``n`` of them.
    n : int
        Its length.
    wire : tuple
        (id table of :data:`INBOUND`, their slot tables (5), field index vectors of
        sensor, vanes, GPS and actuators, bounds (rows :data:`BOUND_FIELDS`)).
    k : numpy.ndarray
        Constants ``K_*``.
    answered_us : int
        The frame flown and accepted last, us.
    frames : numpy.ndarray
        (m, N_F) scratch for the frames' records (filled).
    values : tuple
        Five scratch vectors for the messages' values (filled).

    Returns
    -------
    tuple
        (decoded, frame count, frame time us, meas (N_MEAS,), present (N_SOURCES,),
        reported (4,): elevator, aileron, rudder rad and throttle, NaN when the datagram
        had no ``ACTUATOR_OUTPUT_STATUS``). ``decoded`` is False for anything
        ``FrameAssembler`` would refuse or not fly as the next frame.
    """
    ids, slots, ix_s, ix_a, ix_g, ix_act, bounds = (
        wire[0],
        wire[1],
        wire[2],
        wire[3],
        wire[4],
        wire[5],
        wire[6],
    )
    meas = np.full(el.N_MEAS, np.nan)
    present = np.zeros(el.N_SOURCES)
    reported = np.full(4, np.nan)
    count = fc.scan_datagram(data, n, ids, frames)
    if count < 1:
        return False, 0, 0, meas, present, reported
    seen = np.zeros(5, dtype=np.int64)
    for f in range(count):
        row = 0
        while ids[row, 0] != frames[f, fc.F_ID]:
            row += 1
        if frames[f, fc.F_SYS] != k[K_PLANT_SYS] or frames[f, fc.F_COMP] != k[K_PLANT_COMP]:
            return False, count, 0, meas, present, reported
        if seen[row] or (row == R_SENSOR) != (f == count - 1):
            return False, count, 0, meas, present, reported
        seen[row] = 1
        start = frames[f, fc.F_START] + fc.HEADER_LEN
        if not fc.unpack_payload(data, start, frames[f, fc.F_LEN], slots[row], values[row]):
            return False, count, 0, meas, present, reported
    hs = values[R_SENSOR]
    t_f = hs[ix_s[HS_TIME]]
    t = np.int64(t_f)
    # frame_action: FLY, and the frame newest accepted is the one answered
    if t <= answered_us or t - answered_us > k[K_MAX_STEP_US]:
        return False, count, t, meas, present, reported
    if seen[R_ACT]:  # FrameAssembler._take: decode_actuator_positions
        act = values[R_ACT]
        a0 = ix_act[2]
        throttle = math.nan
        if np.int64(act[ix_act[1]]) & (1 << np.int64(k[K_THROTTLE_CH])):
            throttle = act[a0 + np.int64(k[K_THROTTLE_CH])]
            if not _in(throttle, bounds, B_THROTTLE):
                return False, count, t, meas, present, reported
        for a in range(3):
            if not _in(act[a0 + a], bounds, B_SURF + a):
                return False, count, t, meas, present, reported
        for a in range(3):
            reported[a] = act[a0 + a] * k[K_LIMITS + a]
        reported[3] = throttle
    # decode_hil_sensor
    bits = np.int64(hs[ix_s[HS_BITS]])
    for a in range(3):
        acc, gyro = hs[ix_s[HS_ACC + a]], hs[ix_s[HS_GYRO + a]]
        if not (_in(acc, bounds, B_ACC + a) and _in(gyro, bounds, B_GYRO + a)):
            return False, count, t, meas, present, reported
        meas[_MZ_GYRO + a] = gyro
        meas[_MZ_ACCEL + a] = acc
    mag_bits = np.int64(k[K_MAG_BITS])
    if bits & mag_bits == mag_bits:
        for a in range(3):
            v = hs[ix_s[HS_MAG + a]]
            if not _in(v, bounds, B_MAG + a):
                return False, count, t, meas, present, reported
            meas[_MZ_MAG + a] = v
        present[_SRC_MAG] = 1.0
    if bits & np.int64(k[K_ABS_BIT]):
        temperature_k = math.nan
        if bits & np.int64(k[K_TEMP_BIT]):
            v = hs[ix_s[HS_TEMP]]
            if not _in(v, bounds, B_TEMP):
                return False, count, t, meas, present, reported
            temperature_k = v + k[K_CELSIUS_ZERO]
        p = hs[ix_s[HS_ABS]]
        if not _in(p, bounds, B_ABS):
            return False, count, t, meas, present, reported
        meas[el.MZ_BARO_P] = p * k[K_PA_PER_HPA]
        meas[el.MZ_BARO_T] = temperature_k
        present[_SRC_BARO] = 1.0
    if bits & np.int64(k[K_DIFF_BIT]):
        v = hs[ix_s[HS_DIFF]]
        if not _in(v, bounds, B_DIFF):
            return False, count, t, meas, present, reported
        meas[el.MZ_PITOT] = v * k[K_PA_PER_HPA]
        present[_SRC_PITOT] = 1.0
    if seen[R_AOA]:  # decode_aoa_ssa, then complete_frame's time check
        aoa = values[R_AOA]
        alpha_deg, beta_deg = aoa[ix_a[1]], aoa[ix_a[2]]
        if not (_in(alpha_deg, bounds, B_AOA) and _in(beta_deg, bounds, B_SSA)):
            return False, count, t, meas, present, reported
        if not _sample_time_ok(float(np.int64(aoa[ix_a[0]])), float(t), k):
            return False, count, t, meas, present, reported
        meas[_MZ_VANES] = math.radians(alpha_deg)
        meas[_MZ_VANES + 1] = math.radians(beta_deg)
        present[_SRC_VANES] = 1.0
    if seen[R_GPS]:
        gps = values[R_GPS]
        if gps[ix_g[GP_FIX]] >= k[K_FIX_3D]:  # decode_hil_gps (no fix: no sample)
            lat, lon, alt = gps[ix_g[GP_LAT]], gps[ix_g[GP_LON]], gps[ix_g[GP_ALT]]
            if not (
                _in(lat, bounds, B_LAT) and _in(lon, bounds, B_LON) and _in(alt, bounds, B_ALT)
            ):
                return False, count, t, meas, present, reported
            for a in range(3):
                v = gps[ix_g[GP_VEL + a]]
                if not _in(v, bounds, B_VEL + a):
                    return False, count, t, meas, present, reported
                meas[_MZ_GPS_V + a] = v * 0.01
            fix_us = np.int64(gps[ix_g[GP_TIME]])
            if not _sample_time_ok(float(fix_us), float(t), k):
                return False, count, t, meas, present, reported
            lat_deg, lon_deg = lat * 1e-7, lon * 1e-7  # geo_position, lat_lon_to_ned_m
            dlon = (lon_deg - k[K_HOME_LON] + 180.0) % 360.0 - 180.0
            meas[_MZ_GPS_P] = math.radians(lat_deg - k[K_HOME_LAT]) * k[K_HOME_M]
            meas[_MZ_GPS_P + 1] = math.radians(dlon) * k[K_HOME_N] * k[K_HOME_COS]
            meas[_MZ_GPS_P + 2] = -alt * 1e-3
            meas[el.MZ_GPS_AGE] = (t - fix_us) * 1e-6
            present[_SRC_GPS] = 1.0
    return True, count, t, meas, present, reported


@numba.njit(cache=True, error_model="numpy")
def _wire_float(v: float, k: np.ndarray) -> float:
    """``telemetry.wire_float``: a finite value beyond float32's range saturated."""
    if math.isfinite(v) and abs(v) > k[K_F32_MAX]:
        return math.copysign(k[K_F32_MAX], v)
    return v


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


@numba.njit(cache=True, error_model="numpy")
def _flight_record(  # noqa: PLR0913 - a step's estimate, output and the record's layouts
    t: int,
    est: np.ndarray,
    out: np.ndarray,
    target: np.ndarray,
    rejected_total: int,
    k: np.ndarray,
    record: tuple[Any, ...],
    scratch: tuple[np.ndarray, ...],
    buf: np.ndarray,
) -> int:
    """The step's ``flight.tlog`` records (``gcs_protocol.flight_record``) into ``buf``.

    Returns the length written; -1 where ``struct`` would refuse a value.
    """
    slots, ix, head = record[0], record[1], record[2]
    pos = 0
    for m in range(3):
        v, j = scratch[m], ix[m]
        v[:] = 0.0
        if m == 0:  # encode_attitude
            v[j[0]] = float((t // 1000) % 4294967296)
            v[j[1]] = _wire_float(est[el.EST_PHI], k)
            v[j[2]] = _wire_float(est[el.EST_THETA], k)
            psi = est[el.EST_PSI]
            v[j[3]] = ieee_remainder(psi, 2.0 * math.pi) if math.isfinite(psi) else math.nan
            for a in range(3):
                v[j[4 + a]] = _wire_float(est[_EST_RATES + a], k)
        elif m == 1:  # encode_aoa_ssa
            v[j[0]] = float(t)
            v[j[1]] = _wire_float(math.degrees(est[el.EST_ALPHA]), k)
            v[j[2]] = _wire_float(math.degrees(est[el.EST_BETA]), k)
        else:  # status_message
            v[j[0]] = float(t)
            for a in range(3):
                v[j[1] + a] = _wire_float(target[a], k)
            for q in range(8):
                for a in range(3):
                    v[j[2 + q] + a] = _wire_float(out[_STATUS_OUTPUTS[q] + a], k)
            v[j[10]] = float(min(rejected_total, 65535))
            v[j[11]] = k[K_CONTROLLER_ID]
            v[j[12]] = k[K_FLIGHT_MODE]
        pos = _stamp(buf, pos, t)
        pos = fc.pack_message(buf, pos, v, slots[m], head[m, 2], head[m, 0], head[m, 1], 0, 1, 1)
        if pos < 0:
            return -1
    return pos


@numba.njit(cache=True, error_model="numpy")
def _stamp(out: np.ndarray, pos: int, time_us: int) -> int:
    """A tlog record's big-endian time stamp (negative times as 0) at ``out[pos]``."""
    v = max(time_us, 0)
    for b in range(_STAMP_LEN):
        out[pos + _STAMP_LEN - 1 - b] = (v >> (8 * b)) & 0xFF
    return pos + _STAMP_LEN


@numba.njit(cache=True, error_model="numpy")
def _declined(
    count: int,
    t: int,
    reported: np.ndarray,
    state: tuple[Any, ...],
    nan_out: np.ndarray,
    surfaces: np.ndarray,
) -> tuple[Any, ...]:
    """:func:`fly_datagram`'s answer for a declined datagram (the state given back)."""
    return (
        DECLINED, count, t, 0, 0, reported, state[0], state[1], state[2], state[3], state[4],
        state[5], nan_out, nan_out, np.zeros(el.N_SOURCES, dtype=np.int64), nan_out, nan_out,
        False, False, state[7], nan_out, surfaces, surfaces, state[10], 0,
    )  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def fly_datagram(  # noqa: PLR0913, PLR0915 - the frame's bytes, the state and the lane's buffers
    data: np.ndarray,
    n: int,
    state: tuple[Any, ...],
    fixed: tuple[Any, ...],
    buffers: tuple[Any, ...],
) -> tuple[Any, ...]:
    """Fly one plant datagram: decode, filter, control, answer and log, or decline.

    Parameters
    ----------
    data : numpy.ndarray
        The datagram's bytes (uint8); ``n`` of them.
    n : int
        Its length.
    state : tuple
        (EKF nominal, covariance, last IMU, history, air, gps_aligned, time us;
        controller state, onboard surfaces (3), throttle, held steps; target (3),
        answered us, answer sequence number, time the next pending target is due us,
        samples rejected so far). Not written.
    fixed : tuple
        (decode's ``wire``, constants ``k``, EKF params, gyro noise density squared,
        controller kind 0 TSMC / 1 baseline, law (gains, model, Morelli, actuator, dt_s),
        answer slots, answer field index, answer (msg id, crc extra, size), the record's
        (slots, field indexes, (3, 3) ids, crc extras and sizes) of :data:`RECORD`).
    buffers : tuple
        (frame records (m, N_F), five value vectors, answer values, answer bytes, log
        bytes, the record's three value vectors, the record's bytes); written.

    Returns
    -------
    tuple
        (code, frame count, time us, answer length, log length, reported (4,), EKF
        nominal, covariance, last IMU, history, air, aligned, innovations, NIS, status,
        estimate, variance, rejected, healthy, controller state, output (N_OUTPUT,),
        surfaces (3,), command (3,), held steps, the record's length). On
        :data:`DECLINED` only the first three are meaningful and nothing was written that
        the caller keeps.
    """
    nominal, cov, last_imu, history, air, aligned, ekf_us = (
        state[0],
        state[1],
        state[2],
        state[3],
        state[4],
        state[5],
        state[6],
    )
    ctrl, surfaces, throttle, held = state[7], state[8], state[9], state[10]
    target, answered_us, seq, due_us = borrowed(state[11]), state[12], state[13], state[14]
    rejected_before = state[15]
    wire, k, ekf_params, density2, kind, law = (
        fixed[0],
        borrowed(fixed[1]),
        borrowed(fixed[2]),
        fixed[3],
        fixed[4],
        fixed[5],
    )
    a_slots, a_ix, a_head = borrowed(fixed[6]), borrowed(fixed[7]), borrowed(fixed[8])
    record = fixed[9]
    frames, values = borrowed(buffers[0]), buffers[1]
    a_values, a_buf, log = borrowed(buffers[2]), borrowed(buffers[3]), borrowed(buffers[4])
    record_scratch, record_buf = buffers[5], borrowed(buffers[6])
    ok, count, t, meas, present, reported = decode_datagram(
        borrowed(data), n, wire, k, answered_us, frames, values
    )
    out = np.full(ct.N_OUTPUT, np.nan)
    cmd_rad = surfaces.copy()
    if not ok or t >= due_us:  # a target due: target_at's schedule change is Python's
        return _declined(count, t, reported, state, out, cmd_rad)
    # ekf.step
    dt_s = max(t - ekf_us, 0) * 1e-6
    gyro_var = density2 / dt_s if dt_s > 0 else 0.0
    x, P, imu, hist, air_new, aligned_new, innov, nis, status, est, var, rejected, healthy = (
        frame_kernel(
            nominal,
            cov,
            last_imu,
            history,
            air,
            aligned,
            meas,
            present,
            float(t),
            dt_s,
            ekf_params,
            gyro_var,
        )  # fmt: skip
    )
    # flight_step: the controller on the estimate, or the surfaces held
    if not healthy:
        out[_CMD0:_CMD1] = surfaces
        out[_VALID] = 0.0
    else:
        inp = controller_input(est, throttle, target, surfaces)
        ctrl, out = controller_step(kind, ctrl, inp, held > 1, law)
    held_new = 0 if out[_VALID] > 0.5 else held + 1
    cmd_rad[:] = out[_CMD0:_CMD1]
    if not (np.isfinite(cmd_rad).all() and math.isfinite(throttle)):
        cmd_rad[:] = surfaces
    surfaces_new = actuator_kernel(surfaces, cmd_rad, law[4], law[3])
    # encode_surface_command: controls = wire_float(surface / limit), throttle; time_usec
    a_values[:] = 0.0
    a_values[a_ix[0]] = float(t)
    a_values[a_ix[3]] = k[K_MODE]
    for a in range(4):
        v = cmd_rad[a] / k[K_LIMITS + a] if a < 3 else throttle
        if math.isfinite(v) and abs(v) > k[K_F32_MAX]:
            v = math.copysign(k[K_F32_MAX], v)
        a_values[a_ix[2] + a] = v
    a_len = fc.pack_message(
        a_buf, 0, a_values, a_slots, a_head[2], a_head[0], a_head[1], seq,
        int(k[K_OWN_SYS]), int(k[K_OWN_COMP]),
    )  # fmt: skip
    if a_len < 0:
        return _declined(count, t, reported, state, out, cmd_rad)
    # the plant link's log: the answer, then the datagram's frames, each with its time
    pos = _stamp(log, 0, t)
    log[pos : pos + a_len] = a_buf[:a_len]
    pos += a_len
    for f in range(count):
        row = 0
        while wire[0][row, 0] != frames[f, fc.F_ID]:
            row += 1
        pos = _stamp(log, pos, int(values[row][0]))
        start = frames[f, fc.F_START]
        size = fc.HEADER_LEN + frames[f, fc.F_LEN] + fc.CRC_LEN
        log[pos : pos + size] = data[start : start + size]
        pos += size
    rejected_total = rejected_before
    if rejected:
        for src in range(el.N_SOURCES):
            code = status[src]
            if code == _REJECTED[0] or code == _REJECTED[1] or code == _REJECTED[2]:
                rejected_total += 1
    record_len = _flight_record(
        t, est, out, target, rejected_total, k, record, record_scratch, record_buf
    )
    if record_len < 0:
        return _declined(count, t, reported, state, out, cmd_rad)
    return (
        FLOWN, count, t, a_len, pos, reported, x, P, imu, hist, air_new, aligned_new,
        innov, nis, status, est, var, rejected, healthy, ctrl, out, surfaces_new, cmd_rad,
        held_new, record_len,
    )  # fmt: skip
