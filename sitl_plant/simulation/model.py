"""The plant core's public face: build a model, step it, read its outputs.

Everything here is pure: a state and a command go in, a new state comes out. The packed
kernels live in :mod:`sitl_plant.dynamics`; this module validates inputs and names things.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sitl_plant.aero.tables import AeroTables, EngineTables
from sitl_plant.dynamics import outputs as out
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.envelope import in_envelope
from sitl_plant.dynamics.integrate import advance_packed
from sitl_plant.dynamics.packing import pack_engine, pack_params, pack_tables
from sitl_plant.dynamics.params import PlantParams
from sitl_plant.dynamics.quaternion import quaternion_from_euler
from sitl_plant.dynamics.rigid_body import state_derivative
from sitl_plant.messages import ActuatorCommand, PlantOutputs, PlantState


@dataclass(frozen=True, slots=True)
class PlantModel:
    """Everything a plant step needs besides the state and the command."""

    params: PlantParams  #: mass, inertia, limits, switches (SI)
    tables: AeroTables  #: aerodynamic tables
    engine: EngineTables  #: thrust tables
    step_us: int  #: integration step, us (1000 = 1 kHz)
    packed: tuple[np.ndarray, np.ndarray, np.ndarray]  #: the three records, flattened

    @classmethod
    def create(
        cls, params: PlantParams, tables: AeroTables, engine: EngineTables, step_us: int
    ) -> PlantModel:
        """Assemble a model and its packed copy for the per-step kernel.

        Parameters
        ----------
        params : PlantParams
            Mass, inertia, limits and switches, SI.
        tables : AeroTables
            Aerodynamic tables.
        engine : EngineTables
            Thrust tables.
        step_us : int
            Integration step, us (> 0).

        Returns
        -------
        PlantModel
            The model, with ``packed`` filled by :mod:`sitl_plant.dynamics.packing`.
        """
        return cls(
            params,
            tables,
            engine,
            step_us,
            (pack_params(params), pack_tables(tables), pack_engine(engine)),
        )


def step(
    state: PlantState, command: ActuatorCommand, model: PlantModel, n_steps: int = 1
) -> PlantState:
    """Advance the aircraft ``n_steps`` integration steps under a held command.

    Parameters
    ----------
    state : PlantState
        State at ``state.time_us``.
    command : ActuatorCommand
        Surface and throttle command, held (zero-order hold) over the interval.
    model : PlantModel
        Model parameters and tables.
    n_steps : int
        Number of integration steps of ``model.step_us``.

    Returns
    -------
    PlantState
        State at ``state.time_us + n_steps * model.step_us``.

    Raises
    ------
    InvalidCommandError
        If an input is NaN or infinite (the state is then left untouched).
    """
    params, tables, engine = model.packed
    x, inside = advance_packed(
        state.x,
        command.validated_array(),
        state.time_us * 1e-6,
        model.step_us * 1e-6,
        n_steps,
        params,
        tables,
        engine,
    )
    return PlantState(
        state.time_us + n_steps * model.step_us, x, state.envelope_exceeded or not inside
    )


def derivative(state: PlantState, command: ActuatorCommand, model: PlantModel) -> np.ndarray:
    """The packed state derivative (layout :mod:`sitl_plant.dynamics.state_layout`).

    Parameters
    ----------
    state : PlantState
        State at ``state.time_us``.
    command : ActuatorCommand
        Surface and throttle command in force.
    model : PlantModel
        Model parameters and tables.

    Returns
    -------
    numpy.ndarray
        (N_STATES,) time derivative of ``state.x``, each entry in its state's unit per second.

    Raises
    ------
    InvalidCommandError
        If an input is NaN or infinite.
    """
    return state_derivative(
        state.x, command.validated_array(), state.time_s, model.params, model.tables, model.engine
    )


def compute_outputs(state: PlantState, command: ActuatorCommand, model: PlantModel) -> PlantOutputs:
    """Flow and Euler angles, rates, air data and load factors of a state.

    Parameters
    ----------
    state : PlantState
        The state.
    command : ActuatorCommand
        The command in force (throttle enters only the engine's power rate).
    model : PlantModel
        Model parameters and tables.

    Returns
    -------
    PlantOutputs
        The observable quantities, SI and rad.
    """
    y = out.compute_outputs(
        state.x, command.throttle_frac, state.time_s, model.params, model.tables, model.engine
    )
    return PlantOutputs(
        state.time_us,
        y[out.OUT_ALPHA],
        y[out.OUT_BETA],
        y[out.OUT_PHI],
        y[out.OUT_THETA],
        y[out.OUT_PSI],
        y[out.OUT_P],
        y[out.OUT_Q],
        y[out.OUT_R],
        y[out.OUT_AIRSPEED],
        y[out.OUT_ALTITUDE],
        y[out.OUT_QBAR],
        y[out.OUT_MACH],
        y[out.OUT_RHO],
        y[out.OUT_P_STATIC],
        y[out.OUT_FX : out.OUT_FZ + 1].copy(),
        y[out.OUT_NZ],
        y[out.OUT_NY],
        bool(in_envelope(y[out.OUT_ALPHA], y[out.OUT_BETA])),
    )


@dataclass(frozen=True, slots=True)
class FlightCondition:
    """A flight condition in the book's (V, alpha, beta, Euler) form, SI and rad."""

    airspeed_m_s: float  #: true airspeed, m/s
    alpha_rad: float  #: angle of attack, rad
    beta_rad: float  #: sideslip, rad
    phi_rad: float  #: roll, rad
    theta_rad: float  #: pitch, rad
    psi_rad: float  #: yaw, rad
    omega_b_rad_s: tuple[float, float, float]  #: (p, q, r), rad/s
    position_ned_m: tuple[float, float, float]  #: north, east, down, m
    power_pct: float  #: engine power level, percent
    surfaces_rad: tuple[float, float, float]  #: elevator, aileron, rudder, rad


def state_from_condition(condition: FlightCondition, time_us: int = 0) -> PlantState:
    """Pack a flight condition into the plant's quaternion/body-velocity state.

    Parameters
    ----------
    condition : FlightCondition
        The condition.
    time_us : int
        Simulated time of the state, us.

    Returns
    -------
    PlantState
        The equivalent state.
    """
    x = np.zeros(sl.N_STATES)
    ca, sa = np.cos(condition.alpha_rad), np.sin(condition.alpha_rad)
    cb, sb = np.cos(condition.beta_rad), np.sin(condition.beta_rad)
    v = condition.airspeed_m_s
    x[sl.U : sl.W + 1] = (v * ca * cb, v * sb, v * sa * cb)
    x[sl.QW : sl.QZ + 1] = quaternion_from_euler(
        condition.phi_rad, condition.theta_rad, condition.psi_rad
    )
    x[sl.P : sl.R + 1] = condition.omega_b_rad_s
    x[sl.NORTH : sl.DOWN + 1] = condition.position_ned_m
    x[sl.POWER] = condition.power_pct
    x[sl.ELEVATOR : sl.RUDDER + 1] = condition.surfaces_rad
    return PlantState(time_us, x)
