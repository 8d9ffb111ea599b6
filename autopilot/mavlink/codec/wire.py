"""Wire conventions shared by the autopilot's codec modules: units, limits, geodesy, helpers.

Everything here is pure. ``dialect()`` is the vehicle's generated pymavlink module
(:func:`autopilot.mavlink.dialect.load_dialect`, memoised).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from autopilot.mavlink.dialect import load_dialect
from autopilot.messages import FloatArray

WGS84_A_M = 6378137.0  #: WGS-84 semi-major axis, m
WGS84_E2 = 6.69437999014e-3  #: WGS-84 first eccentricity squared
STANDARD_GRAVITY_M_S2 = 9.80665  #: 1 g, m/s^2 (the "G" of mG)
SEA_LEVEL_DENSITY_KG_M3 = 1.225  #: ISA sea-level density, for equivalent airspeed
CELSIUS_ZERO_K = 273.15  #: 0 degC, K
PA_PER_HPA = 100.0
N_SURFACES = 3  #: elevator, aileron, rudder
N_CONTROLS = 16  #: length of HIL_ACTUATOR_CONTROLS.controls
THROTTLE_CHANNEL = 3  #: controls[3] / actuator[3] = throttle, 0..1
GPS_FIX_3D = 3

#: MAVLink message and field types are the dialect module's; annotated loosely here.
MavlinkMessage = Any

# Stock MAVLink values the flight computer's protocol code compares with (checked against
# the dialect in the tests), so that it need not load the dialect to name them.
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_TEMPORARILY_REJECTED = 1
MAV_RESULT_DENIED = 2
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_FAILED = 4
STATUSTEXT_MAX_CHARS = 50
PARAM_ID_MAX_CHARS = 16


def dialect() -> ModuleType:
    """The vehicle's generated MAVLink 2 module (memoised).

    Returns
    -------
    ModuleType
        :func:`autopilot.mavlink.dialect.load_dialect`.
    """
    return load_dialect()


@dataclass(frozen=True, slots=True)
class GeoOrigin:
    """Geodetic position of the autopilot's home (the origin of its local NED frame)."""

    lat_deg: float  #: latitude, deg, (-90, 90)
    lon_deg: float  #: longitude, deg, [-180, 180]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 < self.lat_deg < 90.0):
            raise ValueError(f"home latitude {self.lat_deg} deg must be in (-90, 90)")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"home longitude {self.lon_deg} deg must be in [-180, 180]")


def earth_radii_m(lat_deg: float) -> tuple[float, float]:
    """WGS-84 radii of curvature at a latitude.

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


def lat_lon_to_ned_m(lat_deg: float, lon_deg: float, home: GeoOrigin) -> tuple[float, float]:
    """Flat-earth north and east offsets of a position from ``home``.

    Parameters
    ----------
    lat_deg, lon_deg : float
        Position, deg.
    home : GeoOrigin
        Origin of the local frame.

    Returns
    -------
    tuple of float
        (north, east), m; the longitude difference is wrapped to [-180, 180) deg first.
    """
    meridian_m, prime_vertical_m = earth_radii_m(home.lat_deg)
    dlon_deg = (lon_deg - home.lon_deg + 180.0) % 360.0 - 180.0
    return (
        math.radians(lat_deg - home.lat_deg) * meridian_m,
        math.radians(dlon_deg) * prime_vertical_m * math.cos(math.radians(home.lat_deg)),
    )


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


def as_vector(values: Sequence[float]) -> FloatArray:
    """A float64 array of wire values (float32 fields, integer lists).

    Parameters
    ----------
    values : sequence of float
        The values.

    Returns
    -------
    FloatArray
        (n,) float64.
    """
    return np.array([float(v) for v in values], dtype=np.float64)


def surface_limits(limits_rad: Sequence[float] | FloatArray) -> FloatArray:
    """Checked (elevator, aileron, rudder) position limits.

    Parameters
    ----------
    limits_rad : sequence of float
        (3,) limits, rad.

    Returns
    -------
    FloatArray
        (3,) limits, rad.

    Raises
    ------
    ValueError
        Unless there are three positive limits.
    """
    limits = as_vector(limits_rad)
    if limits.shape != (N_SURFACES,) or not np.all(limits > 0.0):
        raise ValueError(
            f"need 3 positive surface limits (elevator, aileron, rudder), got {tuple(limits_rad)}"
        )
    return limits


def expect_message(msg: MavlinkMessage, msg_id: int) -> None:
    """Refuse a message of the wrong type (a programming error, not bad data).

    Parameters
    ----------
    msg : MAVLink_message
        The message.
    msg_id : int
        The id it must have.

    Raises
    ------
    TypeError
        If it has another id.
    """
    if msg.get_msgId() != msg_id:
        raise TypeError(f"expected MAVLink message id {msg_id}, got {msg.get_type()}")


def geo_position(lat_e7: int, lon_e7: int, alt_mm: int, home: GeoOrigin | None) -> FloatArray:
    """Local NED position of a wire position.

    Parameters
    ----------
    lat_e7, lon_e7 : int
        Latitude and longitude, 1e-7 deg.
    alt_mm : int
        Altitude MSL, mm.
    home : GeoOrigin or None
        Origin of the local frame; ``None`` puts it at the position itself.

    Returns
    -------
    FloatArray
        (3,) north, east, down, m; down = -altitude MSL.
    """
    lat_deg, lon_deg = lat_e7 * 1e-7, lon_e7 * 1e-7
    if home is None:
        north_m = east_m = 0.0
    else:
        north_m, east_m = lat_lon_to_ned_m(lat_deg, lon_deg, home)
    return np.array([north_m, east_m, -alt_mm * 1e-3])
