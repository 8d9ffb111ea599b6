"""The sensor suite compiled: one frame of samples from arrays, as the Python models give.

:func:`sitl_plant.sensors.suite.sample_sensors` takes a frame through the sensor models of
this package, one dataclass and one generator call at a time. :func:`sample_packed` is the
same arithmetic (the same IEEE operations in the same order) on arrays, for the compiled
loops that fly many frames without Python in between: the plant process's frame lane
(``sitl_plant/runtime/frame_lane.py``) and the in-process EKF loop
(``gcs_tools/ekf_loop.py``). The noise: the standard-normal draws each frame takes are
fixed by the sensor schedule alone, so they are drawn beforehand from the run's generator
in one call (:func:`draw_count` counts them); numpy's ``Generator.standard_normal`` draws
each value afresh from the bit stream, so one call of ``n + m`` values gives the values of
a call of ``n`` then one of ``m``.

:func:`pack_sensors` and :func:`unpack_sensors` carry the suite's state between its
dataclass and these arrays; :func:`raw_samples` and :func:`samples_of` a frame's samples.
``tests/sitl_plant/test_frame_lane.py`` and ``tests/gcs_tools/test_ekf_loop.py`` hold
the two paths equal bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.messages import (
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    VaneSample,
)
from sitl_plant.sensors.air_data import BARO_DRAWS, PITOT_DRAWS, VANE_DRAWS, vane_lag_gain
from sitl_plant.sensors.gps import GPS_DRAWS
from sitl_plant.sensors.imu import IMU_DRAWS
from sitl_plant.sensors.magnetometer import MAG_DRAWS
from sitl_plant.sensors.suite import SensorParams, SensorSuiteState

# Layout of a frame's raw plant samples (vector ``s``).
S_ACC, S_GYRO, S_MAG, S_BARO_P, S_BARO_T, S_PITOT = 0, 3, 6, 9, 10, 11
S_VANES, S_GPS_P, S_GPS_V, S_GPS_T = 12, 14, 17, 20
S_HAS_MAG, S_HAS_BARO, S_HAS_PITOT, S_HAS_VANES, S_HAS_GPS = 21, 22, 23, 24, 25
N_S = 26

# Sensor constants (vector ``sc``).
SC_GYRO_SIGMA, SC_ACCEL_SIGMA, SC_GYRO_WALK, SC_ACCEL_WALK = 0, 1, 2, 3
SC_GYRO_RES, SC_ACCEL_RES, SC_LEVER = 4, 5, 6
SC_EARTH, SC_MAG_SIGMA, SC_BARO_P_SIGMA, SC_BARO_T_SIGMA = 9, 12, 13, 14
SC_PITOT_SIGMA, SC_VANE_SIGMA, SC_VANE_GAIN, SC_GPS_SIGMA = 15, 16, 17, 18
N_SC = 24
# Sensor periods (integer vector ``sp``).
SP_FRAME, SP_MAG, SP_BARO, SP_PITOT, SP_VANES, SP_GPS, SP_LATENCY = 0, 1, 2, 3, 4, 5, 6
# Sensor state (vector ``ss``) and its schedule (integer vector ``sn``: next due, us).
SS_GYRO_BIAS, SS_ACCEL_BIAS, SS_MAG_BIAS, SS_BARO_BIAS, SS_PITOT_BIAS = 0, 3, 6, 9, 10
SS_VANE_BIAS, SS_VANE_LAG = 11, 13
N_SS = 15
#: GPS fixes in flight the compiled buffer holds.
GPS_CAPACITY = 16

# The draws cursor (integer vector ``cursor``): next draw of ``z``, GPS ring head, count.
CUR_DRAW, CUR_GPS_HEAD, CUR_GPS_COUNT = 0, 1, 2
N_CURSOR = 3

_IMU_DRAWS, _MAG_DRAWS, _BARO_DRAWS = IMU_DRAWS, MAG_DRAWS, BARO_DRAWS
_PITOT_DRAWS, _VANE_DRAWS, _GPS_DRAWS = PITOT_DRAWS, VANE_DRAWS, GPS_DRAWS
_OMEGA_DOT, _V_NED = po.TRUTH_OMEGA_DOT.start, po.TRUTH_V_NED.start


@numba.njit(cache=True, error_model="numpy")
def draw_count(time_us: int, sn: np.ndarray, sp: np.ndarray, frames: int) -> int:
    """Standard-normal draws of ``frames`` sensor frames from ``time_us`` on.

    Parameters
    ----------
    time_us : int
        The first frame's time, us.
    sn, sp : numpy.ndarray
        The schedule (next due, us) and the periods ``SP_*``.
    frames : int
        How many frames.

    Returns
    -------
    int
        The draws they take.
    """
    due = sn.copy()
    total = 0
    t = time_us
    for _ in range(frames):
        total += _IMU_DRAWS
        for i, n in ((0, _MAG_DRAWS), (1, _BARO_DRAWS), (2, _PITOT_DRAWS), (3, _VANE_DRAWS)):
            if t >= due[i]:
                total += n
                due[i] += sp[SP_MAG + i]
        if t >= due[4]:
            total += _GPS_DRAWS
            due[4] += sp[SP_GPS]
        t += sp[SP_FRAME]
    return total


@numba.njit(cache=True, error_model="numpy")
def _quantise(v: float, resolution: float) -> float:
    if resolution <= 0.0:
        return v
    return float(resolution * np.rint(v / resolution))


@numba.njit(cache=True, error_model="numpy")
def sample_packed(  # noqa: PLR0913 - the suite's state, constants and this frame's truth
    t: int,
    x: np.ndarray,
    tr: np.ndarray,
    ss: np.ndarray,
    sn: np.ndarray,
    gps_t: np.ndarray,
    gps_pv: np.ndarray,
    cursor: np.ndarray,
    z: np.ndarray,
    sc: np.ndarray,
    sp: np.ndarray,
) -> tuple[np.ndarray, bool]:
    """:func:`sitl_plant.sensors.suite.sample_sensors` at ``t`` on state ``x``, truth ``tr``.

    Parameters
    ----------
    t : int
        The frame time, us.
    x : numpy.ndarray
        The aircraft's packed state at ``t``.
    tr : numpy.ndarray
        Its sensor truth (``dynamics.outputs.compute_sensor_truth``).
    ss, sn : numpy.ndarray
        The suite's state ``SS_*`` and schedule (next due, us), updated in place.
    gps_t, gps_pv : numpy.ndarray
        The fixes in flight (a ring of :data:`GPS_CAPACITY`), updated in place.
    cursor : numpy.ndarray
        (3,) int64: the next draw of ``z``, the ring's head and count (``CUR_*``).
    z : numpy.ndarray
        Standard-normal draws, taken in the order the Python models take them.
    sc, sp : numpy.ndarray
        The suite's constants ``SC_*`` and periods ``SP_*``.

    Returns
    -------
    tuple
        The raw samples (layout ``S_*``) and False if the GPS ring overflowed.
    """
    s = np.full(N_S, np.nan)
    i = cursor[CUR_DRAW]
    mag_due, baro_due = t >= sn[0], t >= sn[1]
    pitot_due, vanes_due, gps_due = t >= sn[2], t >= sn[3], t >= sn[4]
    # IMU (sample_imu, specific_force_at_imu_b_m_s2)
    p, q, r = x[sl.P], x[sl.Q], x[sl.R]
    pd, qd, rd = tr[_OMEGA_DOT], tr[_OMEGA_DOT + 1], tr[_OMEGA_DOT + 2]
    lx, ly, lz = sc[SC_LEVER], sc[SC_LEVER + 1], sc[SC_LEVER + 2]
    wr_x, wr_y, wr_z = q * lz - r * ly, r * lx - p * lz, p * ly - q * lx
    sf = (
        tr[po.OUT_FX] + (qd * lz - rd * ly + q * wr_z - r * wr_y),
        tr[po.OUT_FX + 1] + (rd * lx - pd * lz + r * wr_x - p * wr_z),
        tr[po.OUT_FX + 2] + (pd * ly - qd * lx + p * wr_y - q * wr_x),
    )
    omega = (p, q, r)
    for a in range(3):
        gyro = omega[a] + ss[SS_GYRO_BIAS + a] + sc[SC_GYRO_SIGMA] * z[i + a]
        accel = sf[a] + ss[SS_ACCEL_BIAS + a] + sc[SC_ACCEL_SIGMA] * z[i + 3 + a]
        s[S_ACC + a] = _quantise(accel, sc[SC_ACCEL_RES])
        s[S_GYRO + a] = _quantise(gyro, sc[SC_GYRO_RES])
        ss[SS_GYRO_BIAS + a] = ss[SS_GYRO_BIAS + a] + sc[SC_GYRO_WALK] * z[i + 6 + a]
        ss[SS_ACCEL_BIAS + a] = ss[SS_ACCEL_BIAS + a] + sc[SC_ACCEL_WALK] * z[i + 9 + a]
    i += _IMU_DRAWS
    if mag_due:  # rotate_ned_to_body, sample_magnetometer
        w, qx, qy, qz = x[sl.QW], x[sl.QW + 1], x[sl.QW + 2], x[sl.QW + 3]
        n, e, d = sc[SC_EARTH], sc[SC_EARTH + 1], sc[SC_EARTH + 2]
        field = (
            (w * w + qx * qx - qy * qy - qz * qz) * n
            + 2.0 * (qx * qy + w * qz) * e
            + 2.0 * (qx * qz - w * qy) * d,
            2.0 * (qx * qy - w * qz) * n
            + (w * w - qx * qx + qy * qy - qz * qz) * e
            + 2.0 * (qy * qz + w * qx) * d,
            2.0 * (qx * qz + w * qy) * n
            + 2.0 * (qy * qz - w * qx) * e
            + (w * w - qx * qx - qy * qy + qz * qz) * d,
        )
        for a in range(3):
            s[S_MAG + a] = field[a] + ss[SS_MAG_BIAS + a] + sc[SC_MAG_SIGMA] * z[i + a]
        s[S_HAS_MAG] = 1.0
        i += _MAG_DRAWS
    if baro_due:
        s[S_BARO_P] = tr[po.OUT_P_STATIC] + ss[SS_BARO_BIAS] + sc[SC_BARO_P_SIGMA] * z[i]
        s[S_BARO_T] = tr[po.TRUTH_TEMPERATURE] + sc[SC_BARO_T_SIGMA] * z[i + 1]
        s[S_HAS_BARO] = 1.0
        i += _BARO_DRAWS
    if pitot_due:  # impact_pressure_pa
        ps, m2 = tr[po.OUT_P_STATIC], tr[po.OUT_MACH] * tr[po.OUT_MACH]
        if m2 <= 1.0:
            q_c = ps * ((1.0 + 0.2 * m2) ** 3.5 - 1.0)
        else:
            q_c = ps * ((1.2 * m2) ** 3.5 * (6.0 / (7.0 * m2 - 1.0)) ** 2.5 - 1.0)
        s[S_PITOT] = q_c + ss[SS_PITOT_BIAS] + sc[SC_PITOT_SIGMA] * z[i]
        s[S_HAS_PITOT] = 1.0
        i += _PITOT_DRAWS
    if vanes_due:
        for a in range(2):
            s[S_VANES + a] = (
                ss[SS_VANE_LAG + a] + ss[SS_VANE_BIAS + a] + sc[SC_VANE_SIGMA] * z[i + a]
            )
        s[S_HAS_VANES] = 1.0
        i += _VANE_DRAWS
    head, count = cursor[CUR_GPS_HEAD], cursor[CUR_GPS_COUNT]
    if gps_due:  # take_gps_fix
        if count >= GPS_CAPACITY:
            return s, False
        slot = (head + count) % GPS_CAPACITY
        gps_t[slot] = t
        for a in range(3):
            gps_pv[slot, a] = x[sl.NORTH + a] + z[i + a] * sc[SC_GPS_SIGMA + a]
            gps_pv[slot, 3 + a] = tr[_V_NED + a] + z[i + 3 + a] * sc[SC_GPS_SIGMA + 3 + a]
        count += 1
        i += _GPS_DRAWS
    if count > 0 and t >= gps_t[head] + sp[SP_LATENCY]:  # deliver_gps_fix
        s[S_GPS_P : S_GPS_P + 6] = gps_pv[head]
        s[S_GPS_T] = gps_t[head]
        s[S_HAS_GPS] = 1.0
        head = (head + 1) % GPS_CAPACITY
        count -= 1
    cursor[CUR_GPS_HEAD], cursor[CUR_GPS_COUNT], cursor[CUR_DRAW] = head, count, i
    gain = sc[SC_VANE_GAIN]
    ss[SS_VANE_LAG] = ss[SS_VANE_LAG] + gain * (tr[po.OUT_ALPHA] - ss[SS_VANE_LAG])
    ss[SS_VANE_LAG + 1] = ss[SS_VANE_LAG + 1] + gain * (tr[po.OUT_BETA] - ss[SS_VANE_LAG + 1])
    sn[0] += sp[SP_MAG] * mag_due
    sn[1] += sp[SP_BARO] * baro_due
    sn[2] += sp[SP_PITOT] * pitot_due
    sn[3] += sp[SP_VANES] * vanes_due
    sn[4] += sp[SP_GPS] * gps_due
    return s, True


@dataclass(frozen=True, slots=True)
class PackedSensors:
    """The suite's state as :func:`sample_packed` reads and writes it."""

    ss: np.ndarray  #: (N_SS,) biases and vane lags, ``SS_*``
    sn: np.ndarray  #: (5,) int64 next due mag, baro, pitot, vanes, GPS, us
    gps_t: np.ndarray  #: (GPS_CAPACITY,) int64 fix times of the ring
    gps_pv: np.ndarray  #: (GPS_CAPACITY, 6) fix positions and velocities of the ring
    cursor: np.ndarray  #: (N_CURSOR,) int64 next draw, ring head, ring count


