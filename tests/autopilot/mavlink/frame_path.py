"""The flight computer's frame path, message by message, for the plant-link tests.

The one decoder of the plant's frame messages is compiled
(``autopilot.mavlink.codec.frame_messages``, driven through
``autopilot.flight.onboard.Onboard``); :class:`FrameAssembler` gives it the words of the
assembler it replaced (``add``, ``complete``, ``refused``, ``home``...), and
:func:`frame_of` is the frame a fresh flight computer assembles from a frame's messages.

Messages are handed over as received: parsed pymavlink messages whose bytes
(``get_msgbuf``) are a clean frame from the plant's identity (:data:`PLANT_IDS`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as stock

from autopilot.config import flight_law, load_autopilot_config
from autopilot.flight import link_frame
from autopilot.flight.lockstep import FrameAction
from autopilot.flight.onboard import Onboard
from autopilot.flight.step import initial_flight_state, samples_of
from autopilot.mavlink.codec import frame_messages as fm
from autopilot.mavlink.dialect import load_dialect
from autopilot.messages import SensorFrame
from simlink.wire import GPS_FIX_3D, GeoOrigin

LIMITS_RAD = np.radians([25.0, 21.5, 30.0])  # the plant's elevator, aileron, rudder limits
PLANT_IDS = (1, 51)  #: the plant's system and component (the plant link is pinned to them)
FRAME_TIME_FIELD = "HIL_SENSOR.time_usec"  #: what an implausible frame time is counted by
_ACTIONS = {
    fm.FRAME: FrameAction.FLY,
    fm.RESEND: FrameAction.RESEND,
    fm.DROP: FrameAction.DROP,
    fm.REFUSE: FrameAction.REFUSE,
}


class FrameAssembler:
    """The flight computer's frame path, message by message, in the assembler's words."""

    _config = load_autopilot_config()

    def __init__(self, limits_rad=LIMITS_RAD):
        self.onboard = Onboard(
            flight_law(self._config),
            initial_flight_state(self._config.estimator),
            load_dialect(),
            limits_rad,
            (*PLANT_IDS, 1, 1),
        )
        self.refused = self.onboard.refused

    def add(self, msg):
        """Take one message; the frame it completes (its samples), or None."""
        return self.complete(msg, self.onboard.stepped_us)[1]

    def complete(self, msg, answered_us):
        """Take one message with ``answered_us`` the frame answered last: (action, frame)."""
        k = self.onboard.link[0]
        k.has_stepped = answered_us is not None
        k.stepped_us = answered_us or 0
        code = self.onboard.take(bytes(msg.get_msgbuf()), None, 0)
        if code == link_frame.DECLINED:  # not a clean plant message: the test is wrong
            raise AssertionError(f"the plant link declined the {msg.get_type()} frame")
        if code == fm.FRAME:
            return FrameAction.FLY, samples_of(self.onboard.flight.frame)
        return _ACTIONS.get(code), None

    @property
    def positions_rad(self):
        return np.array(self.onboard.link[0].reported[:3])

    @property
    def throttle_frac(self):
        return float(self.onboard.link[0].reported[3])

    @property
    def home(self):
        k = self.onboard.link[0]
        return (k.home[fm.H_LAT], k.home[fm.H_LON]) if k.home_set else None

    @property
    def accepted_us(self):
        k = self.onboard.link[0]
        return int(k.accepted_us) if k.has_accepted else None


def home_fix(home: GeoOrigin):
    """A ``HIL_GPS`` 3-D fix at ``home`` (altitude 0), packed from the plant's identity."""
    msg = stock.MAVLink_hil_gps_message(
        time_usec=0,
        fix_type=GPS_FIX_3D,
        lat=round(home.lat_deg * 1e7),
        lon=round(home.lon_deg * 1e7),
        alt=0,
        eph=65535,
        epv=65535,
        vel=0,
        vn=0,
        ve=0,
        vd=0,
        cog=65535,
        satellites_visible=12,
    )
    msg.pack(stock.MAVLink(None, srcSystem=PLANT_IDS[0], srcComponent=PLANT_IDS[1]))
    return msg


def frame_of(messages: Iterable, home: GeoOrigin | None = None) -> SensorFrame | None:
    """The frame a fresh flight computer assembles from one frame's received messages.

    Parameters
    ----------
    messages : iterable of MAVLink_message
        The frame's messages as received (``AOA_SSA``, ``HIL_GPS``,
        ``ACTUATOR_OUTPUT_STATUS``... and ``HIL_SENSOR`` last), from the plant's identity.
    home : GeoOrigin, optional
        The home of the local NED frame. The home is the first fix the flight computer
        takes, so a fix at ``home`` (to the wire's 1e-7 deg) is taken first; the messages'
        own ``HIL_GPS``, which must be among them, replaces it for the frame. Default: the
        home is the messages' own first fix.

    Returns
    -------
    SensorFrame or None
        The completed frame's samples (``step.samples_of``: every sample stamped with the
        frame time, the fix with its own); None if no frame was completed (refused).
    """
    messages = list(messages)
    assembler = FrameAssembler()
    if home is not None:
        if not any(m.get_type() == "HIL_GPS" for m in messages):
            raise ValueError("a home needs the frame's own HIL_GPS to replace its fix")
        assembler.add(home_fix(home))
    frame = None
    for msg in messages:
        completed = assembler.add(msg)
        if completed is not None:
            frame = completed
    return frame
