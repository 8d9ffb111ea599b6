"""One EKF frame as a numba kernel: IMU prediction, then each aiding source present.

Order within a frame: strapdown prediction with the mean of the previous and current IMU
samples (trapezoid; the samples are instantaneous), then GPS, baro, magnetometer, pitot,
vanes. Each fused source is injected into the nominal state at once and the error reset to
zero, so the next source is linearised about the corrected state.

The pitot's impact pressure is predicted from the airspeed with the last baro sample's
static pressure and temperature; their noise is added to the pitot's ``R``. The vanes
are compared with ``alpha - tau alpha'`` (and beta alike): a first-order lag of time
constant ``tau`` trails its input by about ``tau`` times its rate, and the rates follow
from the state and the IMU (``models.air_angle_rates``).

A source's sample is rejected (never fused) if it or its prediction is not finite, or if
its NIS exceeds the chi-square gate of its dimension. A GPS fix is compared with the
state at the fix time: the history keeps, for the last ``history_length`` IMU steps, the
position and velocity the prediction added since then, so ``p(t_fix) = p - dp`` and
``v(t_fix) = v - dv`` (jerk within the delay is accounted for; corrections in between are
not subtracted, an error of ``dv * delay``). A fix older than the history is rejected as
stale. The first fix resets the position (initialisation without GPS does not know it).

References
----------
J. Sola, "Quaternion kinematics for the error-state Kalman filter", arXiv:1711.02508,
2017, sec. 6-7 (ESKF prediction, update, injection and reset).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from autopilot.estimation.air_data import (
    baro_altitude_m,
    impact_pressure_air_data_variance,
    isa_pressure_temperature,
)
from autopilot.estimation.kalman import predict, update
from autopilot.estimation.layout import (
    ERR_BH,
    ERR_P,
    HIST_DP,
    HIST_DV,
    HIST_TIME,
    INNOV_START,
    N_INNOV,
    N_SOURCES,
    NOM_BA,
    NOM_BG,
    NOM_BH,
    NOM_P,
    NOM_V,
    NOM_WIND,
    SRC_BARO,
    SRC_GPS,
    SRC_IMU,
    SRC_MAG,
    SRC_PITOT,
    SRC_VANES,
    ST_ABSENT,
    ST_ACCEPTED,
    ST_REJECTED_GATE,
    ST_REJECTED_NONFINITE,
    ST_REJECTED_STALE,
    ST_RESET,
)
from autopilot.estimation.models import (
    air_angle_rates,
    baro_model,
    error_transition,
    gps_model,
    inject_error,
    mag_model,
    pitot_model,
    process_noise,
    propagate_nominal,
    vane_model,
)
from autopilot.estimation.packing import FrameSamples, KernelParams, unpack_frame, unpack_params
from autopilot.estimation.types import IntArray
from autopilot.messages import FloatArray
from simlink.borrowed import borrowed

_AIR_PRESSURE_RANGE_PA = (1.0e3, 1.2e5)  #: static pressures kept as air data
_AIR_TEMPERATURE_RANGE_K = (150.0, 350.0)  #: temperatures kept as air data


@numba.njit(cache=True)
def _all_finite(a: FloatArray) -> bool:
    for v in a.ravel():
        if not np.isfinite(v):
            return False
    return True


class FilterState(NamedTuple):
    """What the filter carries from one frame to the next (a frame returns a new one)."""

    nominal: FloatArray  #: (N_NOMINAL,) nominal state
    covariance: FloatArray  #: (N_ERROR, N_ERROR) error covariance
    #: (6,) previous raw gyro (rad/s) and specific force (m/s^2); NaN: use this frame's
    last_imu: FloatArray
    history: FloatArray  #: (n, N_HIST_COLS) GPS-delay history, newest first
    air: FloatArray  #: (2,) last static pressure (Pa) and temperature (K), NaN before one
    gps_aligned: bool  #: True once the position has been set from a GPS fix


class Update(NamedTuple):
    """One source's update: the state after it and what the gate saw."""

    nominal: FloatArray  #: (N_NOMINAL,) nominal state after the update
    covariance: FloatArray  #: (N_ERROR, N_ERROR) error covariance after the update
    innovation: FloatArray  #: the innovation z - h (as many values as the source has)
    nis: float  #: normalised innovation squared (NaN when not computed)
    status: int  #: ``FusionStatus`` code


