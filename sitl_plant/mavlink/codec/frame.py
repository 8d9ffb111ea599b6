"""Everything the plant sends: one frame's messages in order, and its heartbeat."""

from __future__ import annotations

from typing import Any

from simlink.wire import GeoOrigin
from sitl_plant.mavlink.codec.actuators import encode_actuator_positions
from sitl_plant.mavlink.codec.sensor_link import encode_sensor_frame
from sitl_plant.mavlink.codec.truth import encode_truth
from sitl_plant.mavlink.codec.wire import mavlink
from sitl_plant.messages import FloatArray, SensorFrame, SensorTruth


def encode_heartbeat() -> mavlink.MAVLink_heartbeat_message:
    """The plant's 1 Hz ``HEARTBEAT``: a generic component that is not an autopilot.

    Returns
    -------
    MAVLink_heartbeat_message
        ``type`` MAV_TYPE_GENERIC, ``autopilot`` MAV_AUTOPILOT_INVALID, no mode flags,
        ``system_status`` MAV_STATE_ACTIVE.
    """
    return mavlink.MAVLink_heartbeat_message(
        type=mavlink.MAV_TYPE_GENERIC,
        autopilot=mavlink.MAV_AUTOPILOT_INVALID,
        base_mode=0,
        custom_mode=0,
        system_status=mavlink.MAV_STATE_ACTIVE,
        mavlink_version=3,
    )


def encode_timesync_reply(msg: mavlink.MAVLink_timesync_message, time_us: int) -> Any:
    """The answer to a ``TIMESYNC`` request: our simulated time, the request's ``ts1`` echoed.

    Parameters
    ----------
    msg : MAVLink_timesync_message
        A ``TIMESYNC`` message from the flight computer.
    time_us : int
        The plant's simulated time now, us.

    Returns
    -------
    MAVLink_timesync_message or None
        ``tc1`` our time in ns (at least 1: 0 marks a request), ``ts1`` echoed; None if
        ``msg`` is itself a reply.
    """
    if int(msg.tc1) != 0:
        return None
    return mavlink.MAVLink_timesync_message(tc1=max(int(time_us) * 1000, 1), ts1=int(msg.ts1))


def encode_frame_messages(
    frame: SensorFrame,
    truth: SensorTruth,
    surfaces_rad: FloatArray,
    limits_rad: FloatArray,
    throttle_frac: float,
    origin: GeoOrigin,
) -> list[mavlink.MAVLink_message]:
    """Everything the plant sends for one frame, in order, ``HIL_SENSOR`` last.

    ``AOA_SSA`` and ``HIL_GPS`` when sampled, ``HIL_STATE_QUATERNION`` (truth, for logs),
    ``ACTUATOR_OUTPUT_STATUS`` (the actual surfaces and throttle), then ``HIL_SENSOR``.

    Parameters
    ----------
    frame : SensorFrame
        The sensor samples of the frame.
    truth : SensorTruth
        The true state they were taken from.
    surfaces_rad : FloatArray
        (3,) actual elevator, aileron, rudder, rad.
    limits_rad : FloatArray
        (3,) their position limits, rad (the normalisation).
    throttle_frac : float
        Throttle in force, 0..1.
    origin : GeoOrigin
        Latitude and longitude of the plant's NED origin.

    Returns
    -------
    list
        The messages to send.
    """
    msgs = encode_sensor_frame(frame, origin)
    msgs.insert(-1, encode_truth(truth, origin))
    msgs.insert(
        -1, encode_actuator_positions(frame.time_us, surfaces_rad, limits_rad, throttle_frac)
    )
    return msgs
