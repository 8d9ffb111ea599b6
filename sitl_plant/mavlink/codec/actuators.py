"""The flight computer's ``HIL_ACTUATOR_CONTROLS`` read back from a log, for reports.

It carries elevator, aileron, rudder normalised by their position limits in channels
0..2 and the throttle in :data:`simlink.wire.THROTTLE_CHANNEL`, so both sides must be
given the same limits. The plant itself takes it in compiled code
(:func:`~sitl_plant.mavlink.codec.frame_messages.take_answer`), which clips nothing: the
first control outside its range (a surface outside [-1, 1], the throttle outside [0, 1],
or not a number, :data:`CONTROL_NAMES` in order) refuses the command whole.
"""

from __future__ import annotations

from collections.abc import Sequence

from simlink.wire import N_SURFACES, THROTTLE_CHANNEL, expect_message
from sitl_plant.mavlink.codec.wire import mavlink
from sitl_plant.messages import ActuatorCommand, FloatArray

CONTROL_NAMES = ("elevator", "aileron", "rudder", "throttle")  #: channels 0..3, by name


def _limits(limits_rad: Sequence[float] | FloatArray) -> tuple[float, float, float]:
    if len(limits_rad) != N_SURFACES:
        raise ValueError(f"need {N_SURFACES} surface limits (elevator, aileron, rudder)")
    elevator, aileron, rudder = (float(v) for v in limits_rad)
    if not min(elevator, aileron, rudder) > 0.0:
        raise ValueError(f"surface limits must be positive, got {tuple(limits_rad)}")
    return elevator, aileron, rudder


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
        Nothing is clipped or checked here: NaN or infinite controls come out as such.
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
