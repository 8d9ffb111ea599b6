"""What the autopilot's codec modules share: its dialect, protocol values, geodesy helpers.

The conventions the plant's codec must agree with (WGS-84, standard gravity, the hPa and
degC scalings, the channels, :class:`~simlink.wire.GeoOrigin`) are :mod:`simlink.wire`'s.
Everything here is pure. ``dialect()`` is the vehicle's generated pymavlink module
(:func:`autopilot.mavlink.dialect.load_dialect`, memoised).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np

from autopilot.mavlink.dialect import load_dialect
from autopilot.messages import FloatArray
from simlink.wire import N_SURFACES, GeoOrigin, earth_radii_m

N_CONTROLS = 16  #: length of HIL_ACTUATOR_CONTROLS.controls

#: MAVLink message and field types are the dialect module's; annotated loosely here.
MavlinkMessage = Any

# Stock MAVLink values the flight computer's protocol code compares with (checked against
# the dialect in the tests), so that it need not load the dialect to name them.
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_SET_MESSAGE_INTERVAL = 511  #: common.xml; param 1 message id, param 2 interval us
MAV_CMD_REQUEST_MESSAGE = 512  #: common.xml; param 1 message id
MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520  #: common.xml (deprecated for REQUEST_MESSAGE)
AUTOPILOT_VERSION_ID = 148  #: common.xml ``AUTOPILOT_VERSION``'s message id
MAV_CMD_DO_CHANGE_SPEED = 178  #: common.xml; param 1 SPEED_TYPE, param 2 m/s, param 3 %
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


def as_vector(values: Sequence[float] | FloatArray) -> FloatArray:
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
