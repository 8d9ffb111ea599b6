"""The plant's MAVLink codec: each frame's messages out, the flight computer's answer in.

The one place in the plant where MAVLink field names, scaled integers (``lat`` in 1e-7 deg,
``alt`` in mm, speeds in cm/s, ``cog`` in cdeg, accelerations in mG) and wire units (hPa,
degC, deg) appear. The plant speaks the stock ``ardupilotmega`` dialect only (it knows
nothing of the vehicle's own dialect).

- :mod:`~sitl_plant.mavlink.codec.frame_messages`: compiled: a frame's ``AOA_SSA``,
  ``HIL_GPS``, ``HIL_STATE_QUATERNION``, ``ACTUATOR_OUTPUT_STATUS`` and ``HIL_SENSOR``
  packed from the plant's record; the ``HIL_ACTUATOR_CONTROLS`` answer taken into it.
- :mod:`~sitl_plant.mavlink.codec.frame`: ``HEARTBEAT`` and the ``TIMESYNC`` answer.
- :mod:`~sitl_plant.mavlink.codec.actuators`: ``HIL_ACTUATOR_CONTROLS`` read back from a
  log (reports).
- :mod:`~sitl_plant.mavlink.codec.wire`: the dialect and the wire's constants; the
  conventions both sides share are :mod:`simlink.wire`'s.
"""

from simlink.wire import GeoOrigin
from sitl_plant.mavlink.codec.actuators import CONTROL_NAMES, decode_actuator_controls
from sitl_plant.mavlink.codec.frame import encode_heartbeat, encode_timesync_reply
from sitl_plant.mavlink.codec.wire import DIALECT

__all__ = [
    "CONTROL_NAMES",
    "DIALECT",
    "GeoOrigin",
    "decode_actuator_controls",
    "encode_heartbeat",
    "encode_timesync_reply",
]
