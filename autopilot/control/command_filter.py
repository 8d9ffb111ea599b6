"""Second-order command filter giving y_c, y_c' and y_c'' from the target y_d.

Per axis ``y_c / y_d = wn^2 / (s^2 + 2 zeta wn s + wn^2)`` (paper §4, wn = 4 rad/s,
zeta = 0.8). The 2-state system ``x = [y_c, y_c']`` is discretised exactly for a
zero-order-hold input: ``x+ = Phi x + Gamma y_d`` with ``Phi = expm(A dt)`` in closed
form (underdamped, 0 < zeta < 1) and ``Gamma = [1 - Phi11, -Phi21]`` (the step response
from rest). y_c'' is the continuous right-hand side at the new state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from autopilot.control.types import CommandFilterGains, FloatArray


@dataclass(frozen=True, slots=True)
class CommandFilterState:
    """Filter state (all (3,) arrays over alpha, beta, phi)."""

    y_c_rad: FloatArray  #: filtered command, rad
    y_c_dot_rad_s: FloatArray  #: its rate, rad/s


@dataclass(frozen=True, slots=True)
class CommandFilterOutput:
    """Filtered command and its first two derivatives ((3,) arrays)."""

    y_c_rad: FloatArray  #: rad
    y_c_dot_rad_s: FloatArray  #: rad/s
    y_c_ddot_rad_s2: FloatArray  #: rad/s^2


@numba.njit(cache=True)
def transition_matrix(wn: float, zeta: float, dt_s: float) -> tuple[float, float, float, float]:
    """Return ``Phi = expm(A dt)`` of ``A = [[0, 1], [-wn^2, -2 zeta wn]]`` as 4 scalars.

    Parameters
    ----------
    wn : float
        Natural frequency, rad/s.
    zeta : float
        Damping ratio, 0 < zeta < 1.
    dt_s : float
        Step, s.

    Returns
    -------
    tuple of float
        ``Phi11, Phi12 (s), Phi21 (1/s), Phi22``.
    """
    sigma = zeta * wn
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    decay = math.exp(-sigma * dt_s)
    c, s = math.cos(wd * dt_s), math.sin(wd * dt_s)
    return (
        decay * (c + sigma / wd * s),
        decay * s / wd,
        -decay * wn * wn / wd * s,
        decay * (c - sigma / wd * s),
    )


@numba.njit(cache=True)
def command_filter_kernel(
    y: FloatArray, ydot: FloatArray, y_d: FloatArray, dt_s: float, wn: float, zeta: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Advance the filter one step with ``y_d`` held over it.

    Parameters
    ----------
    y, ydot : numpy.ndarray
        (3,) filter state, rad and rad/s.
    y_d : numpy.ndarray
        (3,) target, rad, held constant over the step.
    dt_s : float
        Step, s.
    wn, zeta : float
        Natural frequency (rad/s) and damping ratio.

    Returns
    -------
    y_new, ydot_new, yddot_new : numpy.ndarray
        (3,) each: rad, rad/s, rad/s^2.
    """
    p11, p12, p21, p22 = transition_matrix(wn, zeta, dt_s)
    y_new, yd_new, ydd_new = np.empty(3), np.empty(3), np.empty(3)
    for i in range(3):
        y_new[i] = p11 * y[i] + p12 * ydot[i] + (1.0 - p11) * y_d[i]
        yd_new[i] = p21 * y[i] + p22 * ydot[i] - p21 * y_d[i]
        ydd_new[i] = wn * wn * (y_d[i] - y_new[i]) - 2.0 * zeta * wn * yd_new[i]
    return y_new, yd_new, ydd_new


def step(
    state: CommandFilterState, y_d_rad: FloatArray, dt_s: float, gains: CommandFilterGains
) -> tuple[CommandFilterState, CommandFilterOutput]:
    """Advance the command filter by ``dt_s``.

    Parameters
    ----------
    state : CommandFilterState
        Current filter state.
    y_d_rad : numpy.ndarray
        (3,) target ``[alpha, beta, phi]``, rad.
    dt_s : float
        Step, s.
    gains : CommandFilterGains
        Natural frequency and damping.

    Returns
    -------
    tuple
        New state and the filtered command with its derivatives.
    """
    y, yd, ydd = command_filter_kernel(
        state.y_c_rad,
        state.y_c_dot_rad_s,
        np.asarray(y_d_rad, dtype=np.float64),
        dt_s,
        gains.natural_frequency_rad_s,
        gains.damping_ratio,
    )
    return CommandFilterState(y, yd), CommandFilterOutput(y, yd, ydd)
