"""The plant's MAVLink codec: sensor frames, truth and surfaces out; actuator controls in.

The one place in the plant where MAVLink field names, scaled integers (``lat`` in 1e-7 deg,
``alt`` in mm, speeds in cm/s, ``cog`` in cdeg, accelerations in mG) and wire units (hPa,
degC, deg) appear. Every function is pure: no sockets, no clock, no state. The plant speaks
the stock ``ardupilotmega`` dialect only (it knows nothing of the vehicle's own dialect).

One module per link, all names available from here (``from sitl_plant.mavlink import codec``):

- :mod:`~sitl_plant.mavlink.codec.sensor_link`: ``AOA_SSA``, ``HIL_GPS``, ``HIL_SENSOR``.
- :mod:`~sitl_plant.mavlink.codec.truth`: ``HIL_STATE_QUATERNION`` (ground truth, for logs).
- :mod:`~sitl_plant.mavlink.codec.actuators`: ``HIL_ACTUATOR_CONTROLS`` in,
  ``ACTUATOR_OUTPUT_STATUS`` (the measured surfaces) out.
- :mod:`~sitl_plant.mavlink.codec.frame`: one frame's messages in order, ``HEARTBEAT``,
  the ``TIMESYNC`` answer.
- :mod:`~sitl_plant.mavlink.codec.air_data`: pressure altitude and equivalent airspeed.
- :mod:`~sitl_plant.mavlink.codec.wire`: the dialect, integer fields, the lat/lon
  projection; the conventions both sides share are :mod:`simlink.wire`'s.
"""

from simlink.wire import GeoOrigin
from sitl_plant.mavlink.codec.actuators import (
    CONTROL_NAMES,
    decode_actuator_controls,
    encode_actuator_positions,
    refused_control,
)
from sitl_plant.mavlink.codec.air_data import equivalent_airspeed_m_s, pressure_altitude_m
from sitl_plant.mavlink.codec.frame import (
    encode_frame_messages,
    encode_heartbeat,
    encode_timesync_reply,
)
from sitl_plant.mavlink.codec.sensor_link import (
    NOMINAL_GPS_QUALITY,
    GpsFixQuality,
    encode_sensor_frame,
)
from sitl_plant.mavlink.codec.truth import encode_truth
from sitl_plant.mavlink.codec.wire import DIALECT, ned_to_lat_lon_deg

__all__ = [
    "CONTROL_NAMES",
    "DIALECT",
    "NOMINAL_GPS_QUALITY",
    "GeoOrigin",
    "GpsFixQuality",
    "decode_actuator_controls",
    "encode_actuator_positions",
    "encode_frame_messages",
    "encode_heartbeat",
    "encode_sensor_frame",
    "encode_timesync_reply",
    "encode_truth",
    "equivalent_airspeed_m_s",
    "ned_to_lat_lon_deg",
    "pressure_altitude_m",
    "refused_control",
]
