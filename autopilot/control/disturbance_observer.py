"""Nonlinear disturbance observers (NDO) of the outer and inner loops, eq. (7) and (10).

For a channel ``x' = F(x, .) + M`` with known part ``F`` (``f1 + g1 x2`` outer,
``f2 + g2 u`` inner) and unknown ``M``:

    M_hat = z + p(x),    z' = -L(x) z - L(x) (p(x) + F),    L = dp/dx

so that ``M_hat' = L (M - M_hat)``: for constant ``M`` the estimation error decays like
``exp(-L t)``. Per axis ``p(x) = c (x + x^3/3)`` gives ``L = c (1 + x^2)``, the paper's
``L1 = diag{2(1+alpha^2), ...}`` (c = 2) and ``L2 = diag{5(1+p^2), ...}`` (c = 5).

The paper prints eq. (7) as ``z1' = -L1 z1 - p1 (L1 + f1 + g1 x2)``; that is a misprint
of the form of eq. (10), which is what is implemented for both loops.

Discretisation: over a step ``L`` and ``F`` are frozen and the linear z-equation is
integrated exactly, ``z+ = e^{-L dt} z - (1 - e^{-L dt}) (p + F)``. The estimate is read
before the update (``M_hat_k = z_k + p(x_k)``).

References
----------
Paper eq. (7), (10); W.-H. Chen, "Disturbance observer based control for nonlinear
systems", IEEE/ASME Trans. Mechatronics 9(4), 2004.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from autopilot.control.types import FloatArray


@dataclass(frozen=True, slots=True)
class NdoState:
    """Observer internal state ``z`` ((3,), unit of the channel's rate x')."""

    z: FloatArray  #: (3,) internal state


@dataclass(frozen=True, slots=True)
class NdoOutput:
    """Disturbance estimate at the start of the step."""

    m_hat: FloatArray  #: (3,) estimate of M, unit of x'
    gain_1_s: FloatArray  #: (3,) L(x) used in the step, 1/s


@numba.njit(cache=True)
def observer_shape(x: FloatArray, c: float) -> tuple[FloatArray, FloatArray]:
    """Return ``p(x) = c (x + x^3/3)`` and ``L(x) = dp/dx = c (1 + x^2)`` per axis."""
    p = c * (x + x * x * x / 3.0)
    gain = c * (1.0 + x * x)
    return p, gain


@numba.njit(cache=True)
def ndo_kernel(
    z: FloatArray, x: FloatArray, known_rate: FloatArray, dt_s: float, c: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Read the disturbance estimate and advance the observer one step.

    Parameters
    ----------
    z : numpy.ndarray
        (3,) internal state, unit of x'.
    x : numpy.ndarray
        (3,) channel state (x1 rad or x2 rad/s).
    known_rate : numpy.ndarray
        (3,) known part F of x' (``f1 + g1 x2`` or ``f2 + g2 u``).
    dt_s : float
        Step, s.
    c : float
        Gain scale, 1/s (L = c (1 + x^2)).

    Returns
    -------
    z_new, m_hat, gain : numpy.ndarray
        (3,) each: new state, estimate at the start of the step, L(x) in 1/s.
    """
    p, gain = observer_shape(x, c)
    m_hat = z + p
    z_new = np.empty(3)
    for i in range(3):
        decay = math.exp(-gain[i] * dt_s)
        z_new[i] = decay * z[i] - (1.0 - decay) * (p[i] + known_rate[i])
    return z_new, m_hat, gain


def initial_state(x: FloatArray, c: float, m_hat0: FloatArray | None = None) -> NdoState:
    """Return the state whose estimate at ``x`` is ``m_hat0`` (default 0).

    Parameters
    ----------
    x : numpy.ndarray
        (3,) channel state at start.
    c : float
        Gain scale, 1/s.
    m_hat0 : numpy.ndarray, optional
        (3,) initial estimate, unit of x'.

    Returns
    -------
    NdoState
        ``z = m_hat0 - p(x)``.
    """
    p, _ = observer_shape(np.asarray(x, dtype=np.float64), c)
    m0 = np.zeros(3) if m_hat0 is None else np.asarray(m_hat0, dtype=np.float64)
    return NdoState(m0 - p)


def step(
    state: NdoState, x: FloatArray, known_rate: FloatArray, dt_s: float, c: float
) -> tuple[NdoState, NdoOutput]:
    """Advance one observer by ``dt_s``.

    Parameters
    ----------
    state : NdoState
        Current internal state.
    x : numpy.ndarray
        (3,) channel state.
    known_rate : numpy.ndarray
        (3,) known part of x' (model prediction with the ACTUAL input).
    dt_s : float
        Step, s.
    c : float
        Gain scale, 1/s (2 for the outer loop, 5 for the inner loop in the paper).

    Returns
    -------
    tuple
        New state and the estimate read at the start of the step.
    """
    z_new, m_hat, gain = ndo_kernel(
        state.z, np.asarray(x, dtype=np.float64), np.asarray(known_rate, dtype=np.float64), dt_s, c
    )
    return NdoState(z_new), NdoOutput(m_hat, gain)