def sensor_constants(params: SensorParams) -> tuple[np.ndarray, np.ndarray]:
    """The suite's constants ``sc`` (``SC_*``) and periods ``sp`` (``SP_*``, int64).

    Parameters
    ----------
    params : SensorParams
        The suite.

    Returns
    -------
    tuple of numpy.ndarray
        ``(sc, sp)``.
    """
    ip, mp, bp = params.imu, params.mag, params.baro
    pp, vp, gp = params.pitot, params.vanes, params.gps
    sc = np.zeros(N_SC)
    sc[SC_GYRO_SIGMA], sc[SC_ACCEL_SIGMA] = ip.gyro_sigma_rad_s, ip.accel_sigma_m_s2
    sc[SC_GYRO_WALK] = ip.gyro_bias_walk_rad_s_sqrt_s * math.sqrt(ip.period_s)
    sc[SC_ACCEL_WALK] = ip.accel_bias_walk_m_s2_sqrt_s * math.sqrt(ip.period_s)
    sc[SC_GYRO_RES], sc[SC_ACCEL_RES] = ip.gyro_resolution_rad_s, ip.accel_resolution_m_s2
    sc[SC_LEVER : SC_LEVER + 3] = ip.lever_arm_b_m
    sc[SC_EARTH : SC_EARTH + 3] = mp.earth_field_ned_gauss
    sc[SC_MAG_SIGMA] = mp.noise_sigma_gauss
    sc[SC_BARO_P_SIGMA] = bp.pressure_noise_sigma_pa
    sc[SC_BARO_T_SIGMA] = bp.temperature_noise_sigma_k
    sc[SC_PITOT_SIGMA], sc[SC_VANE_SIGMA] = pp.noise_sigma_pa, vp.noise_sigma_rad
    sc[SC_VANE_GAIN] = vane_lag_gain(ip.period_s, vp.time_constant_s)
    h_p, v_p = gp.position_horizontal_sigma_m, gp.position_vertical_sigma_m
    h_v, v_v = gp.velocity_horizontal_sigma_m_s, gp.velocity_vertical_sigma_m_s
    sc[SC_GPS_SIGMA : SC_GPS_SIGMA + 6] = (h_p, h_p, v_p, h_v, h_v, v_v)
    sp = np.array(
        (
            ip.period_us,
            mp.period_us,
            bp.period_us,
            pp.period_us,
            vp.period_us,
            gp.period_us,
            gp.latency_us,
        ),
        dtype=np.int64,
    )
    return sc, sp


