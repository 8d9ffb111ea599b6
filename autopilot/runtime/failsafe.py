"""Failsafe decisions of the flight computer: which target to fly, and what to announce.

Pure bookkeeping on ages the shell measures (wall-clock seconds since the last sensor
frame and since the ground station was last heard). It never touches a socket.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import IntEnum


class FlightMode(IntEnum):
    """Modes reported in ``F16_CONTROLLER_STATUS.mode`` (same values as the dialect)."""

    NORMAL = 0  #: flying the ground station's target
    HOLD = 1  #: a link is stale: holding the last target (and surfaces, without frames)
    WINGS_LEVEL = 2  #: stale for long: wings level at the trim angle of attack


@dataclass(frozen=True, slots=True)
class FailsafeTimes:
    """When each failsafe acts, s of wall-clock silence."""

    sensor_hold_s: float  #: frames older than this: hold, health bits cleared, > 0
    sensor_wings_level_s: float  #: frames older than this: wings level, > sensor_hold_s
    gcs_hold_s: float  #: ground station silent this long: hold the last target, > 0
    gcs_wings_level_s: float  #: ground station silent this long: wings level, > gcs_hold_s


@dataclass(frozen=True, slots=True)
class FailsafeState:
    """What the failsafes have decided so far."""

    sensor_mode: FlightMode = FlightMode.NORMAL  #: decision on sensor-frame age
    gcs_mode: FlightMode = FlightMode.NORMAL  #: decision on ground-station silence

    @property
    def mode(self) -> FlightMode:
        """The stricter of the two decisions."""
        return max(self.sensor_mode, self.gcs_mode)


def _level(age_s: float | None, hold_s: float, wings_s: float) -> FlightMode:
    if age_s is None or age_s < hold_s:
        return FlightMode.NORMAL
    return FlightMode.WINGS_LEVEL if age_s >= wings_s else FlightMode.HOLD


def update_failsafe(
    state: FailsafeState, sensor_age_s: float | None, gcs_age_s: float | None, times: FailsafeTimes
) -> tuple[FailsafeState, list[tuple[int, str]]]:
    """Decide the modes from the link ages; return the announcements of any change.

    Parameters
    ----------
    state : FailsafeState
        Previous decisions.
    sensor_age_s : float or None
        Seconds since the last new sensor frame; ``None`` before the first.
    gcs_age_s : float or None
        Seconds since the ground station was last heard; ``None`` before the first.
    times : FailsafeTimes
        Thresholds.

    Returns
    -------
    tuple
        New state and a list of ``(MAV_SEVERITY, text)`` for STATUSTEXT.
    """
    sensor = _level(sensor_age_s, times.sensor_hold_s, times.sensor_wings_level_s)
    gcs = _level(gcs_age_s, times.gcs_hold_s, times.gcs_wings_level_s)
    notes: list[tuple[int, str]] = []
    critical, notice = 2, 5
    if sensor != state.sensor_mode:
        if sensor == FlightMode.HOLD:
            notes.append((critical, f"sensor frames stale {sensor_age_s:.1f} s: holding"))
        elif sensor == FlightMode.WINGS_LEVEL:
            notes.append((critical, "sensor frames lost: wings level at trim alpha"))
        else:
            notes.append((notice, "sensor frames back"))
    if gcs != state.gcs_mode:
        if gcs == FlightMode.HOLD:
            notes.append((critical, f"GCS silent {gcs_age_s:.1f} s: holding last target"))
        elif gcs == FlightMode.WINGS_LEVEL:
            notes.append((critical, "GCS lost: wings level at trim alpha"))
        else:
            notes.append((notice, "GCS link back"))
    return replace(state, sensor_mode=sensor, gcs_mode=gcs), notes
