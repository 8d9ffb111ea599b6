"""One sensor-frame period of the plant, read top to bottom as the physics.

The command from the flight computer is held over the period (zero-order hold): the
servos, forces and rigid body advance by RK4 in :func:`sitl_plant.simulation.model.step`; then the
sensors sample the new state. Both the plant process and the in-process closed loop call
:func:`advance_frame`, so the two fly the same physics and draw the same noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sitl_plant.dynamics import outputs as out
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.messages import ActuatorCommand, PlantState, SensorFrame, SensorTruth
from sitl_plant.sensors.suite import (
    SensorParams,
    SensorSuiteState,
    initial_sensor_state,
    sample_sensors,
)
from sitl_plant.simulation.model import PlantModel, step
from sitl_plant.trim.solver import TrimResult


@dataclass(frozen=True, slots=True)
class PlantFrame:
    """The plant's whole state between two sensor frames: aircraft and sensors."""

    aircraft: PlantState  #: integrated aircraft state at ``aircraft.time_us``
    sensors: SensorSuiteState  #: biases, lags and pending fixes of the sensors


def sensor_truth(state: PlantState, command: ActuatorCommand, model: PlantModel) -> SensorTruth:
    """The true quantities the sensors measure at ``state.time_us``.

    Parameters
    ----------
    state : PlantState
        Aircraft state.
    command : ActuatorCommand
        Command in force (the power lag and the servo rates depend on it).
    model : PlantModel
        Plant model.

    Returns
    -------
    SensorTruth
        Attitude, rates and their derivative, specific force, position, velocity, air data.
    """
    x = state.x
    y = out.compute_sensor_truth(x, command.validated_array(), state.time_s, *model.packed)
    return truth_of(state.time_us, x, y)


def truth_of(time_us: int, x: np.ndarray, y: np.ndarray) -> SensorTruth:
    """The :class:`SensorTruth` of a packed state and its ``compute_sensor_truth`` vector.

    Parameters
    ----------
    time_us : int
        The state's time, us.
    x : numpy.ndarray
        The packed state.
    y : numpy.ndarray
        ``dynamics.outputs.compute_sensor_truth`` of it (its views are kept).

    Returns
    -------
    SensorTruth
        As :func:`sensor_truth`.
    """
    return SensorTruth(
        time_us=time_us,
        quaternion_bn=x[sl.QW : sl.QZ + 1].copy(),
        omega_b_rad_s=x[sl.P : sl.R + 1].copy(),
        omega_dot_b_rad_s2=y[out.TRUTH_OMEGA_DOT],
        specific_force_b_m_s2=y[out.OUT_FX : out.OUT_FZ + 1],
        position_ned_m=x[sl.NORTH : sl.DOWN + 1].copy(),
        velocity_ned_m_s=y[out.TRUTH_V_NED],
        static_pressure_pa=float(y[out.OUT_P_STATIC]),
        temperature_k=float(y[out.TRUTH_TEMPERATURE]),
        mach=float(y[out.OUT_MACH]),
        airspeed_m_s=float(y[out.OUT_AIRSPEED]),
        alpha_rad=float(y[out.OUT_ALPHA]),
        beta_rad=float(y[out.OUT_BETA]),
    )


def advance_frame(
    frame: PlantFrame,
    command: ActuatorCommand,
    n_steps: int,
    model: PlantModel,
    sensor_params: SensorParams,
    rng: np.random.Generator,
) -> tuple[PlantFrame, SensorFrame, SensorTruth]:
    """Hold ``command`` for ``n_steps`` integration steps, then sample the sensors.

    Parameters
    ----------
    frame : PlantFrame
        Aircraft and sensor state at the start of the period.
    command : ActuatorCommand
        The flight computer's answer to the last sensor frame.
    n_steps : int
        Integration steps of ``model.step_us`` in one sensor-frame period.
    model : PlantModel
        Plant model.
    sensor_params : SensorParams
        Sensor noise, rates and latencies.
    rng : numpy.random.Generator
        The plant's one noise generator (seeded from the sensor config).

    Returns
    -------
    tuple
        The new :class:`PlantFrame`, the :class:`SensorFrame` taken at its time, and the
        truth it was taken from.

    Raises
    ------
    InvalidCommandError
        If the command is not finite (nothing is advanced).
    """
    aircraft = step(frame.aircraft, command, model, n_steps)
    truth = sensor_truth(aircraft, command, model)
    sensors, samples = sample_sensors(frame.sensors, truth, sensor_params, rng)
    return PlantFrame(aircraft, sensors), samples, truth


def initial_frame(
    model: PlantModel, trimmed: TrimResult, sensor_params: SensorParams, rng: np.random.Generator
) -> tuple[PlantFrame, SensorFrame, SensorTruth]:
    """The state at t = 0 (the trim) with its sensors initialised and first sampled.

    Parameters
    ----------
    model : PlantModel
        Plant model.
    trimmed : TrimResult
        The trim the flight starts from.
    sensor_params : SensorParams
        Sensor models.
    rng : numpy.random.Generator
        The plant's noise generator (turn-on biases are drawn first, then the samples).

    Returns
    -------
    tuple
        (PlantFrame, the first SensorFrame, its truth).
    """
    aircraft = trimmed.state()
    truth = sensor_truth(aircraft, trimmed.command, model)
    sensors = initial_sensor_state(truth, sensor_params, rng)
    sensors, samples = sample_sensors(sensors, truth, sensor_params, rng)
    return PlantFrame(aircraft, sensors), samples, truth
