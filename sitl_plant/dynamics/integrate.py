"""Fixed-step fourth-order Runge-Kutta integration of the plant state.

The command is held constant over a step (zero-order hold). The attitude quaternion is
renormalised after every step, which keeps the state singularity-free and unit-norm.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
import numpy.typing as npt

from sitl_plant.aero.tables import AeroTables, EngineTables
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.envelope import in_envelope
from sitl_plant.dynamics.packing import unpack_engine, unpack_params, unpack_tables
from sitl_plant.dynamics.params import PlantParams
from sitl_plant.dynamics.rigid_body import write_derivative

FloatArray = npt.NDArray[np.float64]


class Airframe(NamedTuple):
    """What the equations of motion read besides the state and the command."""

    params: PlantParams  #: mass, inertia, geometry and limits
    tables: AeroTables  #: aerodynamic coefficient tables
    engine: EngineTables  #: thrust tables


@numba.njit(cache=True, error_model="numpy")
def rk4_advance(
    x: FloatArray,
    command: FloatArray,
    t0_s: float,
    dt_s: float,
    n_steps: int,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
) -> FloatArray:
    """``n_steps`` RK4 steps under one held command; the quaternion is renormalised each step.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state at ``t0_s`` (not modified).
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
        (N_STATES,) state at ``t0_s + n_steps dt_s`` (a new array).
    """
    y = x.copy()
    airframe = Airframe(params, tables, engine)
    rk4_advance_into(y, command, t0_s, dt_s, n_steps, airframe, np.empty((5, x.shape[0])))
    return y


@numba.njit(cache=True, error_model="numpy")
def rk4_advance_into(
    y: FloatArray,
    command: FloatArray,
    t0_s: float,
    dt_s: float,
    n_steps: int,
    airframe: Airframe,
    work: FloatArray,
) -> None:
    """:func:`rk4_advance` in place: ``y`` is advanced, ``work`` is the stages' scratch.

    A compiled loop that advances the plant every frame passes the same scratch each time
    and allocates nothing.

    Parameters
    ----------
    y : FloatArray
        (N_STATES,) packed state at ``t0_s``, overwritten with the state reached.
    command : FloatArray
        (N_COMMANDS,) command held over all steps.
    t0_s, dt_s : float
        Start time and step length, s.
    n_steps : int
        Number of steps (>= 0).
    airframe : Airframe
        Plant parameters, aerodynamic and thrust tables.
    work : FloatArray
        (5, N_STATES) scratch: the stage state and the four slopes.
    """
    n = y.shape[0]
    params, tables, engine = airframe
    xt, k1, k2, k3, k4 = work[0], work[1], work[2], work[3], work[4]
    half, sixth = 0.5 * dt_s, dt_s / 6.0
    for step in range(n_steps):
        t = t0_s + step * dt_s
        write_derivative(y, command, t, params, tables, engine, k1)
        for i in range(n):
            xt[i] = y[i] + half * k1[i]
        write_derivative(xt, command, t + half, params, tables, engine, k2)
        for i in range(n):
            xt[i] = y[i] + half * k2[i]
        write_derivative(xt, command, t + half, params, tables, engine, k3)
        for i in range(n):
            xt[i] = y[i] + dt_s * k3[i]
        write_derivative(xt, command, t + dt_s, params, tables, engine, k4)
        for i in range(n):
            y[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        norm = math.sqrt(y[sl.QW] ** 2 + y[sl.QX] ** 2 + y[sl.QY] ** 2 + y[sl.QZ] ** 2)
        for i in range(sl.QW, sl.QZ + 1):
            y[i] /= norm


@numba.njit(cache=True, error_model="numpy")
def inside_tables(y: FloatArray) -> bool:
    """Whether the state's alpha and beta are inside the aerodynamic tables.

    Parameters
    ----------
    y : FloatArray
        (N_STATES,) packed state.

    Returns
    -------
    bool
        :func:`sitl_plant.dynamics.envelope.in_envelope` of its alpha and beta.
    """
    vt = math.sqrt(y[sl.U] ** 2 + y[sl.V] ** 2 + y[sl.W] ** 2)
    return in_envelope(math.atan2(y[sl.W], y[sl.U]), math.asin(y[sl.V] / vt))


@numba.njit(cache=True, error_model="numpy")
def advance_packed(
    x: FloatArray,
    command: FloatArray,
    t0_s: float,
    dt_s: float,
    n_steps: int,
    params: FloatArray,
    tables: FloatArray,
    engine: FloatArray,
) -> tuple[FloatArray, bool]:
    """:func:`rk4_advance` on packed parameters, plus the envelope check (the per-step entry).

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state at ``t0_s`` (not modified).
    command : FloatArray
        (N_COMMANDS,) command held over all steps.
    t0_s, dt_s : float
        Start time and step length, s.
    n_steps : int
        Number of steps (>= 0).
    params, tables, engine : FloatArray
        Outputs of :mod:`sitl_plant.dynamics.packing` for the plant's records.

    Returns
    -------
    tuple
        (state at ``t0_s + n_steps dt_s``, whether alpha and beta are inside the tables).
    """
    y = rk4_advance(
        x,
        command,
        t0_s,
        dt_s,
        n_steps,
        unpack_params(params),
        unpack_tables(tables),
        unpack_engine(engine),
    )
    return y, inside_tables(y)
