"""The ground station's MAVLink 2 link to the flight computer: one UDP socket, one dialect.

Three modules, one concern each:

- :mod:`~gcs_tools.link.messages`: the plain records the rest of ``gcs_tools`` gets back
  (:class:`Ack`, :class:`ParamValue`, :class:`StatusText`) and the functions that decode
  them, so MAVLink field names, enum numbers and unit scalings of the ground-station link
  stay in this package;
- :mod:`~gcs_tools.link.telemetry`: :class:`Telemetry`, the newest vehicle state, and the
  pure reducer :func:`update_telemetry`;
- :mod:`~gcs_tools.link.transport`: :class:`GcsLink`, the socket.

The in-process loops (``gcs_tools.estimated_loop``) speak the plant link through the
autopilot's codec instead; this package is the ground-station side only.

The flight computer listens on UDP 127.0.0.1:18570 and answers whoever sent to it, so the
link binds an ephemeral local port and sends to that address. While it waits for a message
it keeps a GCS heartbeat going at 1 Hz (the vehicle's failsafe treats a silent ground
station as lost). Messages that arrive while waiting for something else are kept in a
bounded backlog, and every received message is also handed to an optional ``on_message``
callback at the moment it arrives, so a monitor never misses a STATUSTEXT.

Recording: with ``log_path`` every frame sent and received is appended to a ``.tlog``
(8-byte big-endian timestamp in microseconds, then the raw frame). The ground station
stamps its log with the wall clock (``time.time()``), as stock ground stations do; the
vehicle's own logs carry simulated time.
"""

from gcs_tools.link.messages import (
    VEHICLE_COMPONENT_ID,
    VEHICLE_SYSTEM_ID,
    Ack,
    Message,
    ParamValue,
    StatusText,
    decode_ack,
    decode_param_value,
    decode_statustext,
    float32,
    is_from_vehicle,
    load_vehicle_dialect,
    message_type,
)
from gcs_tools.link.telemetry import Telemetry, update_telemetry
from gcs_tools.link.transport import (
    BACKLOG_SIZE,
    DEFAULT_ADDRESS,
    HEARTBEAT_PERIOD_S,
    LOOPBACK,
    PARAM_NAME_MAX,
    GcsLink,
    LinkTimeout,
)

__all__ = [
    "BACKLOG_SIZE",
    "DEFAULT_ADDRESS",
    "HEARTBEAT_PERIOD_S",
    "LOOPBACK",
    "PARAM_NAME_MAX",
    "VEHICLE_COMPONENT_ID",
    "VEHICLE_SYSTEM_ID",
    "Ack",
    "GcsLink",
    "LinkTimeout",
    "Message",
    "ParamValue",
    "StatusText",
    "Telemetry",
    "decode_ack",
    "decode_param_value",
    "decode_statustext",
    "float32",
    "is_from_vehicle",
    "load_vehicle_dialect",
    "message_type",
    "update_telemetry",
]
