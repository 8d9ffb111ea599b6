"""Process and measurement models of the error-state EKF, with their Jacobians.

Every measurement model takes the nominal state (layout ``NOM_*``) and returns the
predicted measurement ``h`` and its Jacobian ``H`` with respect to the error state
(layout ``ERR_*``, body-frame attitude error). All are numba kernels.

References
----------
J. Sola, "Quaternion kinematics for the error-state Kalman filter", arXiv:1711.02508,
2017: eq. (260)-(262) nominal kinematics, eq. (269)-(270) error-state transition ``F``
and process noise ``Q``, eq. (282)-(286) injection.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.estimation.air_data import impact_pressure_pa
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
    NOM_BA,
    NOM_BG,
    NOM_BH,
    NOM_BM,
    NOM_P,
    NOM_Q,
    NOM_V,
    NOM_WIND,
)
from autopilot.estimation.packing import KernelParams
from autopilot.estimation.quaternion import (
    quat_from_rotation_vector,
    quat_multiply,
    quat_normalize,
    quat_to_rotation,
    skew,
)
from autopilot.messages import FloatArray


# ---------------------------------------------------------------- process model
@numba.njit(cache=True)
def propagate_nominal(
    x: FloatArray,
    omega_b_rad_s: FloatArray,
    force_b_m_s2: FloatArray,
    dt_s: float,
    gravity_m_s2: float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Strapdown step of the nominal state with bias-corrected IMU means.

    ``q <- q (x) Exp(omega dt)``, ``v <- v + (R_mid f + g) dt``,
    ``p <- p + v dt + a dt^2 / 2``; ``R_mid`` is the attitude half-way through the step.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (not modified).
    omega_b_rad_s : numpy.ndarray
        (3,) bias-corrected angular rate over the step, rad/s, FRD.
    force_b_m_s2 : numpy.ndarray
        (3,) bias-corrected specific force over the step, m/s^2, FRD.
    dt_s : float
        Step, s (>= 0).
    gravity_m_s2 : float
        Gravity along NED down, m/s^2.

    Returns
    -------
    x_new, r_mid, dp_ned_m, dv_ned_m_s : numpy.ndarray
        Next nominal state; (3, 3) mid-step body->NED rotation; the position and
        velocity increments of this step (for the GPS-delay history).

    References
    ----------
    Sola (2017), eq. (260); mid-point rotation of the specific force.
    """
    q = x[NOM_Q]
    rotvec = omega_b_rad_s * dt_s
    r_mid = quat_to_rotation(quat_multiply(q, quat_from_rotation_vector(0.5 * rotvec)))
    accel_ned = r_mid @ force_b_m_s2
    accel_ned[2] += gravity_m_s2
    dv = accel_ned * dt_s
    dp = x[NOM_V] * dt_s + 0.5 * dv * dt_s
    x_new = x.copy()
    x_new[NOM_Q] = quat_normalize(quat_multiply(q, quat_from_rotation_vector(rotvec)))
    x_new[NOM_V] = x[NOM_V] + dv
    x_new[NOM_P] = x[NOM_P] + dp
    return x_new, r_mid, dp, dv


@numba.njit(cache=True)
def error_transition(
    r_mid: FloatArray, omega_b_rad_s: FloatArray, force_b_m_s2: FloatArray, dt_s: float
) -> FloatArray:
    """Return the discrete error-state transition ``F`` (N_ERROR, N_ERROR) of one step.

    Parameters
    ----------
    r_mid : numpy.ndarray
        (3, 3) mid-step body->NED rotation.
    omega_b_rad_s : numpy.ndarray
        (3,) bias-corrected angular rate, rad/s, FRD.
    force_b_m_s2 : numpy.ndarray
        (3,) bias-corrected specific force, m/s^2, FRD.
    dt_s : float
        Step, s.

    Returns
    -------
    numpy.ndarray
        ``F``; attitude block ``R(omega dt)^T``, the rest first order in ``dt`` plus the
        ``dt^2/2`` terms of the position row.

    References
    ----------
    Sola (2017), eq. (269), with the local (body-frame) attitude error.
    """
    F = np.eye(N_ERROR)
    F[ERR_TH, ERR_TH] = quat_to_rotation(quat_from_rotation_vector(omega_b_rad_s * dt_s)).T
    rf = r_mid @ skew(force_b_m_s2)
    for i in range(3):
        F[ERR_TH.start + i, ERR_BG.start + i] = -dt_s
        F[ERR_P.start + i, ERR_V.start + i] = dt_s
        for j in range(3):
            F[ERR_V.start + i, ERR_TH.start + j] = -rf[i, j] * dt_s
            F[ERR_V.start + i, ERR_BA.start + j] = -r_mid[i, j] * dt_s
            F[ERR_P.start + i, ERR_TH.start + j] = -0.5 * rf[i, j] * dt_s * dt_s
            F[ERR_P.start + i, ERR_BA.start + j] = -0.5 * r_mid[i, j] * dt_s * dt_s
    return F


