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

import numba
import numpy as np

from autopilot.control.layout import FloatArray, state_record


@numba.njit(cache=True)
def observer_shape(x: FloatArray, c: float) -> tuple[FloatArray, FloatArray]:
    """Return ``p(x) = c (x + x^3/3)`` and ``L(x) = dp/dx = c (1 + x^2)`` per axis.

    Parameters
    ----------
    x : numpy.ndarray
        (3,) channel state (x1 rad or x2 rad/s).
    c : float
        Gain scale, 1/s.

    Returns
    -------
    p, gain : numpy.ndarray
        (3,) ``p(x)`` (unit of x per second) and (3,) diagonal of ``L(x)``, 1/s.
    """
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
    z_new, m_hat, gain = np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        p_i = c * (x[i] + x[i] * x[i] * x[i] / 3.0)  # observer_shape, one axis
        gain[i] = c * (1.0 + x[i] * x[i])
        m_hat[i] = z[i] + p_i
        decay = math.exp(-gain[i] * dt_s)
        z_new[i] = decay * z[i] - (1.0 - decay) * (p_i + known_rate[i])
    return z_new, m_hat, gain


#: The one signature :func:`retune_observers` is compiled for, eagerly at import: a call
#: from Python with any other types is refused instead of compiling in flight.
RETUNE_SIGNATURE = (
    "float64[::1](float64[::1], float64[::1], float64[::1], float64, float64, float64, float64)"
)


@numba.njit(RETUNE_SIGNATURE, cache=True)
def retune_observers(
    controller: FloatArray,
    x1: FloatArray,
    x2: FloatArray,
    c1_old: float,
    c1_new: float,
    c2_old: float,
    c2_new: float,
) -> FloatArray:
    """The controller state for flying on with new observer gain scales (bumpless).

    Each observer reads ``M_hat = z + p(x)`` with ``p = c (x + x^3/3)``, so a new gain
    scale ``c`` would move the estimate at once by ``(c_new - c_old)(x + x^3/3)``. Shifting
    ``z`` by ``p_old(x) - p_new(x)`` keeps ``M_hat`` where it was at the state ``x`` of the
    last control input; from there the observer converges at its new rate. An observer
    whose scale is unchanged, or whose ``x`` is not finite (no input to hold the estimate
    at), is left as it is.

    Parameters
    ----------
    controller : numpy.ndarray
        Controller state vector (``layout.ControlState``), not modified.
    x1, x2 : numpy.ndarray
        (3,) the last input's [alpha, beta, phi] (rad) and [p, q, r] (rad/s).
    c1_old, c1_new, c2_old, c2_new : float
        Outer and inner gain scales before and after, 1/s.

    Returns
    -------
    numpy.ndarray
        The new controller state vector (a copy).
    """
    new = controller.copy()
    old, shifted = state_record(controller), state_record(new)
    if c1_old != c1_new and np.isfinite(x1).all():
        p_old, _ = observer_shape(x1, c1_old)
        p_new, _ = observer_shape(x1, c1_new)
        shifted.z1[:] = old.z1 + (p_old - p_new)
    if c2_old != c2_new and np.isfinite(x2).all():
        p_old, _ = observer_shape(x2, c2_old)
        p_new, _ = observer_shape(x2, c2_new)
        shifted.z2[:] = old.z2 + (p_old - p_new)
    return new
