"""Wire conventions both codecs must agree on: geodesy, units and scalings, channels.

The plant encodes what the flight computer decodes, each with its own codec and its own
dialect module; these are the numbers both sides of the link must read the same way. The
HIL messages are body FRD and earth NED; positions travel as latitude/longitude by a
flat-earth projection about a :class:`GeoOrigin` with the WGS-84 radii at its latitude.
Everything here is pure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba

WGS84_A_M = 6378137.0  #: WGS-84 semi-major axis, m
WGS84_E2 = 6.69437999014e-3  #: WGS-84 first eccentricity squared
STANDARD_GRAVITY_M_S2 = 9.80665  #: 1 g, m/s^2 (the "G" of the accelerations' mG)
SEA_LEVEL_DENSITY_KG_M3 = 1.225  #: ISA sea-level density, the equivalent airspeed's reference
CELSIUS_ZERO_K = 273.15  #: 0 degC, K (temperatures travel in degC)
PA_PER_HPA = 100.0  #: pressures travel in hPa
N_SURFACES = 3  #: controls[0..2] / actuator[0..2]: elevator, aileron, rudder, by their limits
THROTTLE_CHANNEL = 3  #: HIL_ACTUATOR_CONTROLS.controls[3] / ACTUATOR_OUTPUT_STATUS.actuator[3]
GPS_FIX_3D = 3  #: HIL_GPS.fix_type of a 3D fix


@dataclass(frozen=True, slots=True)
class GeoOrigin:
    """Geodetic position of the origin of a local NED frame (the plant's, at sea level)."""

    lat_deg: float  #: latitude, deg, (-90, 90)
    lon_deg: float  #: longitude, deg, [-180, 180]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 < self.lat_deg < 90.0):
            raise ValueError(f"origin latitude {self.lat_deg} deg must be in (-90, 90)")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"origin longitude {self.lon_deg} deg must be in [-180, 180]")


@numba.njit(cache=True)
def earth_radii_m(lat_deg: float) -> tuple[float, float]:
    """WGS-84 radii of curvature at a latitude (compiled: the frame steps call it too).

    Parameters
    ----------
    lat_deg : float
        Geodetic latitude, deg.

    Returns
    -------
    tuple of float
        (meridian radius M, prime-vertical radius N), m; 1 rad of latitude is M metres
        north, 1 rad of longitude is N cos(lat) metres east.
    """
    s = math.sin(math.radians(lat_deg))
    w = 1.0 - WGS84_E2 * s * s
    return WGS84_A_M * (1.0 - WGS84_E2) / w**1.5, WGS84_A_M / math.sqrt(w)


def clip_int(value: float, low: int, high: int) -> int:
    """Nearest integer, saturated to [low, high]; NaN gives 0.

    Parameters
    ----------
    value : float
        Any number.
    low, high : int
        The integer field's range.

    Returns
    -------
    int
        The value to put in the field.
    """
    if math.isnan(value):
        return 0
    return int(min(max(round(value), low), high))


def expect_message(msg: Any, msg_id: int) -> None:
    """Refuse a message of the wrong type (a programming error, not bad data).

    Parameters
    ----------
    msg : MAVLink_message
        The message (of any dialect).
    msg_id : int
        The id it must have.

    Raises
    ------
    TypeError
        If it has another id.
    """
    if msg.get_msgId() != msg_id:
        raise TypeError(f"expected MAVLink message id {msg_id}, got {msg.get_type()}")