@numba.njit(cache=True)
def process_noise(params: KernelParams, dt_s: float) -> FloatArray:
    """Return the discrete process noise ``Q`` (N_ERROR, N_ERROR) of one step, diagonal.

    White noise of density ``N`` integrates to variance ``N^2 dt``; a random walk of
    ``sigma`` per sqrt(s) adds ``sigma^2 dt``.

    Parameters
    ----------
    params : KernelParams
        The filter's noise densities and random walks.
    dt_s : float
        Step, s.

    Returns
    -------
    numpy.ndarray
        ``Q``.

    References
    ----------
    Sola (2017), eq. (270).
    """
    Q = np.zeros((N_ERROR, N_ERROR))
    sigma2 = (
        np.array(
            [
                params.gyro_noise_density,
                params.accel_noise_density,
                params.gyro_bias_walk,
                params.accel_bias_walk,
            ]
        )
        ** 2
        * dt_s
    )
    wind_h = params.wind_walk_horizontal**2 * dt_s
    wind_v = params.wind_walk_vertical**2 * dt_s
    mag = params.mag_bias_walk**2 * dt_s
    for i in range(3):
        Q[ERR_BM.start + i, ERR_BM.start + i] = mag
        Q[ERR_TH.start + i, ERR_TH.start + i] = sigma2[0]
        Q[ERR_V.start + i, ERR_V.start + i] = sigma2[1]
        Q[ERR_BG.start + i, ERR_BG.start + i] = sigma2[2]
        Q[ERR_BA.start + i, ERR_BA.start + i] = sigma2[3]
        Q[ERR_WIND.start + i, ERR_WIND.start + i] = wind_h if i < 2 else wind_v
    Q[ERR_BH, ERR_BH] = params.baro_bias_walk**2 * dt_s
    return Q


@numba.njit(cache=True)
def inject_error(x: FloatArray, dx: FloatArray) -> FloatArray:
    """Return the nominal state corrected by an error-state estimate (Sola eq. (282)).

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (not modified).
    dx : numpy.ndarray
        (N_ERROR,) error-state estimate.

    Returns
    -------
    numpy.ndarray
        (N_NOMINAL,) ``x (+) dx``, quaternion renormalised.
    """
    out = x.copy()
    out[NOM_Q] = quat_normalize(quat_multiply(x[NOM_Q], quat_from_rotation_vector(dx[ERR_TH])))
    out[NOM_V] += dx[ERR_V]
    out[NOM_P] += dx[ERR_P]
    out[NOM_BG] += dx[ERR_BG]
    out[NOM_BA] += dx[ERR_BA]
    out[NOM_WIND] += dx[ERR_WIND]
    out[NOM_BH] += dx[ERR_BH]
    out[NOM_BM] += dx[ERR_BM]
    return out


