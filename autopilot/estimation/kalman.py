"""Covariance algebra of the Kalman filter as numba kernels: prediction, update, NIS gate.

These kernels compute what ``filterpy.kalman.predict`` and ``filterpy.kalman.update`` do
(``P = F P F^T + Q``; ``K = P H^T S^-1``, ``x = x + K y`` and the posterior covariance,
which filterpy evaluates in Joseph form), compiled, with loops over the non-zeros of ``F``
and ``H``, and the update as sequential scalar updates (every ``R`` here is diagonal).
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
import numpy.typing as npt

from autopilot.messages import FloatArray

IntArray = npt.NDArray[np.int64]


@numba.njit(cache=True)
def _row_patterns(M: FloatArray) -> tuple[IntArray, IntArray]:
    """Column indices of the non-zeros of each row of ``M``: (n, n) indices, (n,) counts."""
    n_rows, n_cols = M.shape
    cols = np.empty((n_rows, n_cols), dtype=np.int64)
    counts = np.zeros(n_rows, dtype=np.int64)
    for i in range(n_rows):
        for k in range(n_cols):
            if M[i, k] != 0.0:
                cols[i, counts[i]] = k
                counts[i] += 1
    return cols, counts


@numba.njit(cache=True)
def predict(
    x: FloatArray, P: FloatArray, F: FloatArray, Q: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Return the prior ``(F x, F P F^T + Q)`` (as ``filterpy.kalman.predict`` with u = 0).

    Loops over the non-zeros of ``F`` only (the error-state transition is the identity
    plus a few blocks), as ``F (F P)^T``: ``P`` and ``Q`` must be symmetric; the result
    is symmetrised, so exactly symmetric.

    Parameters
    ----------
    x : numpy.ndarray
        (n,) state.
    P : numpy.ndarray
        (n, n) covariance, symmetric.
    F : numpy.ndarray
        (n, n) state transition.
    Q : numpy.ndarray
        (n, n) process noise, symmetric.

    Returns
    -------
    x, P : numpy.ndarray
        Prior state (n,) and covariance (n, n).
    """
    n = P.shape[0]
    cols, counts = _row_patterns(F)
    x_new = np.zeros(n)
    for i in range(n):
        for c in range(counts[i]):
            x_new[i] += F[i, cols[i, c]] * x[cols[i, c]]
    FP = _sparse_rows_times(F, cols, counts, P)
    # P symmetric: F P F^T = F (F P)^T
    P_new = _sparse_rows_times(F, cols, counts, FP.T.copy())
    for i in range(n):
        for j in range(i, n):
            m = 0.5 * (P_new[i, j] + P_new[j, i]) + 0.5 * (Q[i, j] + Q[j, i])
            P_new[i, j] = m
            P_new[j, i] = m
    return x_new, P_new


@numba.njit(cache=True)
def _sparse_rows_times(
    F: FloatArray, cols: IntArray, counts: IntArray, M: FloatArray
) -> FloatArray:
    """``F @ M`` with ``F``'s non-zeros given per row (``_row_patterns``)."""
    n_rows, n = F.shape[0], M.shape[1]
    out = np.zeros((n_rows, n))
    for i in range(n_rows):
        for c in range(counts[i]):
            k = cols[i, c]
            f = F[i, k]
            for j in range(n):
                out[i, j] += f * M[k, j]
    return out


@numba.njit(cache=True)
def _nonzero_columns(H: FloatArray) -> tuple[IntArray, int]:
    """Indices of the columns of ``H`` with a non-zero (a measurement sees few states)."""
    m, n = H.shape
    cols = np.empty(n, dtype=np.int64)
    n_cols = 0
    for j in range(n):
        for a in range(m):
            if H[a, j] != 0.0:
                cols[n_cols] = j
                n_cols += 1
                break
    return cols, n_cols


@numba.njit(cache=True)
def update(
    x: FloatArray, P: FloatArray, z: FloatArray, r_diag: FloatArray, H: FloatArray, gate_nis: float
) -> tuple[FloatArray, FloatArray, float, bool]:
    """Return the posterior of ``z = H x + v``, ``v ~ N(0, diag(r))``, unless it is gated out.

    The components are processed one after the other as scalar updates, each against the
    state and covariance the previous ones left; for a linear measurement with diagonal
    ``R`` this is the batch update that ``filterpy.kalman.update`` computes (no matrix
    inverse, O(m n^2)). The scalar normalised innovations add up to the batch NIS
    ``y^T S^-1 y`` (``S = H P H^T + R``, ``y = z - H x``), which is gated.

    Parameters
    ----------
    x : numpy.ndarray
        (n,) prior state.
    P : numpy.ndarray
        (n, n) prior covariance, symmetric.
    z : numpy.ndarray
        (m,) measurement.
    r_diag : numpy.ndarray
        (m,) measurement-noise variances (> 0).
    H : numpy.ndarray
        (m, n) measurement matrix.
    gate_nis : float
        Gate on the NIS (``inf``: no gate).

    Returns
    -------
    x, P, nis, accepted : tuple
        Posterior state (n,) and covariance (n, n) (symmetrised), or the prior ones if the
        NIS is above the gate or not finite; the NIS; whether the update was applied.

    References
    ----------
    Bar-Shalom et al. (2001), sec. 5.2.3 (update), 5.4.2 (NIS); P. S. Maybeck,
    "Stochastic Models, Estimation and Control", vol. 1, 1979, sec. 7.4 (sequential
    processing of uncorrelated measurement components).
    """
    m, n = H.shape
    cols, n_cols = _nonzero_columns(H)
    x_new, P_new = x.copy(), P.copy()
    PHt = np.empty(n)
    nis = 0.0
    for a in range(m):
        innovation = z[a]
        for c in range(n_cols):
            innovation -= H[a, cols[c]] * x_new[cols[c]]
        for i in range(n):
            acc = 0.0
            for c in range(n_cols):
                acc += P_new[i, cols[c]] * H[a, cols[c]]
            PHt[i] = acc
        s = r_diag[a]
        for c in range(n_cols):
            s += H[a, cols[c]] * PHt[cols[c]]
        nis += innovation * innovation / s
        for i in range(n):
            k = PHt[i] / s
            x_new[i] += k * innovation
            for j in range(n):
                P_new[i, j] -= k * PHt[j]
    if not nis <= gate_nis:
        return x, P, nis, False
    for i in range(n):
        for j in range(i + 1, n):
            v = 0.5 * (P_new[i, j] + P_new[j, i])
            P_new[i, j] = v
            P_new[j, i] = v
    return x_new, P_new, nis, True
