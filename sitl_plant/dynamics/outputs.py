"""Derived outputs of the plant state: flow angles, Euler angles, air data, load factors.

The packed ``OUT_*`` vector is for the plant package's own kernels; outside it, read
:class:`sitl_plant.messages.PlantOutputs` from :func:`sitl_plant.simulation.model.compute_outputs`.
"""

from __future__ import annotations

import numba
import numpy as np
import numpy.typing as npt

from sitl_plant.aero.tables import AeroTables, EngineTables
from sitl_plant.atmosphere.adc import atmosphere
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.params import PlantParams
from sitl_plant.dynamics.quaternion import euler_from_quaternion, rotate_body_to_ned
from sitl_plant.dynamics.rigid_body import air_data, forces_and_moments, write_derivative

FloatArray = npt.NDArray[np.float64]

#: Layout of the output vector of :func:`compute_outputs`.
OUT_ALPHA, OUT_BETA, OUT_PHI, OUT_THETA, OUT_PSI = 0, 1, 2, 3, 4
OUT_P, OUT_Q, OUT_R, OUT_AIRSPEED, OUT_ALTITUDE = 5, 6, 7, 8, 9
OUT_QBAR, OUT_MACH, OUT_RHO, OUT_P_STATIC = 10, 11, 12, 13
OUT_FX, OUT_FY, OUT_FZ = 14, 15, 16  #: specific force (aero + thrust)/m, body, m/s^2
OUT_NZ, OUT_NY = 17, 18  #: normal (-Z/mg, up positive) and lateral (Y/mg) load factors, g
N_OUTPUTS = 19


@numba.njit(cache=True, error_model="numpy")
def compute_outputs(
    x: FloatArray,
    throttle_frac: float,
    t_s: float,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
) -> FloatArray:
    """The observable quantities of a state (layout ``OUT_*``), SI and rad.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state.
    throttle_frac : float
        Throttle (only the power-rate part of the force routine uses it).
    t_s : float
        Simulated time, s.
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.

    Returns
    -------
    FloatArray
        (N_OUTPUTS,) outputs.
    """
    out = np.empty(N_OUTPUTS)
    vt, alpha, beta, rho, mach, qbar, p_static = air_data(x, params)
    phi, theta, psi = euler_from_quaternion(x[sl.QW], x[sl.QX], x[sl.QY], x[sl.QZ])
    fx, fy, fz, _, _, _, _ = forces_and_moments(x, throttle_frac, t_s, params, tables, engine)
    mg = params.mass_kg * params.gravity_m_s2
    out[OUT_ALPHA], out[OUT_BETA] = alpha, beta
    out[OUT_PHI], out[OUT_THETA], out[OUT_PSI] = phi, theta, psi
    out[OUT_P], out[OUT_Q], out[OUT_R] = x[sl.P], x[sl.Q], x[sl.R]
    out[OUT_AIRSPEED], out[OUT_ALTITUDE] = vt, -x[sl.DOWN]
    out[OUT_QBAR], out[OUT_MACH], out[OUT_RHO], out[OUT_P_STATIC] = qbar, mach, rho, p_static
    out[OUT_FX] = fx / params.mass_kg
    out[OUT_FY] = fy / params.mass_kg
    out[OUT_FZ] = fz / params.mass_kg
    out[OUT_NZ] = -fz / mg
    out[OUT_NY] = fy / mg
    return out


#: Layout of :func:`compute_sensor_truth` after the ``OUT_*`` block.
TRUTH_OMEGA_DOT = slice(N_OUTPUTS, N_OUTPUTS + 3)  #: body angular acceleration, rad/s^2
TRUTH_V_NED = slice(N_OUTPUTS + 3, N_OUTPUTS + 6)  #: inertial velocity, NED, m/s
TRUTH_TEMPERATURE = N_OUTPUTS + 6  #: ambient temperature, K
N_TRUTH = N_OUTPUTS + 7


@numba.njit(cache=True, error_model="numpy")
def compute_sensor_truth(
    x: FloatArray,
    command: FloatArray,
    t_s: float,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
) -> FloatArray:
    """Outputs plus what the sensors also need, in one call.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state.
    command : FloatArray
        (N_COMMANDS,) command in force.
    t_s : float
        Simulated time, s.
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.

    Returns
    -------
    FloatArray
        (N_TRUTH,): the ``OUT_*`` block, then ``TRUTH_OMEGA_DOT``, ``TRUTH_V_NED`` and
        ``TRUTH_TEMPERATURE``.
    """
    p, tb, en = params, tables, engine
    out = np.empty(N_TRUTH)
    out[:N_OUTPUTS] = compute_outputs(x, command[3], t_s, p, tb, en)
    dx = np.empty(sl.N_STATES)
    write_derivative(x, command, t_s, p, tb, en, dx)
    out[TRUTH_OMEGA_DOT] = dx[sl.P : sl.R + 1]
    out[TRUTH_V_NED] = rotate_body_to_ned(x[sl.QW : sl.QZ + 1], x[sl.U : sl.W + 1])
    out[TRUTH_TEMPERATURE] = atmosphere(p.atmosphere_model, -x[sl.DOWN])[3]
    return out
