"""The controller's view of the EKF state: air-relative angles, Euler angles, rates, air data.

Each output ``y_i = g_i(x)`` has the variance ``J_i P J_i^T`` with ``J_i`` its Jacobian
with respect to the error state (first-order propagation); the rates add the gyro's
per-sample white noise, since they are taken from the latest raw sample.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.estimation.air_data import air_density_kg_m3, isa_pressure_temperature
from autopilot.estimation.layout import (
    ERR_BG,
    ERR_P,
    ERR_TH,
    EST_AIRSPEED,
    EST_ALPHA,
    EST_ALTITUDE,
    EST_BETA,
    EST_PHI,
    EST_PSI,
    EST_QBAR,
    EST_RATES,
    N_ERROR,
    N_EST,
    NOM_BG,
    NOM_P,
    NOM_Q,
)
from autopilot.estimation.models import air_velocity_jacobian, vane_model
from autopilot.estimation.quaternion import euler_rate_matrix, quat_to_euler
from autopilot.messages import FloatArray


@numba.njit(cache=True)
def air_density(x: FloatArray, air: FloatArray) -> float:
    """Return the density from the last baro sample, else the ISA at the altitude.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state (its NED down position gives the ISA fallback).
    air : numpy.ndarray
        (2,) last static pressure (Pa) and temperature (K), NaN before the first.

    Returns
    -------
    float
        Air density, kg/m^3.
    """
    if np.isfinite(air[0]):
        return air_density_kg_m3(air[0], air[1])
    p_pa, t_k = isa_pressure_temperature(-x[NOM_P.start + 2])
    return air_density_kg_m3(p_pa, t_k)


@numba.njit(cache=True)
def _row_quadratic_forms(J: FloatArray, P: FloatArray) -> FloatArray:
    """Return ``diag(J P J^T)``, skipping the zeros of the sparse rows of ``J``."""
    n_rows, n = J.shape
    out = np.zeros(n_rows)
    cols = np.empty(n, dtype=np.int64)
    for i in range(n_rows):
        m = 0
        for j in range(n):
            if J[i, j] != 0.0:
                cols[m] = j
                m += 1
        acc = 0.0
        for a in range(m):
            ja = cols[a]
            row = 0.0
            for b in range(m):
                row += P[ja, cols[b]] * J[i, cols[b]]
            acc += J[i, ja] * row
        out[i] = acc
    return out


@numba.njit(cache=True)
def compute_estimate(
    x: FloatArray, P: FloatArray, gyro_rad_s: FloatArray, air: FloatArray, gyro_sample_var: float
) -> tuple[FloatArray, FloatArray]:
    """Return the estimate vector (layout ``EST_*``) and its variances.

    Parameters
    ----------
    x : numpy.ndarray
        (N_NOMINAL,) nominal state.
    P : numpy.ndarray
        (N_ERROR, N_ERROR) error covariance.
    gyro_rad_s : numpy.ndarray
        (3,) latest raw gyro sample, rad/s, FRD.
    air : numpy.ndarray
        (2,) last static pressure (Pa) and temperature (K), NaN before the first.
    gyro_sample_var : float
        Variance of one gyro sample's white noise, (rad/s)^2.

    Returns
    -------
    est, var : numpy.ndarray
        (N_EST,) alpha, beta, phi, theta, psi (rad), p, q, r (rad/s), airspeed (m/s),
        altitude (m), qbar (Pa); (N_EST,) their variances, SI^2.
    """
    est = np.empty(N_EST)
    J = np.zeros((N_EST, N_ERROR))
    angles, J[EST_ALPHA : EST_BETA + 1] = vane_model(x)
    est[EST_ALPHA], est[EST_BETA] = angles[0], angles[1]
    euler = quat_to_euler(x[NOM_Q].copy())
    est[EST_PHI : EST_PSI + 1] = euler
    J[EST_PHI : EST_PSI + 1, ERR_TH] = euler_rate_matrix(euler[0], euler[1])
    est[EST_RATES] = gyro_rad_s - x[NOM_BG]
    for i in range(3):
        J[EST_RATES.start + i, ERR_BG.start + i] = -1.0
    v_r, J_vr = air_velocity_jacobian(x)
    airspeed = math.sqrt(v_r[0] ** 2 + v_r[1] ** 2 + v_r[2] ** 2)
    est[EST_AIRSPEED] = airspeed
    J[EST_AIRSPEED] = (v_r / airspeed) @ J_vr
    est[EST_ALTITUDE] = -x[NOM_P.start + 2]
    J[EST_ALTITUDE, ERR_P.start + 2] = -1.0
    rho = air_density(x, air)
    est[EST_QBAR] = 0.5 * rho * airspeed * airspeed
    J[EST_QBAR] = rho * airspeed * J[EST_AIRSPEED]
    var = _row_quadratic_forms(J, P)
    for i in range(3):
        var[EST_RATES.start + i] += gyro_sample_var
    return est, var
