"""The surfaces on the wire: ``HIL_ACTUATOR_CONTROLS`` in, ``ACTUATOR_OUTPUT_STATUS`` out.

Both carry elevator, aileron, rudder normalised by their position limits in channels 0..2
and the throttle in :data:`simlink.wire.THROTTLE_CHANNEL`, so both sides must be given the
same limits.

The plant clips nothing: :func:`refused_control` names the first control outside its range
(a surface outside [-1, 1], the throttle outside [0, 1], or not a number), and the plant
refuses such a command whole instead of flying a clipped or absurd one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from simlink.wire import N_SURFACES, THROTTLE_CHANNEL, expect_message
from sitl_plant.mavlink.codec.wire import mavlink
from sitl_plant.messages import ActuatorCommand, FloatArray

CONTROL_NAMES = ("elevator", "aileron", "rudder", "throttle")  #: channels 0..3, by name
SURFACE_RANGE = (-1.0, 1.0)  #: a surface control: deflection / position limit
THROTTLE_RANGE = (0.0, 1.0)  #: the throttle control: fraction of full throttle


def refused_control(msg: mavlink.MAVLink_hil_actuator_controls_message) -> str | None:
    """The name of the first control of a ``HIL_ACTUATOR_CONTROLS`` outside its range.

    Parameters
    ----------
    msg : MAVLink_hil_actuator_controls_message
        The autopilot's command.

    Returns
    -------
    str or None
        ``"elevator"``, ``"aileron"``, ``"rudder"`` (outside :data:`SURFACE_RANGE`) or
        ``"throttle"`` (outside :data:`THROTTLE_RANGE`), NaN and infinities included; None if
        every control is in range. The ranges are closed: a surface at its limit is 1.0.
    """
    expect_message(msg, mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS)
    controls = msg.controls
    for channel, name in enumerate(CONTROL_NAMES):
        value = float(controls[THROTTLE_CHANNEL if name == "throttle" else channel])
        low, high = THROTTLE_RANGE if name == "throttle" else SURFACE_RANGE
        if not (math.isfinite(value) and low <= value <= high):
            return name
    return None


def _limits(limits_rad: Sequence[float] | FloatArray) -> tuple[float, float, float]:
    if len(limits_rad) != N_SURFACES:
        raise ValueError(f"need {N_SURFACES} surface limits (elevator, aileron, rudder)")
    elevator, aileron, rudder = (float(v) for v in limits_rad)
    if not min(elevator, aileron, rudder) > 0.0:
        raise ValueError(f"surface limits must be positive, got {tuple(limits_rad)}")
    return elevator, aileron, rudder


def encode_actuator_positions(
    time_us: int,
    surfaces_rad: FloatArray,
    limits_rad: Sequence[float] | FloatArray,
    throttle_frac: float | None = None,
) -> mavlink.MAVLink_actuator_output_status_message:
    """The measured surface deflections as ``ACTUATOR_OUTPUT_STATUS`` (position sensor).

    ``ACTUATOR_OUTPUT_STATUS`` is chosen over ``SERVO_OUTPUT_RAW`` (integer PWM steps would
    quantise the deflection) and is the message that reports what the actuators are doing
    (``HIL_ACTUATOR_CONTROLS`` is autopilot -> simulator). Channels are those of
    ``HIL_ACTUATOR_CONTROLS``.

    Parameters
    ----------
    time_us : int
        Simulated time of the deflections, us.
    surfaces_rad : FloatArray
        (3,) actual elevator, aileron, rudder deflections, rad.
    limits_rad : sequence of float
        (3,) elevator, aileron, rudder position limits, rad, > 0.
    throttle_frac : float, optional
        Throttle the engine is flying with, 0..1.

    Returns
    -------
    MAVLink_actuator_output_status_message
        ``actuator[0..2]`` = deflection / limit (float32, -1..1 within the limits),
        ``actuator[3]`` = throttle (when given); ``active`` has the bits of the channels
        filled; the other channels 0.
    """
    limits = _limits(limits_rad)
    actuator = [float(s) / lim for s, lim in zip(surfaces_rad, limits, strict=True)]
    if throttle_frac is not None:
        actuator.append(float(throttle_frac))
    return mavlink.MAVLink_actuator_output_status_message(
        time_usec=int(time_us),
        active=(1 << len(actuator)) - 1,
        actuator=actuator + [0.0] * (32 - len(actuator)),
    )


def decode_actuator_controls(
    msg: mavlink.MAVLink_hil_actuator_controls_message,
    limits_rad: Sequence[float] | FloatArray,
) -> tuple[int, ActuatorCommand]:
    """The autopilot's command from ``HIL_ACTUATOR_CONTROLS``.

    Parameters
    ----------
    msg : MAVLink_hil_actuator_controls_message
        ``controls[0..2]`` = elevator, aileron, rudder normalised by their position limits,
        ``controls[3]`` = throttle 0..1.
    limits_rad : sequence of float
        (3,) the plant's elevator, aileron, rudder position limits, rad, > 0.

    Returns
    -------
    tuple of (int, ActuatorCommand)
        (``time_usec`` the command answers, us; the command in rad and throttle fraction).
        Nothing is clipped or checked here: the plant checks a command with
        :func:`refused_control` first; NaN or infinite controls come out as such (and
        :class:`~sitl_plant.messages.InvalidCommandError` refuses them again).
    """
    expect_message(msg, mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS)
    elevator, aileron, rudder = _limits(limits_rad)
    controls = msg.controls
    return int(msg.time_usec), ActuatorCommand(
        elevator_rad=float(controls[0]) * elevator,
        aileron_rad=float(controls[1]) * aileron,
        rudder_rad=float(controls[2]) * rudder,
        throttle_frac=float(controls[THROTTLE_CHANNEL]),
    )
