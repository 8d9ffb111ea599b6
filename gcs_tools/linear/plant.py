"""The bare airframe linearised about a trim, in the flight-mechanics states.

The plant's packed state (quaternion, body velocity, rates, position, engine power,
actual surfaces) is mapped to the states a flight-control engineer reads,
``V, alpha, beta, phi, theta, psi, p, q, r, h, power`` (SI: m/s, rad, rad/s, m, percent);
the inputs are the surface deflections themselves (elevator, aileron, rudder, rad) and the
throttle (0-1): the actuators are a block of their own (:func:`actuator_block`). The
Jacobians are central differences of the plant's own compiled derivative, each column's
step chosen per state (:data:`STEPS`) and checked: halving every step must move no entry
of A or B by more than :data:`CONVERGENCE` of its column's largest (or, for a column that
is zero in theory, of a millionth of the matrix's largest; else
:class:`LinearisationError` names the column).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.packing import unpack_engine, unpack_params, unpack_tables
from sitl_plant.dynamics.quaternion import euler_from_quaternion, quaternion_from_euler
from sitl_plant.dynamics.rigid_body import state_derivative

STATES = ("V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "h", "power")
STATE_UNITS = ("m/s", "rad", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "m", "%")
INPUTS = ("elevator", "aileron", "rudder", "throttle")
OUTPUTS = ("alpha", "beta", "phi", "p", "q", "r", "V", "nz")
#: central-difference step per state (m/s, rad, rad/s, m, %) and per input (rad, 1)
STEPS = np.array([0.1, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1.0, 0.01])
INPUT_STEPS = np.array([1e-4, 1e-4, 1e-4, 1e-3])
CONVERGENCE = 1e-3  #: halving the steps moves no entry by more than this of its column's max
G0_M_S2 = 9.80665


class LinearisationError(ValueError):
    """The Jacobian did not converge; the message names the state or input."""


def packed_of(z: np.ndarray, surfaces_rad: np.ndarray, template: np.ndarray) -> np.ndarray:
    """The plant's packed state of flight-mechanics states ``z`` (position from ``template``)."""
    v, alpha, beta, phi, theta, psi, p, q, r, h, power = z
    x = template.copy()
    x[sl.QW : sl.QZ + 1] = quaternion_from_euler(phi, theta, psi)
    x[sl.U : sl.W + 1] = (
        v * math.cos(alpha) * math.cos(beta),
        v * math.sin(beta),
        v * math.sin(alpha) * math.cos(beta),
    )
    x[sl.P : sl.R + 1] = (p, q, r)
    x[sl.DOWN] = -h
    x[sl.POWER] = power
    x[sl.ELEVATOR : sl.RUDDER + 1] = surfaces_rad
    return x


def states_of(x: np.ndarray) -> np.ndarray:
    """The flight-mechanics states of a packed plant state."""
    w, qx, qy, qz = x[sl.QW : sl.QZ + 1] / np.linalg.norm(x[sl.QW : sl.QZ + 1])
    u, v, wb = x[sl.U : sl.W + 1]
    speed = math.sqrt(u * u + v * v + wb * wb)
    return np.array(
        [
            speed,
            math.atan2(wb, u),
            math.asin(v / speed),
            *euler_from_quaternion(w, qx, qy, qz),
            *x[sl.P : sl.R + 1],
            -x[sl.DOWN],
            x[sl.POWER],
        ]
    )


@dataclass(frozen=True, slots=True)
class Trim:
    """What the linearisation is about: the packed trim state and its command."""

    x: np.ndarray  #: (N_STATES,) packed state
    command: np.ndarray  #: (N_COMMANDS,) surfaces (rad) and throttle