def pack_sensors(state: SensorSuiteState) -> PackedSensors:
    """The suite's state as arrays (the draws cursor at 0).

    Parameters
    ----------
    state : SensorSuiteState
        The suite's state; at most :data:`GPS_CAPACITY` fixes in flight.

    Returns
    -------
    PackedSensors
        Fresh arrays.

    Raises
    ------
    ValueError
        If more fixes are in flight than the ring holds.
    """
    if len(state.gps_pending) > GPS_CAPACITY:
        raise ValueError(
            f"{len(state.gps_pending)} GPS fixes in flight; the ring holds {GPS_CAPACITY}"
        )
    ss = np.empty(N_SS)
    ss[SS_GYRO_BIAS : SS_GYRO_BIAS + 3] = state.gyro_bias_b_rad_s
    ss[SS_ACCEL_BIAS : SS_ACCEL_BIAS + 3] = state.accel_bias_b_m_s2
    ss[SS_MAG_BIAS : SS_MAG_BIAS + 3] = state.mag_bias_b_gauss
    ss[SS_BARO_BIAS], ss[SS_PITOT_BIAS] = state.baro_bias_pa, state.pitot_bias_pa
    ss[SS_VANE_BIAS : SS_VANE_BIAS + 2] = (state.vane_bias_alpha_rad, state.vane_bias_beta_rad)
    ss[SS_VANE_LAG : SS_VANE_LAG + 2] = (state.vane_lag_alpha_rad, state.vane_lag_beta_rad)
    sn = np.array(
        (
            state.next_mag_us,
            state.next_baro_us,
            state.next_pitot_us,
            state.next_vanes_us,
            state.next_gps_us,
        ),
        dtype=np.int64,
    )
    gps_t = np.zeros(GPS_CAPACITY, dtype=np.int64)
    gps_pv = np.zeros((GPS_CAPACITY, 6))
    for i, fix in enumerate(state.gps_pending):
        gps_t[i] = fix.time_us
        gps_pv[i, 0:3], gps_pv[i, 3:6] = fix.position_ned_m, fix.velocity_ned_m_s
    cursor = np.zeros(N_CURSOR, dtype=np.int64)
    cursor[CUR_GPS_COUNT] = len(state.gps_pending)
    return PackedSensors(ss, sn, gps_t, gps_pv, cursor)


