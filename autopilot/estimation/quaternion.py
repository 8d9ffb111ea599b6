"""Quaternion and rotation helpers of the estimator kernels (Hamilton, ``[w, x, y, z]``).

A quaternion ``q`` rotates body FRD into NED: ``v_ned = R(q) v_b``. Attitude errors are
body-frame (right) perturbations, ``q_true = q_hat (x) Exp(dtheta_b)``.

References
----------
J. Sola, "Quaternion kinematics for the error-state Kalman filter", arXiv:1711.02508,
2017, sec. 2-4 (eq. (101) Exp map, eq. (115) rotation matrix).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.messages import FloatArray


@numba.njit(cache=True)
def skew(v: FloatArray) -> FloatArray:
    """Return the cross-product matrix ``[v x]`` (``skew(a) @ b == cross(a, b)``).

    Parameters
    ----------
    v : numpy.ndarray
        (3,) vector, any unit and frame.

    Returns
    -------
    numpy.ndarray
        (3, 3) skew-symmetric matrix, same unit as ``v``.
    """
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2] = -v[2], v[1]
    out[1, 0], out[1, 2] = v[2], -v[0]
    out[2, 0], out[2, 1] = -v[1], v[0]
    return out


@numba.njit(cache=True)
def quat_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    """Return the Hamilton product ``a (x) b`` of two quaternions.

    Parameters
    ----------
    a, b : numpy.ndarray
        (4,) quaternions ``[w, x, y, z]``.

    Returns
    -------
    numpy.ndarray
        (4,) the product ``a (x) b`` (rotation ``b`` first, then ``a``).
    """
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


@numba.njit(cache=True)
def quat_from_rotation_vector(rotvec_rad: FloatArray) -> FloatArray:
    """Return ``Exp(rotvec)``: the unit quaternion of a rotation vector (Sola eq. (101)).

    Parameters
    ----------
    rotvec_rad : numpy.ndarray
        (3,) rotation vector (axis times angle), rad.

    Returns
    -------
    numpy.ndarray
        (4,) unit quaternion ``[w, x, y, z]``.
    """
    angle = math.sqrt(rotvec_rad[0] ** 2 + rotvec_rad[1] ** 2 + rotvec_rad[2] ** 2)
    half = 0.5 * angle
    if angle < 1e-6:
        # Taylor series of sin(a/2)/a; exact to double precision below 1e-6 rad
        scale = 0.5 - angle * angle / 48.0
        w = 1.0 - half * half / 2.0
    else:
        scale = math.sin(half) / angle
        w = math.cos(half)
    out = np.empty(4)
    out[0] = w
    out[1], out[2], out[3] = scale * rotvec_rad[0], scale * rotvec_rad[1], scale * rotvec_rad[2]
    return out


@numba.njit(cache=True)
def quat_normalize(q: FloatArray) -> FloatArray:
    """Return ``q`` scaled to unit norm with ``w >= 0``.

    Parameters
    ----------
    q : numpy.ndarray
        (4,) non-zero quaternion ``[w, x, y, z]``.

    Returns
    -------
    numpy.ndarray
        (4,) unit quaternion of the same rotation, scalar part non-negative.
    """
    norm = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    if q[0] < 0.0:
        norm = -norm
    return q / norm


@numba.njit(cache=True)
def quat_to_rotation(q: FloatArray) -> FloatArray:
    """Return the body->NED rotation matrix of a unit quaternion (Sola eq. (115)).

    Parameters
    ----------
    q : numpy.ndarray
        (4,) unit quaternion ``[w, x, y, z]``, body FRD to NED.

    Returns
    -------
    numpy.ndarray
        (3, 3) ``R`` with ``v_ned = R v_b``.
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    out = np.empty((3, 3))
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


@numba.njit(cache=True)
def quat_to_euler(q: FloatArray) -> FloatArray:
    """Return the ZYX Euler angles of a unit quaternion.

    Parameters
    ----------
    q : numpy.ndarray
        (4,) unit quaternion ``[w, x, y, z]``, body FRD to NED.

    Returns
    -------
    numpy.ndarray
        (3,) ``[phi, theta, psi]``, rad: ``theta`` in [-pi/2, pi/2], ``phi`` and ``psi``
        in (-pi, pi].
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    out = np.empty(3)
    out[0] = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    out[1] = math.asin(min(1.0, max(-1.0, 2.0 * (w * y - x * z))))
    out[2] = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return out


@numba.njit(cache=True)
def quat_from_euler(phi_rad: float, theta_rad: float, psi_rad: float) -> FloatArray:
    """Return the body->NED unit quaternion of ZYX Euler angles.

    Parameters
    ----------
    phi_rad, theta_rad, psi_rad : float
        Roll, pitch and yaw, rad.

    Returns
    -------
    numpy.ndarray
        (4,) unit quaternion ``[w, x, y, z]``, body FRD to NED.
    """
    cr, sr = math.cos(0.5 * phi_rad), math.sin(0.5 * phi_rad)
    cp, sp = math.cos(0.5 * theta_rad), math.sin(0.5 * theta_rad)
    cy, sy = math.cos(0.5 * psi_rad), math.sin(0.5 * psi_rad)
    out = np.empty(4)
    out[0] = cr * cp * cy + sr * sp * sy
    out[1] = sr * cp * cy - cr * sp * sy
    out[2] = cr * sp * cy + sr * cp * sy
    out[3] = cr * cp * sy - sr * sp * cy
    return out


@numba.njit(cache=True)
def euler_rate_matrix(phi_rad: float, theta_rad: float) -> FloatArray:
    """Return ``W`` with ``[phi', theta', psi'] = W omega_b``; also d(euler)/d(dtheta_b).

    Parameters
    ----------
    phi_rad, theta_rad : float
        Roll and pitch, rad (``|theta| < pi/2``).

    Returns
    -------
    numpy.ndarray
        (3, 3) matrix, dimensionless.
    """
    sp, cp = math.sin(phi_rad), math.cos(phi_rad)
    ct, tt = math.cos(theta_rad), math.tan(theta_rad)
    out = np.zeros((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = 1.0, sp * tt, cp * tt
    out[1, 1], out[1, 2] = cp, -sp
    out[2, 1], out[2, 2] = sp / ct, cp / ct
    return out
