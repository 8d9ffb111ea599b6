"""Fixed-step fourth-order Runge-Kutta integration of the plant state.

The command is held constant over a step (zero-order hold). The attitude quaternion is
renormalised after every step, which keeps the state singularity-free and unit-norm.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

from sitl_plant.aero.tables import AeroTables, EngineTables
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.params import PlantParams
from sitl_plant.dynamics.rigid_body import state_derivative

FloatArray = npt.NDArray[np.float64]


@numba.njit(cache=True)
def rk4_step(x: FloatArray, command: FloatArray, t_s: float, dt_s: float, params: PlantParams,
             tables: AeroTables, engine: EngineTables) -> FloatArray:
    """One RK4 step of length ``dt_s`` from time ``t_s``.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state at ``t_s``.
    command : FloatArray
        (N_COMMANDS,) command held over the step.
    t_s, dt_s : float
        Start time and step length, s.
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.

    Returns
    -------
    FloatArray
        (N_STATES,) state at ``t_s + dt_s`` (a new array).
    """
    k1 = state_derivative(x, command, t_s, params, tables, engine)
    k2 = state_derivative(x + 0.5 * dt_s * k1, command, t_s + 0.5 * dt_s, params, tables, engine)
    k3 = state_derivative(x + 0.5 * dt_s * k2, command, t_s + 0.5 * dt_s, params, tables, engine)
    k4 = state_derivative(x + dt_s * k3, command, t_s + dt_s, params, tables, engine)
    x_next = x + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    norm = math.sqrt(x_next[sl.QW] ** 2 + x_next[sl.QX] ** 2 + x_next[sl.QY] ** 2
                     + x_next[sl.QZ] ** 2)
    for i in range(sl.QW, sl.QZ + 1):
        x_next[i] /= norm
    return x_next


@numba.njit(cache=True)
def rk4_advance(x: FloatArray, command: FloatArray, t0_s: float, dt_s: float, n_steps: int,
                params: PlantParams, tables: AeroTables,
                engine: EngineTables) -> FloatArray:
    """``n_steps`` RK4 steps under one held command.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state at ``t0_s``.
    command : FloatArray
        (N_COMMANDS,) command held over all steps.
    t0_s, dt_s : float
        Start time and step length, s.
    n_steps : int
        Number of steps (>= 0).
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.

    Returns
    -------
    FloatArray
        (N_STATES,) state at ``t0_s + n_steps dt_s``.
    """
    for k in range(n_steps):
        x = rk4_step(x, command, t0_s + k * dt_s, dt_s, params, tables, engine)
    return x