def unpack_sensors(packed: PackedSensors) -> SensorSuiteState:
    """The suite's state from its arrays (:func:`pack_sensors` reversed).

    Parameters
    ----------
    packed : PackedSensors
        The arrays.

    Returns
    -------
    SensorSuiteState
        The same numbers.
    """
    ss, sn, cur = packed.ss, packed.sn, packed.cursor
    head, count = int(cur[CUR_GPS_HEAD]), int(cur[CUR_GPS_COUNT])
    pending = []
    for j in range(count):
        slot = (head + j) % GPS_CAPACITY
        pv = packed.gps_pv[slot]
        pending.append(GpsSample(int(packed.gps_t[slot]), pv[0:3].copy(), pv[3:6].copy()))
    return SensorSuiteState(
        ss[SS_GYRO_BIAS : SS_GYRO_BIAS + 3].copy(),
        ss[SS_ACCEL_BIAS : SS_ACCEL_BIAS + 3].copy(),
        ss[SS_MAG_BIAS : SS_MAG_BIAS + 3].copy(),
        float(ss[SS_BARO_BIAS]),
        float(ss[SS_PITOT_BIAS]),
        float(ss[SS_VANE_BIAS]),
        float(ss[SS_VANE_BIAS + 1]),
        float(ss[SS_VANE_LAG]),
        float(ss[SS_VANE_LAG + 1]),
        tuple(pending),
        int(sn[0]),
        int(sn[1]),
        int(sn[2]),
        int(sn[3]),
        int(sn[4]),
    )


