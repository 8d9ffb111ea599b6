"""Assemble sensor frames from the plant link's messages, as they arrive.

The plant sends, per frame, ``AOA_SSA`` and ``HIL_GPS`` when those sensors sampled, the
truth and the actuator positions, and ``HIL_SENSOR`` last; ``HIL_SENSOR`` completes the
frame. The home of the local NED frame is the first GPS fix. The flight-computer process
and the in-process closed loop both use this, so they see the same frames.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from autopilot.mavlink import codec
from autopilot.messages import SensorFrame


class FrameAssembler:
    """Collects one frame's messages; hands out the frame when ``HIL_SENSOR`` arrives."""

    def __init__(self, surface_limits_rad: np.ndarray) -> None:
        self.limits_rad = np.asarray(surface_limits_rad, dtype=float)
        self.home: codec.GeoOrigin | None = None
        self._vanes: Any = None
        self._gps: Any = None
        self.positions_rad: np.ndarray | None = None  #: last reported surface positions
        self.throttle_frac: float | None = None  #: last reported throttle

    def drop_pending(self) -> None:
        """Forget the vanes and fix collected for a frame that turned out to be a resend."""
        self._vanes = self._gps = None

    def add(self, msg: Any) -> SensorFrame | None:
        """Take one plant-link message; return the completed frame on ``HIL_SENSOR``."""
        kind = msg.get_type()
        if kind == "HIL_SENSOR":
            frame = codec.assemble_frame(
                msg, aoa_ssa=self._vanes, hil_gps=self._gps, home=self.home
            )
            self._vanes = self._gps = None
            return frame
        if kind == "AOA_SSA":
            self._vanes = msg
        elif kind == "HIL_GPS":
            if self.home is None:
                self.home = codec.home_from_hil_gps(msg)
            self._gps = msg
        elif kind == "ACTUATOR_OUTPUT_STATUS":
            self.positions_rad, self.throttle_frac = codec.decode_actuator_positions(
                msg, self.limits_rad
            )
        return None
