"""The sensor suite's one frame, compiled: the samples of every sensor due, on arrays.

:func:`sample_packed` is the suite's arithmetic: the IMU every frame (truth + bias +
white noise, quantised, the biases walking; the accelerometers at their lever arm), then
the magnetometer, barometer, pitot, vanes and GPS when due, taking their standard-normal
draws in that order. The plant's period (:func:`sitl_plant.simulation.period.sense`)
calls it over the plant's record; :func:`sitl_plant.sensors.suite.sample_sensors` is its
typed face. The draws each frame takes are fixed by the sensor schedule alone, so they
are drawn beforehand from the run's generator; numpy's ``Generator.standard_normal``
draws each value afresh from the bit stream, so one call of ``n + m`` values gives the
values of a call of ``n`` then one of ``m``. Its readable reference is this source run
with ``NUMBA_DISABLE_JIT=1``.

References
----------
Titterton & Weston, *Strapdown Inertial Navigation Technology*, 2nd ed., sec. 4.2.4
(sensor error models) and eq. 3.61 (specific force at an offset point).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.sensors.air_data import BARO_DRAWS, PITOT_DRAWS, VANE_DRAWS
from sitl_plant.sensors.gps import GPS_DRAWS
from sitl_plant.sensors.imu import IMU_DRAWS
from sitl_plant.sensors.magnetometer import MAG_DRAWS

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
N_SP = 7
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
def _quantise(v: float, resolution: float) -> float:
    if resolution <= 0.0:
        return v
    return float(resolution * np.rint(v / resolution))


class PackedSensors(NamedTuple):
    """The suite's state as :func:`sample_packed` reads and writes it."""

    ss: np.ndarray  #: (N_SS,) biases and vane lags, ``SS_*``
    sn: np.ndarray  #: (5,) int64 next due mag, baro, pitot, vanes, GPS, us
    gps_t: np.ndarray  #: (GPS_CAPACITY,) int64 fix times of the ring
    gps_pv: np.ndarray  #: (GPS_CAPACITY, 6) fix positions and velocities of the ring
    cursor: np.ndarray  #: (N_CURSOR,) int64 next draw, ring head, ring count


@numba.njit(cache=True, error_model="numpy")
def sample_packed(
    t: int,
    x: np.ndarray,
    tr: np.ndarray,
    sensors: PackedSensors,
    z: np.ndarray,
    sc: np.ndarray,
    sp: np.ndarray,
) -> tuple[np.ndarray, bool]:
    """One frame of samples at ``t`` of state ``x`` and its truth ``tr`` (the IMU, the rest if due).

    Parameters
    ----------
    t : int
        The frame time, us.
    x : numpy.ndarray
        The aircraft's packed state at ``t``.
    tr : numpy.ndarray
        Its sensor truth (``dynamics.outputs.compute_sensor_truth``).
    sensors : PackedSensors
        The suite's state, schedule, fixes in flight and draws cursor, updated in place.
    z : numpy.ndarray
        Standard-normal draws, taken in order: IMU, magnetometer, barometer, pitot, vanes,
        GPS, each only if due (the draw counts of the sensors' modules).
    sc, sp : numpy.ndarray
        The suite's constants ``SC_*`` and periods ``SP_*``.

    Returns
    -------
    tuple
        The raw samples (layout ``S_*``) and False if the GPS ring overflowed.
    """
    ss, sn, gps_t, gps_pv, cursor = sensors
    s = np.full(N_S, np.nan)
    i = cursor[CUR_DRAW]
    mag_due, baro_due = t >= sn[0], t >= sn[1]
    pitot_due, vanes_due, gps_due = t >= sn[2], t >= sn[3], t >= sn[4]
    # IMU: a_imu = a_cg + omega_dot x r + omega x (omega x r), then bias, noise, quantum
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
    if mag_due:  # the earth field rotated NED -> body, plus bias and noise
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