def raw_samples(samples: SensorFrame) -> np.ndarray:
    """A :class:`SensorFrame` as the raw-sample vector ``S_*``.

    Parameters
    ----------
    samples : SensorFrame
        One frame's samples.

    Returns
    -------
    numpy.ndarray
        (N_S,) NaN where a sensor did not sample.
    """
    s = np.full(N_S, np.nan)
    s[S_ACC : S_ACC + 3] = samples.imu.specific_force_b_m_s2
    s[S_GYRO : S_GYRO + 3] = samples.imu.omega_b_rad_s
    if samples.mag is not None:
        s[S_MAG : S_MAG + 3], s[S_HAS_MAG] = samples.mag.field_b_gauss, 1.0
    if samples.baro is not None:
        s[S_BARO_P], s[S_BARO_T] = samples.baro.static_pressure_pa, samples.baro.temperature_k
        s[S_HAS_BARO] = 1.0
    if samples.pitot is not None:
        s[S_PITOT], s[S_HAS_PITOT] = samples.pitot.differential_pressure_pa, 1.0
    if samples.vanes is not None:
        s[S_VANES], s[S_VANES + 1] = samples.vanes.alpha_rad, samples.vanes.beta_rad
        s[S_HAS_VANES] = 1.0
    if samples.gps is not None:
        s[S_GPS_P : S_GPS_P + 3] = samples.gps.position_ned_m
        s[S_GPS_V : S_GPS_V + 3] = samples.gps.velocity_ned_m_s
        s[S_GPS_T], s[S_HAS_GPS] = samples.gps.time_us, 1.0
    return s


