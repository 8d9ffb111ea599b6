"""Covariance algebra of the Kalman filter as numba kernels: prediction, update, NIS gate.

These kernels compute what ``filterpy.kalman.predict`` and ``filterpy.kalman.update`` do
(``P = F P F^T + Q``; ``K = P H^T S^-1``, ``x = x + K y`` and the posterior covariance,
which filterpy evaluates in Joseph form and ``posterior`` as the equal ``P - K S K^T``),
compiled and with loops over the non-zero columns of ``H``.
``tests/autopilot/estimation/test_kalman.py`` checks them against filterpy on random
inputs to 1e-10 relative.

References
----------
R. Labbe, FilterPy 2.0, ``filterpy/kalman/kalman_filter.py`` (``predict``, ``update``);
Y. Bar-Shalom, X. R. Li, T. Kirubarajan, "Estimation with Applications to Tracking and
Navigation", 2001, eq. (5.2.3-5) (Joseph form), sec. 5.4.2 (NIS and the chi-square gate).
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.messages import FloatArray


@numba.njit(cache=True)
def predict(x: FloatArray, P: FloatArray, F: FloatArray,
            Q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return the prior ``(F x, F P F^T + Q)`` (as ``filterpy.kalman.predict`` with u = 0).

    Parameters
    ----------
    x : numpy.ndarray
        (n,) state.
    P : numpy.ndarray
        (n, n) covariance.
    F : numpy.ndarray
        (n, n) state transition.
    Q : numpy.ndarray
        (n, n) process noise.

    Returns
    -------
    x, P : numpy.ndarray
        Prior state (n,) and covariance (n, n).
    """
    return F @ x, F @ P @ F.T + Q


@numba.njit(cache=True)
def _matmul(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a @ b`` by loops: faster than a BLAS call for the (n, m) x (m, m) shapes here."""
    out = np.zeros((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            aik = a[i, k]
            for j in range(b.shape[1]):
                out[i, j] += aik * b[k, j]
    return out


@numba.njit(cache=True)
def innovation_covariance(P: FloatArray, H: FloatArray,
                          R: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return ``P H^T`` (n, m) and the innovation covariance ``S = H P H^T + R`` (m, m).

    Loops over the non-zero columns of ``H`` only (a measurement sees few states).
    """
    m, n = H.shape
    cols = np.empty(n, dtype=np.int64)
    n_cols = 0
    for j in range(n):
        for a in range(m):
            if H[a, j] != 0.0:
                cols[n_cols] = j
                n_cols += 1
                break
    PHt = np.zeros((n, m))
    for i in range(n):
        for a in range(m):
            acc = 0.0
            for c in range(n_cols):
                acc += P[i, cols[c]] * H[a, cols[c]]
            PHt[i, a] = acc
    S = R.copy()
    for a in range(m):
        for b in range(m):
            acc = 0.0
            for c in range(n_cols):
                acc += H[a, cols[c]] * PHt[cols[c], b]
            S[a, b] += acc
    return PHt, S


@numba.njit(cache=True)
def posterior(x: FloatArray, P: FloatArray, y: FloatArray, PHt: FloatArray, S: FloatArray,
              S_inv: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return the posterior ``(x + K y, P - K S K^T)`` with the gain ``K = P H^T S^-1``.

    For this (optimal) gain ``P - K S K^T`` equals the Joseph form
    ``(I - K H) P (I - K H)^T + K R K^T`` that filterpy evaluates; it is symmetric by
    construction and costs O(n^2 m) instead of O(n^3).

    Parameters
    ----------
    x : numpy.ndarray
        (n,) prior state.
    P : numpy.ndarray
        (n, n) prior covariance.
    y : numpy.ndarray
        (m,) innovation ``z - h(x)``.
    PHt : numpy.ndarray
        (n, m) ``P H^T``.
    S : numpy.ndarray
        (m, m) innovation covariance ``H P H^T + R``.
    S_inv : numpy.ndarray
        (m, m) its inverse.

    Returns
    -------
    x, P : numpy.ndarray
        Posterior state (n,) and covariance (n, n).

    References
    ----------
    Bar-Shalom et al. (2001), eq. (5.2.3-5), (5.2.3-15).
    """
    n, m = PHt.shape
    K = _matmul(PHt, S_inv)
    KS = _matmul(K, S)
    x_new = x.copy()
    for i in range(n):
        for a in range(m):
            x_new[i] += K[i, a] * y[a]
    P_new = np.empty_like(P)
    for i in range(n):
        for j in range(i, n):
            acc = 0.0
            for a in range(m):
                acc += KS[i, a] * K[j, a]
            P_new[i, j] = 0.5 * (P[i, j] + P[j, i]) - acc
            P_new[j, i] = P_new[i, j]
    return x_new, P_new


@numba.njit(cache=True)
def update(x: FloatArray, P: FloatArray, z: FloatArray, R: FloatArray,
           H: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return the posterior of a linear measurement ``z = H x`` (as ``filterpy.kalman.update``).

    Parameters
    ----------
    x : numpy.ndarray
        (n,) prior state.
    P : numpy.ndarray
        (n, n) prior covariance.
    z : numpy.ndarray
        (m,) measurement.
    R : numpy.ndarray
        (m, m) measurement noise.
    H : numpy.ndarray
        (m, n) measurement matrix.

    Returns
    -------
    x, P : numpy.ndarray
        Posterior state (n,) and covariance (n, n).
    """
    PHt, S = innovation_covariance(P, H, R)
    return posterior(x, P, z - H @ x, PHt, S, np.linalg.inv(S))


@numba.njit(cache=True)
def gated_error_update(P: FloatArray, y: FloatArray, R: FloatArray, H: FloatArray,
                       gate_nis: float) -> tuple[FloatArray, FloatArray, float, bool]:
    """Fuse one innovation into a zero error state unless its NIS exceeds the gate.

    Parameters
    ----------
    P : numpy.ndarray
        (n, n) prior error covariance.
    y : numpy.ndarray
        (m,) innovation ``z - h(x_nominal)``.
    R : numpy.ndarray
        (m, m) measurement noise.
    H : numpy.ndarray
        (m, n) measurement Jacobian with respect to the error state.
    gate_nis : float
        Chi-square gate on ``y^T S^-1 y`` for dimension m.

    Returns
    -------
    dx, P, nis, accepted : tuple
        Error-state estimate (n,) (zeros if rejected), posterior covariance (the prior if
        rejected), the normalised innovation squared and whether it was fused. A
        non-finite NIS counts as rejected.

    References
    ----------
    Bar-Shalom et al. (2001), sec. 5.4.2.
    """
    PHt, S = innovation_covariance(P, H, R)
    S_inv = np.linalg.inv(S)
    nis = 0.0
    for a in range(y.size):
        for b in range(y.size):
            nis += y[a] * S_inv[a, b] * y[b]
    zero = np.zeros(P.shape[0])
    if not nis <= gate_nis:
        return zero, P, nis, False
    dx, P_new = posterior(zero, P, y, PHt, S, S_inv)
    return dx, P_new, nis, True
