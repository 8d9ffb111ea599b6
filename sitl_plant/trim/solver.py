"""Trim of the F-16: straight and level, coordinated turns, steady pull-ups.

The unknowns are throttle, the three surfaces, alpha and beta. Bank and pitch follow from
the turn-coordination and rate-of-climb constraints, and the body rates from the turn or
pull-up rate, exactly as Stevens & Lewis Sec. 3.6 sets the problem. The residual is the
vector (dV/dt m/s^2, d(alpha)/dt rad/s, d(beta)/dt rad/s, dp/dt, dq/dt, dr/dt rad/s^2),
driven to zero by scipy's bounded least squares.

References
----------
Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., Sec. 3.6, eqs. (3.6-3)
(rate-of-climb constraint) and (3.6-5) (turn coordination).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.rigid_body import air_data, state_derivative
from sitl_plant.engine.thrust import throttle_gearing_pct, thrust_n
from sitl_plant.messages import ActuatorCommand, PlantState
from sitl_plant.simulation.model import FlightCondition, PlantModel, state_from_condition

#: Below this residual norm a trim is accepted.
TRIM_TOLERANCE = 1e-7


class TrimError(RuntimeError):
    """No trim exists (or was found) for the request; says how close it got."""


@dataclass(frozen=True, slots=True)
class TrimRequest:
    """The flight condition to trim for."""

    airspeed_m_s: float  #: true airspeed, m/s, > 0
    altitude_m: float  #: altitude, m
    turn_rate_rad_s: float = 0.0  #: heading rate of a coordinated turn, rad/s
    pull_up_rate_rad_s: float = 0.0  #: pitch rate of a wings-level pull-up, rad/s
    flight_path_rad: float = 0.0  #: flight-path angle gamma, rad
    heading_rad: float = 0.0  #: initial heading psi, rad


@dataclass(frozen=True, slots=True)
class TrimResult:
    """A trimmed condition, the command that holds it, and how well it holds."""

    condition: FlightCondition  #: the trimmed state in the book's form
    command: ActuatorCommand  #: surfaces and throttle
    thrust_n: float  #: engine thrust at the trim, N
    residual: float  #: norm of the trim residual vector (mixed SI units, see module doc)

    def state(self, time_us: int = 0) -> PlantState:
        """The trimmed plant state.

        Parameters
        ----------
        time_us : int
            Simulated time to stamp the state with, us.

        Returns
        -------
        PlantState
            The trimmed condition packed into the plant's state layout.
        """
        return state_from_condition(self.condition, time_us)


def _turn_coordination_phi(turn_g: float, alpha: float, beta: float, gamma: float) -> float:
    """Bank angle of a coordinated turn, Stevens & Lewis eq. (3.6-5)."""
    if turn_g == 0.0:
        return 0.0
    a = 1.0 - turn_g * math.tan(alpha) * math.sin(beta)
    b = math.sin(gamma) / math.cos(beta)
    c = 1.0 + turn_g**2 * math.cos(beta) ** 2
    num = (a - b * b) + b * math.tan(alpha) * math.sqrt(
        c * (1.0 - b * b) + turn_g**2 * math.sin(beta) ** 2
    )
    den = a * a - b * b * (1.0 + c * math.tan(alpha) ** 2)
    return math.atan(turn_g * math.cos(beta) / math.cos(alpha) * num / den)


def _rate_of_climb_theta(alpha: float, beta: float, phi: float, gamma: float) -> float:
    """Pitch angle that gives flight-path angle gamma, Stevens & Lewis eq. (3.6-3)."""
    a = math.cos(alpha) * math.cos(beta)
    b = math.sin(phi) * math.sin(beta) + math.cos(phi) * math.sin(alpha) * math.cos(beta)
    sg = math.sin(gamma)
    return math.atan((a * b + sg * math.sqrt(a * a - sg * sg + b * b)) / (a * a - sg * sg))


def _condition(z: np.ndarray, req: TrimRequest, gravity_m_s2: float) -> FlightCondition:
    throttle, el, ail, rdr, alpha, beta = z
    gamma, w_turn = req.flight_path_rad, req.turn_rate_rad_s
    phi = _turn_coordination_phi(w_turn * req.airspeed_m_s / gravity_m_s2, alpha, beta, gamma)
    theta = _rate_of_climb_theta(alpha, beta, phi, gamma)
    if w_turn != 0.0:
        rates = (
            -w_turn * math.sin(theta),
            w_turn * math.sin(phi) * math.cos(theta),
            w_turn * math.cos(phi) * math.cos(theta),
        )
    else:
        rates = (0.0, req.pull_up_rate_rad_s, 0.0)
    return FlightCondition(
        req.airspeed_m_s,
        alpha,
        beta,
        phi,
        theta,
        req.heading_rad,
        rates,
        (0.0, 0.0, -req.altitude_m),
        throttle_gearing_pct(throttle),
        (el, ail, rdr),
    )


def _residual(z: np.ndarray, req: TrimRequest, model: PlantModel) -> np.ndarray:
    x = state_from_condition(_condition(z, req, model.params.gravity_m_s2)).x
    command = np.array([z[1], z[2], z[3], z[0]])
    xd = state_derivative(x, command, 0.0, model.params, model.tables, model.engine)
    u, v, w = x[sl.U], x[sl.V], x[sl.W]
    ud, vd, wd = xd[sl.U], xd[sl.V], xd[sl.W]
    vt = math.sqrt(u * u + v * v + w * w)
    vt_dot = (u * ud + v * vd + w * wd) / vt
    alpha_dot = (u * wd - w * ud) / (u * u + w * w)
    beta_dot = (vt * vd - v * vt_dot) * math.cos(z[5]) / (u * u + w * w)
    return np.array([vt_dot, alpha_dot, beta_dot, xd[sl.P], xd[sl.Q], xd[sl.R]])


def trim(req: TrimRequest, model: PlantModel) -> TrimResult:
    """Find the trim of a flight condition.

    Parameters
    ----------
    req : TrimRequest
        Airspeed, altitude and the manoeuvre (turn rate or pull-up rate, not both).
    model : PlantModel
        The plant model (loading, atmosphere, limits).

    Returns
    -------
    TrimResult
        The trim, with its residual.

    Raises
    ------
    TrimError
        If no trim within the surface, throttle and table limits drives the residual below
        ``TRIM_TOLERANCE``; the message gives the best residual reached and where.
    ValueError
        For a request that is not a trim problem (non-positive airspeed, turn and pull-up).
    """
    if not req.airspeed_m_s > 0.0:
        raise ValueError(f"airspeed_m_s must be > 0, got {req.airspeed_m_s}")
    if req.turn_rate_rad_s != 0.0 and req.pull_up_rate_rad_s != 0.0:
        raise ValueError("trim either a coordinated turn or a pull-up, not both")
    p = model.params
    lo = [
        0.0,
        -p.elevator_limit_rad,
        -p.aileron_limit_rad,
        -p.rudder_limit_rad,
        math.radians(-10.0),
        math.radians(-30.0),
    ]
    hi = [
        1.0,
        p.elevator_limit_rad,
        p.aileron_limit_rad,
        p.rudder_limit_rad,
        math.radians(45.0),
        math.radians(30.0),
    ]
    z0 = np.array([0.3, math.radians(-1.0), 0.0, 0.0, math.radians(3.0), 0.0])
    sol = least_squares(
        _residual,
        z0,
        bounds=(lo, hi),
        args=(req, model),
        method="trf",
        x_scale=[0.1, 0.05, 0.05, 0.05, 0.05, 0.05],
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=2000,
    )
    residual = float(np.linalg.norm(sol.fun))
    cond = _condition(sol.x, req, p.gravity_m_s2)
    if residual > TRIM_TOLERANCE:
        raise TrimError(
            f"no trim at {req.airspeed_m_s:g} m/s, {req.altitude_m:g} m: best residual "
            f"{residual:.3g} (tolerance {TRIM_TOLERANCE:g}) at alpha "
            f"{math.degrees(cond.alpha_rad):.2f} deg, throttle {sol.x[0]:.3f}, elevator "
            f"{math.degrees(sol.x[1]):.2f} deg"
        )
    command = ActuatorCommand(float(sol.x[1]), float(sol.x[2]), float(sol.x[3]), float(sol.x[0]))
    state = state_from_condition(cond)

    mach = air_data(state.x, p)[4]
    thrust = float(thrust_n(model.engine, cond.power_pct, req.altitude_m, mach))
    return TrimResult(cond, command, thrust, residual)