def samples_of(time_us: int, s: np.ndarray) -> SensorFrame:
    """The :class:`SensorFrame` of a raw-sample vector (:func:`raw_samples` reversed).

    Parameters
    ----------
    time_us : int
        The frame's time, us (every sample but a GPS fix is stamped with it).
    s : numpy.ndarray
        (N_S,) raw samples.

    Returns
    -------
    SensorFrame
        The same numbers.
    """
    t = int(time_us)
    imu = ImuSample(t, s[S_ACC : S_ACC + 3].copy(), s[S_GYRO : S_GYRO + 3].copy())
    mag = MagSample(t, s[S_MAG : S_MAG + 3].copy()) if s[S_HAS_MAG] > 0.0 else None
    baro = BaroSample(t, float(s[S_BARO_P]), float(s[S_BARO_T])) if s[S_HAS_BARO] > 0.0 else None
    pitot = PitotSample(t, float(s[S_PITOT])) if s[S_HAS_PITOT] > 0.0 else None
    vanes = (
        VaneSample(t, float(s[S_VANES]), float(s[S_VANES + 1])) if s[S_HAS_VANES] > 0.0 else None
    )
    gps = None
    if s[S_HAS_GPS] > 0.0:
        gps = GpsSample(
            int(s[S_GPS_T]), s[S_GPS_P : S_GPS_P + 3].copy(), s[S_GPS_V : S_GPS_V + 3].copy()
        )
    return SensorFrame(t, imu, mag, baro, pitot, vanes, gps)