class _Airframe:
    """The plant's derivative in flight-mechanics states and surface inputs."""

    def __init__(self, model: object, trim: Trim) -> None:
        pp, tt, ee = model.packed  # type: ignore[attr-defined]
        self.args = (unpack_params(pp), unpack_tables(tt), unpack_engine(ee))
        self.template = trim.x.copy()

    def rates(self, z: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, float]:
        """dz/dt and the load factor nz (g, positive up) at ``z`` with inputs ``u``."""
        x = packed_of(z, u[:3], self.template)
        command = np.array([u[0], u[1], u[2], u[3]])
        dx = state_derivative(x, command, 0.0, *self.args)
        dx[sl.ELEVATOR : sl.RUDDER + 1] = 0.0  # the surfaces are inputs here
        h = 1e-6
        dz = (states_of(x + h * dx) - states_of(x - h * dx)) / (2 * h)
        # nz: the body-z specific force, from the velocity derivative less gravity and rates
        u_b, v_b, w_b = x[sl.U : sl.W + 1]
        p, q, r = x[sl.P : sl.R + 1]
        w_dot = dx[sl.W]
        qw, qx, qy, qz = x[sl.QW : sl.QZ + 1]
        g_z = G0_M_S2 * (qw * qw - qx * qx - qy * qy + qz * qz)  # gravity along body z
        a_z = w_dot - (q * u_b - p * v_b) - g_z  # specific force along body z (down)
        return dz, -a_z / G0_M_S2


def _jacobian(fn, x0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    cols = []
    for i, h in enumerate(steps):
        e = np.zeros_like(x0)
        e[i] = h
        cols.append((fn(x0 + e) - fn(x0 - e)) / (2 * h))
    return np.array(cols).T


def linearise(model: object, trim: Trim) -> control.StateSpace:
    """The bare airframe about ``trim`` as a ``control.StateSpace`` (named signals).

    Parameters
    ----------
    model : PlantModel
        The plant model (its packed tables, as the plant flies them).
    trim : Trim
        The packed trim state and command.

    Returns
    -------
    control.StateSpace
        States :data:`STATES`, inputs :data:`INPUTS` (surface deflections, rad; throttle),
        outputs :data:`OUTPUTS` (the states of the same names, and the load factor nz, g).

    Raises
    ------
    LinearisationError
        If halving the difference steps moves an entry by more than :data:`CONVERGENCE`.
    """
    air = _Airframe(model, trim)
    z0 = states_of(trim.x)
    u0 = np.array([*trim.x[sl.ELEVATOR : sl.RUDDER + 1], trim.command[3]])

    def parts(scale: float) -> tuple[np.ndarray, ...]:
        a = _jacobian(lambda z: air.rates(z, u0)[0], z0, STEPS * scale)
        b = _jacobian(lambda u: air.rates(z0, u)[0], u0, INPUT_STEPS * scale)
        c_nz = _jacobian(lambda z: np.array([air.rates(z, u0)[1]]), z0, STEPS * scale)
        d_nz = _jacobian(lambda u: np.array([air.rates(z0, u)[1]]), u0, INPUT_STEPS * scale)
        return a, b, c_nz, d_nz

    full, half = parts(1.0), parts(0.5)
    for name, m1, m2, labels in zip(
        ("A", "B", "C(nz)", "D(nz)"), full, half, (STATES, INPUTS, STATES, INPUTS), strict=True
    ):
        # (a column that is zero in theory is judged against the matrix's largest entry)
        scale = np.maximum(np.abs(m1).max(axis=0), 1e-6 * np.abs(m1).max())
        moved = (np.abs(m1 - m2) / scale).max(axis=0)
        if moved.max() > CONVERGENCE:
            worst = labels[int(moved.argmax())]
            raise LinearisationError(
                f"{name}: the column of {worst!r} moved by {moved.max():.2e} of its largest "
                f"entry when the difference steps were halved (limit {CONVERGENCE:g})"
            )
    a, b, c_nz, d_nz = half
    picks = [STATES.index(o) for o in OUTPUTS[:-1]]
    c = np.vstack([np.eye(len(STATES))[picks], c_nz])
    d = np.vstack([np.zeros((len(picks), len(INPUTS))), d_nz])
    return control.ss(a, b, c, d, states=list(STATES), inputs=list(INPUTS), outputs=list(OUTPUTS))


def actuator_block(bandwidth_rad_s: float) -> control.StateSpace:
    """The three surface servos as first-order lags (command -> deflection), rad -> rad."""
    names = ("elevator", "aileron", "rudder")
    a = -bandwidth_rad_s * np.eye(3)
    b = bandwidth_rad_s * np.eye(3)
    return control.ss(
        a,
        b,
        np.eye(3),
        np.zeros((3, 3)),
        states=[f"{n}_servo" for n in names],
        inputs=[f"{n}_cmd" for n in names],
        outputs=list(names),
    )
