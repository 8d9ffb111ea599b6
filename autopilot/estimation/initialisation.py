"""Starting the EKF: from the first sensor frames, or from a known flight state.

From sensors (``initial_state``), assuming straight, unaccelerated flight at that moment
(checked: the specific force must be within ``steady_specific_force_error`` of g and the
rate below ``steady_rate``, else the start waits):

* roll and pitch from the accelerometer (``f_b = -R^T g``, so the specific force points
  "up" in body axes); what acceleration passes the check tilts this, which
  ``initial_tilt_sigma`` covers;
* heading from the magnetometer levelled by that tilt, against the configured earth field
  (its declination included);
* velocity from GPS if a fix is there, else the air-relative velocity from pitot (with the
  baro's static pressure and temperature) and vanes, rotated to NED with zero wind; the
  wind's initial sigma covers the difference;
* position from GPS if a fix is there, else north = east = 0 and down from the baro; in
  that case the first GPS fix later resets the position (``FusionStatus.RESET``);
* gyro, accelerometer, magnetometer and baro biases zero (baro bias = baro minus GPS
  altitude if a fix is there).

Before it is initialised, ``step`` keeps the newest sample of each kind (``pending``) and
initialises as soon as the IMU, magnetometer, baro and either GPS or pitot with vanes
have been seen and the IMU reads steady flight.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.estimation.air_data import airspeed_from_impact_pressure, baro_altitude_m
from autopilot.estimation.layout import (
    ERR_BA,
    ERR_BG,
    ERR_BH,
    ERR_BM,
    ERR_P,
    ERR_TH,
    ERR_V,
    ERR_WIND,
    N_ERROR,
    N_HIST_COLS,
    N_NOMINAL,
    NOM_BH,
    NOM_P,
    NOM_Q,
    NOM_V,
    NOM_WIND,
)
from autopilot.estimation.quaternion import quat_from_euler, quat_normalize, quat_to_rotation
from autopilot.estimation.types import EkfParams, EkfState, KnownState, RejectionCounts
from autopilot.messages import FloatArray, ImuSample, SensorFrame


def _empty_history(params: EkfParams, time_us: int) -> FloatArray:
    history = np.full((params.history_length, N_HIST_COLS), np.nan)
    history[0, :] = 0.0
    history[0, 0] = float(time_us)
    return history


def _covariance(
    attitude_ned_var: FloatArray,
    r_body_to_ned: FloatArray,
    velocity_var: float,
    position_var: float,
    params: EkfParams,
) -> FloatArray:
    """Diagonal initial covariance; the attitude block given in NED axes, rotated to body."""
    P = np.zeros((N_ERROR, N_ERROR))
    P[ERR_TH, ERR_TH] = r_body_to_ned.T @ np.diag(attitude_ned_var) @ r_body_to_ned
    P[ERR_V, ERR_V] = velocity_var * np.eye(3)
    P[ERR_P, ERR_P] = position_var * np.eye(3)
    P[ERR_BG, ERR_BG] = params.initial_gyro_bias_sigma_rad_s**2 * np.eye(3)
    P[ERR_BA, ERR_BA] = params.initial_accel_bias_sigma_m_s2**2 * np.eye(3)
    P[ERR_WIND, ERR_WIND] = params.initial_wind_sigma_m_s**2 * np.eye(3)
    P[ERR_BH, ERR_BH] = params.initial_baro_bias_sigma_m**2
    P[ERR_BM, ERR_BM] = params.initial_mag_bias_sigma_gauss**2 * np.eye(3)
    return P


def _assemble(
    time_us: int,
    nominal: FloatArray,
    P: FloatArray,
    imu: ImuSample | None,
    aligned: bool,
    params: EkfParams,
    air: FloatArray | None = None,
) -> EkfState:
    last_imu = np.full(6, np.nan)
    omega = np.full(3, np.nan)
    if imu is not None:
        last_imu = np.concatenate([imu.omega_b_rad_s, imu.specific_force_b_m_s2]).astype(float)
        omega = np.array(imu.omega_b_rad_s, dtype=float)
    return EkfState(
        time_us=time_us,
        nominal=nominal,
        covariance=P,
        last_imu=last_imu,
        omega_b_rad_s=omega,
        air=np.full(2, np.nan) if air is None else air,
        history=_empty_history(params, time_us),
        rejections=RejectionCounts(),
        initialised=True,
        gps_aligned=aligned,
    )


def uninitialised_state(params: EkfParams, time_us: int = 0) -> EkfState:
    """Return a state that ``step`` initialises from the sensor frames it is given.

    Parameters
    ----------
    params : EkfParams
        Filter parameters.
    time_us : int, optional
        Time stamp of the empty state, us.

    Returns
    -------
    EkfState
        ``initialised`` False, arrays NaN, no pending samples.
    """
    return EkfState(
        time_us=time_us,
        nominal=np.full(N_NOMINAL, np.nan),
        covariance=np.full((N_ERROR, N_ERROR), np.nan),
        last_imu=np.full(6, np.nan),
        omega_b_rad_s=np.full(3, np.nan),
        air=np.full(2, np.nan),
        history=_empty_history(params, time_us),
        rejections=RejectionCounts(),
        initialised=False,
        gps_aligned=False,
    )


def missing_for_initialisation(frame: SensorFrame, params: EkfParams) -> tuple[str, ...]:
    """Return what ``initial_state`` still needs (empty if it can start).

    Parameters
    ----------
    frame : SensorFrame
        The samples at hand.
    params : EkfParams
        Filter parameters (the steady-flight thresholds).

    Returns
    -------
    tuple of str
        Some of ``"mag"``, ``"baro"``, ``"gps or pitot and vanes"``, ``"steady flight"``
        (the IMU's ``| |f| - g |`` or ``|omega|`` above its threshold).
    """
    missing = [name for name in ("mag", "baro") if getattr(frame, name) is None]
    if frame.gps is None and (frame.pitot is None or frame.vanes is None):
        missing.append("gps or pitot and vanes")
    force = float(np.linalg.norm(frame.imu.specific_force_b_m_s2))
    rate = float(np.linalg.norm(frame.imu.omega_b_rad_s))
    if not (
        abs(force - params.gravity_m_s2) <= params.steady_specific_force_error_m_s2
        and rate <= params.steady_rate_rad_s
    ):
        missing.append("steady flight")
    return tuple(missing)


def merge_pending(pending: SensorFrame | None, frame: SensorFrame) -> SensorFrame:
    """Return ``frame`` with its absent samples filled from ``pending`` (newest of each).

    Parameters
    ----------
    pending : SensorFrame or None
        Newest sample of each kind collected while the filter waits to start, or None.
    frame : SensorFrame
        The frame just received; its samples win over the pending ones.

    Returns
    -------
    SensorFrame
        ``frame``'s time and IMU sample, each aiding sample from ``frame`` else ``pending``.
    """
    if pending is None:
        return frame
    return SensorFrame(
        time_us=frame.time_us,
        imu=frame.imu,
        mag=frame.mag or pending.mag,
        baro=frame.baro or pending.baro,
        pitot=frame.pitot or pending.pitot,
        vanes=frame.vanes or pending.vanes,
        gps=frame.gps or pending.gps,
    )


def _attitude_from_sensors(frame: SensorFrame, params: EkfParams) -> FloatArray:
    """Quaternion from accelerometer tilt and magnetometer heading (level flight)."""
    assert frame.mag is not None
    f = np.asarray(frame.imu.specific_force_b_m_s2, dtype=float)
    phi = math.atan2(-f[1], -f[2])
    theta = math.atan2(f[0], math.hypot(f[1], f[2]))
    tilt = quat_to_rotation(quat_from_euler(phi, theta, 0.0))
    m_h = tilt @ np.asarray(frame.mag.field_b_gauss, dtype=float)
    field = params.earth_field_ned_gauss
    psi = math.atan2(-m_h[1], m_h[0]) + math.atan2(field[1], field[0])
    psi = math.atan2(math.sin(psi), math.cos(psi))
    return quat_from_euler(phi, theta, psi)


def initial_state(frame: SensorFrame, params: EkfParams) -> EkfState:
    """Initialise the EKF from one frame's samples (see the module docstring).

    Parameters
    ----------
    frame : SensorFrame
        IMU, magnetometer and baro samples, and a GPS fix or pitot and vane samples
        (they may be gathered from several frames with ``merge_pending``), in steady
        flight (``missing_for_initialisation``).
    params : EkfParams
        Filter parameters (initial sigmas, earth field).

    Returns
    -------
    EkfState
        Initialised state at ``frame.imu.time_us``.

    Raises
    ------
    ValueError
        If a needed sample is missing (``missing_for_initialisation``).
    """
    missing = missing_for_initialisation(frame, params)
    if missing:
        raise ValueError(f"cannot initialise the EKF: no {', '.join(missing)} sample")
    assert frame.baro is not None
    q = _attitude_from_sensors(frame, params)
    r = quat_to_rotation(q)
    h_baro, _ = baro_altitude_m(frame.baro.static_pressure_pa)
    nominal = np.zeros(N_NOMINAL)
    nominal[NOM_Q] = q
    if frame.gps is not None:
        age_s = max(frame.imu.time_us - frame.gps.time_us, 0) * 1e-6
        nominal[NOM_V] = frame.gps.velocity_ned_m_s
        nominal[NOM_P] = frame.gps.position_ned_m + nominal[NOM_V] * age_s
        nominal[NOM_BH] = h_baro + nominal[NOM_P.start + 2]
    else:
        assert frame.pitot is not None and frame.vanes is not None
        v = airspeed_from_impact_pressure(
            frame.pitot.differential_pressure_pa,
            frame.baro.static_pressure_pa,
            frame.baro.temperature_k,
        )
        a, b = frame.vanes.alpha_rad, frame.vanes.beta_rad
        v_b = v * np.array([math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b)])
        nominal[NOM_V] = r @ v_b
        nominal[NOM_P.start + 2] = -h_baro
    att_var = np.array(
        [params.initial_tilt_sigma_rad**2] * 2 + [params.initial_heading_sigma_rad**2]
    )
    P = _covariance(
        att_var, r, params.initial_velocity_sigma_m_s**2, params.initial_position_sigma_m**2, params
    )
    air = np.array([frame.baro.static_pressure_pa, frame.baro.temperature_k], dtype=float)
    return _assemble(frame.imu.time_us, nominal, P, frame.imu, frame.gps is not None, params, air)


def state_from_known(
    known: KnownState, params: EkfParams, imu: ImuSample | None = None
) -> EkfState:
    """Initialise the EKF at a known attitude, velocity, position and wind.

    Parameters
    ----------
    known : KnownState
        The state and its sigmas; biases start at zero with the ``params`` sigmas.
    params : EkfParams
        Filter parameters.
    imu : ImuSample, optional
        The IMU sample at ``known.time_us``; without it the first prediction uses the
        next sample alone instead of the mean of the two.

    Returns
    -------
    EkfState
        Initialised state at ``known.time_us``; the position counts as GPS-aligned.
    """
    nominal = np.zeros(N_NOMINAL)
    nominal[NOM_Q] = quat_normalize(np.asarray(known.attitude_q, dtype=float))
    nominal[NOM_V] = known.velocity_ned_m_s
    nominal[NOM_P] = known.position_ned_m
    nominal[NOM_WIND] = known.wind_ned_m_s
    r = quat_to_rotation(nominal[NOM_Q].copy())
    P = _covariance(
        np.full(3, known.attitude_sigma_rad**2),
        r,
        known.velocity_sigma_m_s**2,
        known.position_sigma_m**2,
        params,
    )
    return _assemble(known.time_us, nominal, P, imu, True, params)
