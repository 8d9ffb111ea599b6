"""The F-16's state derivative: actuators, air data, aerodynamics, engine, rigid body.

:func:`state_derivative` reads top to bottom as the physics of one instant. It is a pure
numba kernel on the packed state of :mod:`sitl_plant.dynamics.state_layout`.

References
----------
Stevens & Lewis, Sec. 3.4-3.5 (force, moment, kinematic and navigation equations, with
the engine's angular momentum), written for a quaternion attitude state in SI.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
import numpy.typing as npt

from sitl_plant.actuators.servo import servo_rate_rad_s
from sitl_plant.aero.coefficients import compute_aero_coefficients
from sitl_plant.aero.tables import AeroTables, EngineTables
from sitl_plant.atmosphere.adc import atmosphere
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.params import PlantParams
from sitl_plant.engine.thrust import power_rate_pct_s, throttle_gearing_pct, thrust_n

FloatArray = npt.NDArray[np.float64]


class AirData(NamedTuple):
    """What :func:`air_data` gives of a state."""

    vt_m_s: float  #: true airspeed, m/s
    alpha_rad: float  #: angle of attack, rad
    beta_rad: float  #: sideslip, rad
    rho_kg_m3: float  #: air density, kg/m^3
    mach: float  #: Mach number
    qbar_pa: float  #: dynamic pressure, Pa
    p_static_pa: float  #: static pressure, Pa


class ForcesMoments(NamedTuple):
    """What :func:`forces_and_moments` gives of a state."""

    fx_n: float  #: body-axis force, N
    fy_n: float  #: body-axis side force, N
    fz_n: float  #: body-axis normal force, N
    l_nm: float  #: rolling moment, N m
    m_nm: float  #: pitching moment, N m
    n_nm: float  #: yawing moment, N m
    power_rate: float  #: engine power-level rate, percent/s


@numba.njit(cache=True, error_model="numpy", inline="always")
def uncertainty_scale(params: PlantParams, t_s: float) -> float:
    """Factor on every aerodynamic coefficient: 1 + A sin(w t) when switched on, else 1.

    Parameters
    ----------
    params : PlantParams
        Plant parameters (switch, amplitude, frequency).
    t_s : float
        Simulated time, s.

    Returns
    -------
    float
        Coefficient scale factor.
    """
    if params.coefficient_scaling:
        return 1.0 + params.coefficient_amplitude * math.sin(params.coefficient_omega_rad_s * t_s)
    return 1.0


@numba.njit(cache=True, error_model="numpy", inline="always")
def disturbance_moments_nm(params: PlantParams, t_s: float) -> tuple[float, float, float]:
    """External moment disturbance d(t) on roll, pitch, yaw, N m (zero when switched off).

    Parameters
    ----------
    params : PlantParams
        Plant parameters (switch, amplitudes, frequency).
    t_s : float
        Simulated time, s.

    Returns
    -------
    tuple of float
        (L, M, N) disturbance, N m, body axes.
    """
    if not params.moment_disturbance:
        return 0.0, 0.0, 0.0
    s = math.sin(params.disturbance_omega_rad_s * t_s)
    return (
        params.disturbance_roll_nm * s,
        params.disturbance_pitch_nm * s,
        params.disturbance_yaw_nm * s,
    )


@numba.njit(cache=True, error_model="numpy", inline="always")
def air_data(x: FloatArray, params: PlantParams) -> AirData:
    """Airspeed, flow angles and atmosphere at the current state (still air).

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state.
    params : PlantParams
        Plant parameters (atmosphere selector).

    Returns
    -------
    tuple of float
        (V m/s, alpha rad, beta rad, density kg/m^3, Mach, dynamic pressure Pa,
        static pressure Pa).
    """
    u, v, w = x[sl.U], x[sl.V], x[sl.W]
    vt = math.sqrt(u * u + v * v + w * w)
    alpha = math.atan2(w, u)
    beta = math.asin(v / vt) if vt > 0.0 else 0.0
    rho, sound, p_static, _ = atmosphere(params.atmosphere_model, -x[sl.DOWN])
    return AirData(vt, alpha, beta, rho, vt / sound, 0.5 * rho * vt * vt, p_static)


@numba.njit(cache=True, error_model="numpy", inline="always")
def forces_and_moments(
    x: FloatArray,
    throttle_frac: float,
    t_s: float,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
) -> ForcesMoments:
    """Body-axis aerodynamic + thrust force and moment (N, N m) and power-level rate.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state.
    throttle_frac : float
        Throttle command, 0-1.
    t_s : float
        Simulated time, s (drives the uncertainty models).
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.

    Returns
    -------
    tuple of float
        (X, Y, Z, L, M, N, d(power)/dt): forces N, moments N m about the c.g. (body FRD),
        power rate percent/s.
    """
    vt, alpha, beta, _, mach, qbar, _ = air_data(x, params)
    half_v = 0.5 / vt
    rates_hat = (
        x[sl.P] * params.b_m * half_v,
        x[sl.Q] * params.cbar_m * half_v,
        x[sl.R] * params.b_m * half_v,
    )
    surfaces = (x[sl.ELEVATOR], x[sl.AILERON], x[sl.RUDDER])
    cx, cy, cz, cl, cm, cn = compute_aero_coefficients(
        tables, alpha, beta, surfaces, rates_hat, params.xcg_frac_cbar, params.cbar_m / params.b_m
    )
    k = uncertainty_scale(params, t_s)
    qs = qbar * params.s_m2 * k
    d_l, d_m, d_n = disturbance_moments_nm(params, t_s)
    power = x[sl.POWER]
    thrust = thrust_n(engine, power, -x[sl.DOWN], mach)
    if not math.isnan(params.fixed_thrust_n) and t_s >= params.fixed_thrust_from_s:
        thrust = params.fixed_thrust_n  # the engine still runs; its thrust is not flown
    power_dot = power_rate_pct_s(power, throttle_gearing_pct(throttle_frac))
    return ForcesMoments(
        qs * cx + thrust,
        qs * cy,
        qs * cz,
        qs * params.b_m * cl + d_l,
        qs * params.cbar_m * cm + d_m,
        qs * params.b_m * cn + d_n,
        power_dot,
    )


@numba.njit(cache=True, error_model="numpy")
def state_derivative(
    x: FloatArray,
    command: FloatArray,
    t_s: float,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
) -> FloatArray:
    """Time derivative of the packed plant state (a new array; see :func:`write_derivative`).

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state.
    command : FloatArray
        (N_COMMANDS,) elevator, aileron, rudder commands (rad) and throttle (0-1).
    t_s : float
        Simulated time, s.
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.

    Returns
    -------
    FloatArray
        (N_STATES,) dx/dt.
    """
    dx = np.empty(sl.N_STATES)
    write_derivative(x, command, t_s, params, tables, engine, dx)
    return dx


@numba.njit(cache=True, error_model="numpy", inline="always")
def write_derivative(
    x: FloatArray,
    command: FloatArray,
    t_s: float,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
    dx: FloatArray,
) -> None:
    """Time derivative of the packed plant state, written into ``dx``.

    ``dx`` is the integrator's scratch array, so the hot loop allocates nothing.

    Parameters
    ----------
    x : FloatArray
        (N_STATES,) packed state, layout :mod:`sitl_plant.dynamics.state_layout`.
    command : FloatArray
        (N_COMMANDS,) elevator, aileron, rudder commands (rad) and throttle (0-1).
    t_s : float
        Simulated time, s.
    params : PlantParams
        Plant parameters.
    tables, engine : AeroTables, EngineTables
        Aerodynamic and thrust tables.
    dx : FloatArray
        (N_STATES,) output, dx/dt.
    """
    bw = params.actuator_bandwidth_rad_s
    dx[sl.ELEVATOR] = servo_rate_rad_s(
        command[sl.CMD_ELEVATOR],
        x[sl.ELEVATOR],
        params.elevator_limit_rad,
        params.elevator_rate_rad_s,
        bw,
    )
    dx[sl.AILERON] = servo_rate_rad_s(
        command[sl.CMD_AILERON],
        x[sl.AILERON],
        params.aileron_limit_rad,
        params.aileron_rate_rad_s,
        bw,
    )
    dx[sl.RUDDER] = servo_rate_rad_s(
        command[sl.CMD_RUDDER], x[sl.RUDDER], params.rudder_limit_rad, params.rudder_rate_rad_s, bw
    )

    fx, fy, fz, m_l, m_m, m_n, dx[sl.POWER] = forces_and_moments(
        x, command[sl.CMD_THROTTLE], t_s, params, tables, engine
    )

    qw, qx, qy, qz = x[sl.QW], x[sl.QX], x[sl.QY], x[sl.QZ]
    u, v, w = x[sl.U], x[sl.V], x[sl.W]
    p, q, r = x[sl.P], x[sl.Q], x[sl.R]
    # Third row of the body->NED rotation: the down axis in body coordinates.
    d_x, d_y, d_z = 2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)
    g = params.gravity_m_s2
    inv_m = 1.0 / params.mass_kg
    dx[sl.U] = r * v - q * w + g * d_x + fx * inv_m
    dx[sl.V] = p * w - r * u + g * d_y + fy * inv_m
    dx[sl.W] = q * u - p * v + g * d_z + fz * inv_m

    h_e = params.engine_momentum_kg_m2_s
    c1, c2, c3, c4, c5 = params.c1, params.c2, params.c3, params.c4, params.c5
    c6, c7, c8, c9 = params.c6, params.c7, params.c8, params.c9
    dx[sl.P] = (c1 * r + c2 * p + c4 * h_e) * q + c3 * m_l + c4 * m_n
    dx[sl.Q] = (c5 * p - c7 * h_e) * r + c6 * (r * r - p * p) + c7 * m_m
    dx[sl.R] = (c8 * p - c2 * r + c9 * h_e) * q + c4 * m_l + c9 * m_n

    dx[sl.QW] = 0.5 * (-qx * p - qy * q - qz * r)
    dx[sl.QX] = 0.5 * (qw * p + qy * r - qz * q)
    dx[sl.QY] = 0.5 * (qw * q + qz * p - qx * r)
    dx[sl.QZ] = 0.5 * (qw * r + qx * q - qy * p)

    dx[sl.NORTH] = (
        (1 - 2 * (qy * qy + qz * qz)) * u
        + 2 * (qx * qy - qw * qz) * v
        + 2 * (qx * qz + qw * qy) * w
    )
    dx[sl.EAST] = (
        2 * (qx * qy + qw * qz) * u
        + (1 - 2 * (qx * qx + qz * qz)) * v
        + 2 * (qy * qz - qw * qx) * w
    )
    dx[sl.DOWN] = d_x * u + d_y * v + d_z * w
