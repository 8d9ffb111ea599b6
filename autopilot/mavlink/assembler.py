"""Assemble sensor frames from the plant link's messages, as they arrive.

The plant sends, per frame, ``AOA_SSA`` and ``HIL_GPS`` when those sensors sampled, the
truth and the actuator positions, and ``HIL_SENSOR`` last; ``HIL_SENSOR`` completes the
frame. The home of the local NED frame is the first GPS fix. The flight-computer process,
log replay and the in-process closed loop all use this, so they see the same frames.

Nothing out of bounds gets through (:mod:`autopilot.mavlink.codec.field_bounds`): a
refused message is counted by the field that refused it (:attr:`FrameAssembler.refused`)
and changes nothing else. A refused ``AOA_SSA``, ``HIL_GPS`` or ``ACTUATOR_OUTPUT_STATUS``
leaves the last good one in place; a refused ``HIL_SENSOR`` leaves the vanes and fix
collected for the frame waiting for the real one (a forged frame slipped in between a
frame's messages must not take them away), unless they were what made it refused.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from autopilot.flight.lockstep import FrameAction, frame_action
from autopilot.mavlink import codec
from autopilot.mavlink.codec.field_bounds import FieldRefusedError
from autopilot.messages import SensorFrame

#: the key :attr:`FrameAssembler.refused` counts implausible frame times under
FRAME_TIME_FIELD = "HIL_SENSOR.time_usec"


class FrameAssembler:
    """Collects one frame's messages; hands out the frame when ``HIL_SENSOR`` arrives."""

    def __init__(self, surface_limits_rad: np.ndarray) -> None:
        self.limits_rad = np.asarray(surface_limits_rad, dtype=float)
        self.home: codec.GeoOrigin | None = None
        self._vanes: Any = None
        self._gps: Any = None
        self.positions_rad: np.ndarray | None = None  #: last reported surface positions
        self.throttle_frac: float | None = None  #: last reported throttle
        self.accepted_us: int | None = None  #: time of the newest frame accepted, us
        self.refused: Counter[str] = Counter()  #: refused messages, by ``MESSAGE.field``

    @property
    def pending_empty(self) -> bool:
        """True if no vanes or fix wait for their frame's ``HIL_SENSOR``."""
        return self._vanes is None and self._gps is None

    def drop_pending(self) -> None:
        """Forget the vanes and fix collected for a frame that turned out to be a resend."""
        self._vanes = self._gps = None

    def add(self, msg: Any) -> SensorFrame | None:
        """Take one plant-link message; return the completed frame on ``HIL_SENSOR``.

        No lockstep decision is made here (see :meth:`complete`): every ``HIL_SENSOR``
        whose fields are in bounds completes a frame; a refused one returns None.
        """
        kind = msg.get_type()
        try:
            if kind == "HIL_SENSOR":
                frame = self._assemble(codec.decode_hil_sensor(msg))
                if frame is not None:
                    self.drop_pending()
                return frame
            self._take(kind, msg)
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
        return None

    def complete(self, msg: Any, answered_us: int | None) -> tuple[FrameAction, SensorFrame | None]:
        """Take a ``HIL_SENSOR`` and decide on its frame, as the flight computer does.

        Parameters
        ----------
        msg : MAVLink_hil_sensor_message
            The message that completes a frame.
        answered_us : int or None
            ``time_usec`` of the newest frame flown, us; None before any.

        Returns
        -------
        tuple of (FrameAction, SensorFrame or None)
            The frame's action (:func:`autopilot.flight.lockstep.frame_action` against
            the newest accepted frame), with the frame for FLY, which makes it the newest
            accepted. REFUSE (counted by field) for a field out of bounds or an implausible
            time, which leaves the vanes and fix collected for the real frame; for vanes
            or a fix implausibly timed for the frame, which drops them. RESEND and DROP
            use up the vanes and fix collected (they came with the resent frame).
        """
        try:
            samples = codec.decode_hil_sensor(msg)
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            return FrameAction.REFUSE, None
        time_us = samples[0].time_us
        action = frame_action(time_us, answered_us, self.accepted_us)
        if action == FrameAction.REFUSE:
            self.refused[FRAME_TIME_FIELD] += 1
            return action, None
        if action != FrameAction.FLY:
            self.drop_pending()
            return action, None
        frame = self._assemble(samples)
        if frame is None:
            return FrameAction.REFUSE, None
        self.drop_pending()
        self.accepted_us = time_us
        return action, frame

    def _assemble(self, samples: Any) -> SensorFrame | None:
        try:
            return codec.complete_frame(
                samples, aoa_ssa=self._vanes, hil_gps=self._gps, home=self.home
            )
        except FieldRefusedError as refused:
            self.refused[refused.field] += 1
            if refused.field.startswith("AOA_SSA."):
                self._vanes = None
            elif refused.field.startswith("HIL_GPS."):
                self._gps = None
            return None

    def _take(self, kind: str, msg: Any) -> None:
        """Keep one of a frame's other messages, each checked as it arrives."""
        if kind == "AOA_SSA":
            codec.decode_aoa_ssa(msg)
            self._vanes = msg
        elif kind == "HIL_GPS":
            home = self.home if self.home is not None else codec.home_from_hil_gps(msg)
            codec.decode_hil_gps(msg, home)
            self.home = home
            self._gps = msg
        elif kind == "ACTUATOR_OUTPUT_STATUS":
            self.positions_rad, self.throttle_frac = codec.decode_actuator_positions(
                msg, self.limits_rad
            )
