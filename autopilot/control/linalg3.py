"""Closed-form 3x3 linear algebra for the compiled controller kernels.

A LAPACK call from numba costs about a microsecond; the adjugate formula costs tens of
nanoseconds, which matters at a 20 us step budget.
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.control.layout import FloatArray


@numba.njit(cache=True)
def invert3(m: FloatArray) -> FloatArray:
    """Return the inverse of a 3x3 matrix by its adjugate.

    Parameters
    ----------
    m : numpy.ndarray
        (3, 3) matrix, any unit.

    Returns
    -------
    numpy.ndarray
        (3, 3) inverse (inverse unit). Entries are inf/NaN if ``m`` is singular; the
        caller checks finiteness.
    """
    inv = np.empty((3, 3))
    inv[0, 0] = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    inv[0, 1] = m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]
    inv[0, 2] = m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]
    inv[1, 0] = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    inv[1, 1] = m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]
    inv[1, 2] = m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]
    inv[2, 0] = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    inv[2, 1] = m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]
    inv[2, 2] = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    det = m[0, 0] * inv[0, 0] + m[0, 1] * inv[1, 0] + m[0, 2] * inv[2, 0]
    for r in range(3):
        for c in range(3):
            inv[r, c] = inv[r, c] / det
    return inv


@numba.njit(cache=True)
def matvec3(m: FloatArray, v: FloatArray) -> FloatArray:
    """Return ``m @ v`` for a (3, 3) matrix and a (3,) vector.

    Parameters
    ----------
    m : FloatArray
        (3, 3) matrix.
    v : FloatArray
        (3,) vector.

    Returns
    -------
    FloatArray
        (3,) product, in the unit of ``m`` times that of ``v``.
    """
    out = np.empty(3)
    for i in range(3):
        out[i] = m[i, 0] * v[0] + m[i, 1] * v[1] + m[i, 2] * v[2]
    return out


@numba.njit(cache=True)
def matmul3(a: FloatArray, b: FloatArray) -> FloatArray:
    """Return ``a @ b`` for two (3, 3) matrices (no BLAS call).

    Parameters
    ----------
    a, b : FloatArray
        (3, 3) matrices.

    Returns
    -------
    FloatArray
        (3, 3) product, in the unit of ``a`` times that of ``b``.
    """
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out