# ---------------------------------------------------------------- measurement models
@numba.njit(cache=True)
def gps_model(
    x: FloatArray, dp_back_m: FloatArray, dv_back_m_s: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Predict a GPS fix taken earlier: position and velocity NED at the fix time.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state now.
    dp_back_m, dv_back_m_s : numpy.ndarray
        (3,) position and velocity propagated from the fix time to now, NED.

    Returns
    -------
    h, H : numpy.ndarray
        (6,) ``[p - dp, v - dv]``; (6, N_ERROR) Jacobian. The error is taken as constant
        over the delay (its change is ``dv dt``, ~1e-2 of the fix noise at 0.1 s).
    """
    h = np.empty(6)
    h[0:3] = x[NOM_P] - dp_back_m
    h[3:6] = x[NOM_V] - dv_back_m_s
    H = np.zeros((6, N_ERROR))
    for i in range(3):
        H[i, ERR_P.start + i] = 1.0
        H[3 + i, ERR_V.start + i] = 1.0
    return h, H


@numba.njit(cache=True)
def baro_model(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Predict the barometric altitude ``h_baro = -p_down + b_h`` and its Jacobian.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (layout ``NOM_*``).

    Returns
    -------
    h, H : numpy.ndarray
        (1,) predicted baro altitude, m; (1, N_ERROR) Jacobian with respect to the error state.
    """
    h = np.array([-x[NOM_P.start + 2] + x[NOM_BH]])
    H = np.zeros((1, N_ERROR))
    H[0, ERR_P.start + 2] = -1.0
    H[0, ERR_BH] = 1.0
    return h, H


@numba.njit(cache=True)
def mag_model(x: FloatArray, field_ned_gauss: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Predict the magnetometer reading ``R^T m_ned + b_m`` and its Jacobian.

    ``R(q Exp(dtheta))^T m = m_b + [m_b x] dtheta`` to first order.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (layout ``NOM_*``).
    field_ned_gauss : numpy.ndarray
        (3,) earth magnetic field, gauss, NED.

    Returns
    -------
    h, H : numpy.ndarray
        (3,) predicted field, gauss, body FRD; (3, N_ERROR) Jacobian.
    """
    earth_b = quat_to_rotation(x[NOM_Q]).T @ field_ned_gauss
    H = np.zeros((3, N_ERROR))
    H[:, ERR_TH] = skew(earth_b)
    for i in range(3):
        H[i, ERR_BM.start + i] = 1.0
    return earth_b + x[NOM_BM], H


@numba.njit(cache=True)
def air_velocity_jacobian(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return the air-relative velocity ``v_r = R^T (v - wind)`` and its Jacobian.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (layout ``NOM_*``).

    Returns
    -------
    v_r, J : numpy.ndarray
        (3,) air-relative velocity, m/s, body FRD; (3, N_ERROR) ``d v_r / d error``.
    """
    r = quat_to_rotation(x[NOM_Q])
    v_r = r.T @ (x[NOM_V] - x[NOM_WIND])
    J = np.zeros((3, N_ERROR))
    J[:, ERR_TH] = skew(v_r)
    J[:, ERR_V] = r.T
    J[:, ERR_WIND] = -r.T
    return v_r, J


@numba.njit(cache=True)
def vane_model(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Predict the vanes ``[alpha, beta]`` and their Jacobian.

    ``alpha = atan2(w_r, u_r)``, ``beta = asin(v_r / |v_r|)`` with
    ``[u_r, v_r, w_r] = R^T (v - wind)``.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (layout ``NOM_*``).

    Returns
    -------
    h, H : numpy.ndarray
        (2,) angle of attack and sideslip, rad; (2, N_ERROR) Jacobian.
    """
    v_r, J = air_velocity_jacobian(x)
    u, v, w = v_r[0], v_r[1], v_r[2]
    s2 = u * u + w * w
    s = math.sqrt(s2)
    V2 = s2 + v * v
    h = np.array([math.atan2(w, u), math.asin(v / math.sqrt(V2))])
    d = np.zeros((2, 3))
    d[0, 0], d[0, 2] = -w / s2, u / s2
    d[1, 0], d[1, 1], d[1, 2] = -u * v / (s * V2), s / V2, -v * w / (s * V2)
    return h, d @ J


@numba.njit(cache=True)
def air_angle_rates(
    x: FloatArray, omega_b_rad_s: FloatArray, force_b_m_s2: FloatArray, gravity_m_s2: float
) -> FloatArray:
    """Return ``[alpha', beta']`` (rad/s) from the state and the bias-corrected IMU.

    ``v_r' = -omega x v_r + f + R^T g`` (wind constant), then
    ``alpha' = (u w' - w u') / (u^2 + w^2)`` and ``beta' = (v' - v V'/V) / sqrt(u^2 + w^2)``.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state.
    omega_b_rad_s : numpy.ndarray
        (3,) bias-corrected angular rate, rad/s, FRD.
    force_b_m_s2 : numpy.ndarray
        (3,) bias-corrected specific force, m/s^2, FRD.
    gravity_m_s2 : float
        Gravity along NED down, m/s^2.

    Returns
    -------
    numpy.ndarray
        (2,) alpha and beta rates, rad/s.
    """
    r = quat_to_rotation(x[NOM_Q])
    v_r = r.T @ (x[NOM_V] - x[NOM_WIND])
    g_b = r[2] * gravity_m_s2
    v_r_dot = -np.cross(omega_b_rad_s, v_r) + force_b_m_s2 + g_b
    u, v, w = v_r[0], v_r[1], v_r[2]
    s2 = u * u + w * w
    V2 = s2 + v * v
    airspeed_dot = (v_r @ v_r_dot) / np.sqrt(V2)
    out = np.empty(2)
    out[0] = (u * v_r_dot[2] - w * v_r_dot[0]) / s2
    out[1] = (v_r_dot[1] - v * airspeed_dot / np.sqrt(V2)) / np.sqrt(s2)
    return out


@numba.njit(cache=True)
def pitot_model(
    x: FloatArray, static_pressure_pa: float, temperature_k: float
) -> tuple[FloatArray, FloatArray]:
    """Predict the pitot impact pressure q_c (Pa) from the airspeed and its (1, N_ERROR) H.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state.
    static_pressure_pa, temperature_k : float
        Static pressure (Pa) and temperature (K) of the latest baro sample.

    Returns
    -------
    h, H : numpy.ndarray
        (1,) ``q_c(|v - wind|)``; (1, N_ERROR) Jacobian (velocity and wind only).
    """
    rel = x[NOM_V] - x[NOM_WIND]
    airspeed = math.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
    q_c, dq_dv = impact_pressure_pa(airspeed, static_pressure_pa, temperature_k)
    H = np.zeros((1, N_ERROR))
    for i in range(3):
        H[0, ERR_V.start + i] = dq_dv * rel[i] / airspeed
        H[0, ERR_WIND.start + i] = -dq_dv * rel[i] / airspeed
    return np.array([q_c]), H