class Fused(NamedTuple):
    """One frame fused: the new filter state and each source's diagnostics."""

    state: FilterState  #: the state at this frame
    innovations: FloatArray  #: (N_INNOV,) innovations, NaN for sources absent
    nis: FloatArray  #: (N_SOURCES,) NIS per source
    status: IntArray  #: (N_SOURCES,) ``FusionStatus`` codes (the IMU's included)


@numba.njit(cache=True)
def _fuse(
    x: FloatArray,
    P: FloatArray,
    z: FloatArray,
    h: FloatArray,
    H: FloatArray,
    r_diag: FloatArray,
    gate_nis: float,
) -> Update:
    """Gate and fuse one measurement."""
    y = z - h
    if not (_all_finite(y) and _all_finite(H) and _all_finite(r_diag)):
        return Update(x, P, y, np.nan, ST_REJECTED_NONFINITE)
    dx, P_new, nis, ok = update(np.zeros(P.shape[0]), P, y, r_diag, H, gate_nis)
    if not ok:
        return Update(x, P, y, nis, ST_REJECTED_GATE)
    return Update(inject_error(x, dx), P_new, y, nis, ST_ACCEPTED)


@numba.njit(cache=True)
def _predict(
    x: FloatArray,
    P: FloatArray,
    last_imu: FloatArray,
    imu: FloatArray,
    history: FloatArray,
    time_us: float,
    dt_s: float,
    params: KernelParams,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Strapdown + covariance prediction; returns (x, P, history)."""
    mean = 0.5 * (last_imu + imu)
    omega = mean[0:3] - x[NOM_BG]
    force = mean[3:6] - x[NOM_BA]
    x_new, r_mid, dp, dv = propagate_nominal(x, omega, force, dt_s, params.gravity_m_s2)
    F = error_transition(r_mid, omega, force, dt_s)
    _, P_new = predict(np.zeros(P.shape[0]), P, F, process_noise(params, dt_s))
    return x_new, P_new, _shift_history(history, time_us, dp, dv)


@numba.njit(cache=True)
def _shift_history(
    history: FloatArray, time_us: float, dp: FloatArray, dv: FloatArray
) -> FloatArray:
    """Age the history by one step: add this step's increments, push a row for now."""
    hist = np.empty_like(history)
    for i in range(history.shape[0] - 1, 0, -1):
        hist[i, HIST_TIME] = history[i - 1, HIST_TIME]
        for k in range(3):
            hist[i, HIST_DP.start + k] = history[i - 1, HIST_DP.start + k] + dp[k]
            hist[i, HIST_DV.start + k] = history[i - 1, HIST_DV.start + k] + dv[k]
    hist[0, :] = 0.0
    hist[0, HIST_TIME] = time_us
    return hist


@numba.njit(cache=True)
def delayed_increments(
    history: FloatArray, fix_time_us: float
) -> tuple[FloatArray, FloatArray, bool]:
    """Return what the prediction added since ``fix_time_us`` (linear between IMU steps).

    Parameters
    ----------
    history : numpy.ndarray
        (n, N_HIST_COLS) history, newest row first; unfilled rows have NaN time.
    fix_time_us : float
        Time the fix is valid for, us.

    Returns
    -------
    dp_ned_m, dv_ned_m_s, ok : tuple
        (3,) position and velocity increments from the fix time to now; ``ok`` is False
        if the fix is older than the oldest row (increments are then zero).
    """
    if fix_time_us >= history[0, HIST_TIME]:
        return np.zeros(3), np.zeros(3), True
    for i in range(1, history.shape[0]):
        t_old = history[i, HIST_TIME]
        if not np.isfinite(t_old):
            break
        if fix_time_us >= t_old:
            t_new = history[i - 1, HIST_TIME]
            span = t_new - t_old
            w = (t_new - fix_time_us) / span if span > 0.0 else 0.0
            row = (1.0 - w) * history[i - 1] + w * history[i]
            return row[HIST_DP].copy(), row[HIST_DV].copy(), True
    return np.zeros(3), np.zeros(3), False


@numba.njit(cache=True)
def _reset_position(
    x: FloatArray, P: FloatArray, position_ned_m: FloatArray, params: KernelParams
) -> tuple[FloatArray, FloatArray]:
    """Set the position to a fix; keep the baro reading consistent through its bias."""
    x = x.copy()
    x[NOM_BH] += position_ned_m[2] - x[NOM_P.start + 2]
    x[NOM_P] = position_ned_m
    P = P.copy()
    for k in (ERR_P.start, ERR_P.start + 1, ERR_P.start + 2, ERR_BH):
        P[k, :] = 0.0
        P[:, k] = 0.0
    for k in range(3):
        P[ERR_P.start + k, ERR_P.start + k] = params.position_reset_sigma_m**2
    P[ERR_BH, ERR_BH] = params.baro_bias_reset_sigma_m**2
    return x, P


@numba.njit(cache=True)
def _fuse_gps(
    x: FloatArray,
    P: FloatArray,
    z: FloatArray,
    age_s: float,
    history: FloatArray,
    aligned: bool,
    params: KernelParams,
) -> Update:
    """GPS position and velocity at the fix time."""
    dp, dv, ok = delayed_increments(history, history[0, HIST_TIME] - max(age_s, 0.0) * 1e6)
    h, H = gps_model(x, dp, dv)
    if not (_all_finite(z) and np.isfinite(age_s)):
        return Update(x, P, z - h, np.nan, ST_REJECTED_NONFINITE)
    if not ok:
        return Update(x, P, z - h, np.nan, ST_REJECTED_STALE)
    if not aligned:
        x, P = _reset_position(x, P, z[0:3] + dp, params)
        return Update(x, P, z - h, np.nan, ST_RESET)
    ph = params.gps_position_horizontal_sigma_m**2
    pv = params.gps_position_vertical_sigma_m**2
    vh = params.gps_velocity_horizontal_sigma_m_s**2
    vv = params.gps_velocity_vertical_sigma_m_s**2
    r_diag = np.array([ph, ph, pv, vh, vh, vv])
    return _fuse(x, P, z, h, H, r_diag, params.gate_nis[6])


@numba.njit(cache=True)
def _fuse_baro(x: FloatArray, P: FloatArray, pressure_pa: float, params: KernelParams) -> Update:
    """Baro altitude from the ISA troposphere."""
    altitude_m, dh_dp = baro_altitude_m(pressure_pa)
    h, H = baro_model(x)
    r_diag = np.array([(params.baro_pressure_sigma_pa * dh_dp) ** 2])
    return _fuse(x, P, np.array([altitude_m]), h, H, r_diag, params.gate_nis[1])


@numba.njit(cache=True)
def _fuse_pitot(
    x: FloatArray, P: FloatArray, q_c_pa: float, air: FloatArray, params: KernelParams
) -> Update:
    """Pitot q_c predicted with the last baro sample; its noise widens R."""
    p_s, t_k = _air_for_pitot(x, air)
    h, H = pitot_model(x, p_s, t_k)
    rel = x[NOM_V] - x[NOM_WIND]
    airspeed = float(np.sqrt(rel @ rel))
    r = params.pitot_sigma_pa**2 + impact_pressure_air_data_variance(
        airspeed, p_s, t_k, params.baro_pressure_sigma_pa, params.baro_temperature_sigma_k
    )
    return _fuse(x, P, np.array([q_c_pa]), h, H, np.array([r]), params.gate_nis[1])


@numba.njit(cache=True)
def _fuse_vanes(
    x: FloatArray, P: FloatArray, z: FloatArray, imu_corrected: FloatArray, params: KernelParams
) -> Update:
    """Vanes compared with the lagged angles ``alpha - tau alpha'`` (first-order lag)."""
    h, H = vane_model(x)
    tau = params.vane_time_constant_s
    if tau > 0.0:
        h = h - tau * air_angle_rates(
            x, imu_corrected[0:3].copy(), imu_corrected[3:6].copy(), params.gravity_m_s2
        )
    r_diag = np.full(2, params.vane_sigma_rad**2)
    return _fuse(x, P, z, h, H, r_diag, params.gate_nis[2])


@numba.njit(cache=True)
def _air_for_pitot(x: FloatArray, air: FloatArray) -> tuple[float, float]:
    """Static pressure and temperature for the pitot model: last baro, else ISA."""
    if np.isfinite(air[0]):
        return air[0], air[1]
    return isa_pressure_temperature(-x[NOM_P.start + 2])


@numba.njit(cache=True)
def _kept_air(air: FloatArray, pressure_pa: float, temperature_k: float) -> FloatArray:
    """The air data to keep: a new baro sample if it is physically plausible."""
    lo_p, hi_p = _AIR_PRESSURE_RANGE_PA
    lo_t, hi_t = _AIR_TEMPERATURE_RANGE_K
    if lo_p <= pressure_pa <= hi_p and lo_t <= temperature_k <= hi_t:
        return np.array([pressure_pa, temperature_k])
    return air


@numba.njit(cache=True)
def _aiding(
    state: FilterState,
    meas: FrameSamples,
    present: FloatArray,
    imu: FloatArray,
    params: KernelParams,
) -> Fused:
    """Fuse every aiding source present into the predicted ``state``."""
    x, P, air, aligned = state.nominal, state.covariance, state.air, state.gps_aligned
    innov = np.full(N_INNOV, np.nan)
    nis = np.full(N_SOURCES, np.nan)
    status = np.full(N_SOURCES, ST_ABSENT, dtype=np.int64)
    for src in (SRC_GPS, SRC_BARO, SRC_MAG, SRC_PITOT, SRC_VANES):
        if present[src] == 0.0:
            continue
        if src == SRC_GPS:
            z = np.concatenate((meas.gps_position_ned_m, meas.gps_velocity_ned_m_s))
            u = _fuse_gps(x, P, z, meas.gps_age_s, state.history, aligned, params)
            aligned = aligned or u.status == ST_RESET
        elif src == SRC_BARO:
            air = _kept_air(air, meas.baro_pressure_pa, meas.baro_temperature_k)
            u = _fuse_baro(x, P, meas.baro_pressure_pa, params)
        elif src == SRC_MAG:
            h, H = mag_model(x, params.earth_field_ned_gauss)
            r_diag = np.full(3, params.mag_sigma_gauss**2)
            u = _fuse(x, P, meas.mag_b_gauss, h, H, r_diag, params.gate_nis[3])
        elif src == SRC_PITOT:
            u = _fuse_pitot(x, P, meas.pitot_pa, air, params)
        else:
            corrected = imu.copy()
            corrected[0:3] -= x[NOM_BG]
            corrected[3:6] -= x[NOM_BA]
            u = _fuse_vanes(x, P, meas.vanes_rad, corrected, params)
        x, P = u.nominal, u.covariance
        start = INNOV_START[src]
        innov[start : start + u.innovation.size] = u.innovation
        nis[src], status[src] = u.nis, u.status
    after = FilterState(x, P, state.last_imu, state.history, air, aligned)
    return Fused(after, innov, nis, status)


@numba.njit(cache=True)
def fuse_frame(
    state: FilterState,
    meas: FloatArray,
    present: FloatArray,
    time_us: float,
    dt_s: float,
    params: FloatArray,
) -> Fused:
    """Run one frame: predict with the IMU, then fuse the aiding sources present.

    The compiled entry: the flat ``meas`` and ``params`` are rebuilt here into their
    records (:mod:`autopilot.estimation.packing`), which every kernel below reads by name.

    Parameters
    ----------
    state : FilterState
        The filter at the previous frame.
    meas : numpy.ndarray
        (N_MEAS,) packed sensor frame (layout ``MZ_*``).
    present : numpy.ndarray
        (N_SOURCES,) 1.0 where the frame holds a new sample of that source.
    time_us : float
        Time of this frame, us.
    dt_s : float
        Time since the previous frame, s (>= 0).
    params : numpy.ndarray
        (N_PARAMS,) ``EkfParams.packed``.

    Returns
    -------
    Fused
        The state at this frame (its ``last_imu`` this frame's IMU, or the previous one if
        this frame's is not finite) and each source's innovations, NIS and status.
    """
    # borrowed views (simlink.borrowed): both are arguments, and nothing returned is a
    # view of either (the air data kept is a new array)
    samples, p = unpack_frame(borrowed(meas)), unpack_params(borrowed(params))
    imu = np.concatenate((samples.gyro_rad_s, samples.accel_m_s2))
    last_imu = state.last_imu
    imu_ok = _all_finite(imu)
    if not imu_ok:
        imu = last_imu.copy()
    prev = last_imu if _all_finite(last_imu) else imu
    x, P, history = _predict(
        state.nominal, state.covariance, prev, imu, state.history, time_us, dt_s, p
    )
    predicted = FilterState(x, P, imu, history, state.air, state.gps_aligned)
    fused = _aiding(predicted, samples, present, imu, p)
    fused.status[SRC_IMU] = ST_ACCEPTED if imu_ok else ST_REJECTED_NONFINITE
    return fused
