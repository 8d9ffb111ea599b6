"""Quaternion helpers, body->NED, ``[w, x, y, z]``, 3-2-1 Euler angles."""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@numba.njit(cache=True, error_model="numpy")
def quaternion_from_euler(phi_rad: float, theta_rad: float, psi_rad: float) -> FloatArray:
    """Quaternion body->NED for 3-2-1 Euler angles.

    Parameters
    ----------
    phi_rad, theta_rad, psi_rad : float
        Roll, pitch, yaw, rad.

    Returns
    -------
    FloatArray
        (4,) ``[w, x, y, z]``, unit norm.
    """
    cr, sr = math.cos(0.5 * phi_rad), math.sin(0.5 * phi_rad)
    cp, sp = math.cos(0.5 * theta_rad), math.sin(0.5 * theta_rad)
    cy, sy = math.cos(0.5 * psi_rad), math.sin(0.5 * psi_rad)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


@numba.njit(cache=True, error_model="numpy")
def euler_from_quaternion(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """3-2-1 Euler angles of a body->NED quaternion.

    Parameters
    ----------
    qw, qx, qy, qz : float
        Quaternion components (unit norm).

    Returns
    -------
    tuple of float
        (phi, theta, psi), rad; psi in (-pi, pi].
    """
    phi = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy))
    s = 2.0 * (qw * qy - qz * qx)
    theta = math.asin(min(max(s, -1.0), 1.0))
    psi = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return phi, theta, psi


@numba.njit(cache=True)
def rotate_body_to_ned(q: FloatArray, v_b: FloatArray) -> FloatArray:
    """Rotate a body-FRD vector into NED with the body->NED quaternion ``[w, x, y, z]``.

    Parameters
    ----------
    q : FloatArray
        (4,) unit quaternion body->NED.
    v_b : FloatArray
        (3,) vector in body axes.

    Returns
    -------
    FloatArray
        (3,) the same vector in NED axes (v_ned = q v_b q*).
    """
    w, x, y, z = q[0], q[1], q[2], q[3]
    out = np.empty(3)
    out[0] = (
        (1 - 2 * (y * y + z * z)) * v_b[0]
        + 2 * (x * y - w * z) * v_b[1]
        + 2 * (x * z + w * y) * v_b[2]
    )
    out[1] = (
        2 * (x * y + w * z) * v_b[0]
        + (1 - 2 * (x * x + z * z)) * v_b[1]
        + 2 * (y * z - w * x) * v_b[2]
    )
    out[2] = (
        2 * (x * z - w * y) * v_b[0]
        + 2 * (y * z + w * x) * v_b[1]
        + (1 - 2 * (x * x + y * y)) * v_b[2]
    )
    return out
