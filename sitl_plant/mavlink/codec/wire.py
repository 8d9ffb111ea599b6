"""What the plant's codec modules share: its dialect, integer fields, the lat/lon projection.

The conventions the flight computer's codec must agree with (WGS-84, standard gravity, the
hPa and degC scalings, the channels, :class:`~simlink.wire.GeoOrigin`) are
:mod:`simlink.wire`'s. Integers that would overflow their field saturate at its limits, and
a NaN sent in an integer field becomes 0 (float fields carry NaN as NaN).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from simlink.wire import GeoOrigin, clip_int, earth_radii_m
from sitl_plant.messages import FloatArray

#: The dialect the plant speaks (for its endpoint): stock ardupilotmega, MAVLink 2.
DIALECT = mavlink

UINT16_UNKNOWN = 65535  #: an unsigned 16-bit field's "unknown"
_INT16_MAX = 32767
_INT32_MAX = 2**31 - 1


def int16(value: float) -> int:
    """A signed 16-bit field: nearest integer, saturated to +-32767 (NaN gives 0)."""
    return clip_int(value, -_INT16_MAX, _INT16_MAX)


def uint16_known(value: float) -> int:
    """An unsigned 16-bit field whose 65535 means "unknown": saturate below it."""
    return clip_int(value, 0, UINT16_UNKNOWN - 1)


def ned_to_lat_lon_deg(north_m: float, east_m: float, origin: GeoOrigin) -> tuple[float, float]:
    """Flat-earth latitude and longitude of a NED offset from ``origin``.

    Parameters
    ----------
    north_m, east_m : float
        Offset from the origin, m, NED.
    origin : GeoOrigin
        Where the offset is measured from.

    Returns
    -------
    tuple of float
        (latitude, longitude), deg; longitude wrapped to [-180, 180).
    """
    meridian_m, prime_vertical_m = earth_radii_m(origin.lat_deg)
    lat_deg = origin.lat_deg + math.degrees(north_m / meridian_m)
    lon_deg = origin.lon_deg + math.degrees(
        east_m / (prime_vertical_m * math.cos(math.radians(origin.lat_deg)))
    )
    return lat_deg, (lon_deg + 180.0) % 360.0 - 180.0


def lat_lon_alt(position_ned_m: FloatArray, origin: GeoOrigin) -> tuple[int, int, int]:
    """The wire position of a NED position.

    Parameters
    ----------
    position_ned_m : FloatArray
        (3,) position from the origin, m, NED (the origin is at sea level).
    origin : GeoOrigin
        Latitude and longitude of the NED origin.

    Returns
    -------
    tuple of int
        (lat 1e-7 deg, lon 1e-7 deg, alt mm MSL); half an LSB is about 6 mm, 0.5 mm.
    """
    lat_deg, lon_deg = ned_to_lat_lon_deg(
        float(position_ned_m[0]), float(position_ned_m[1]), origin
    )
    return (
        clip_int(lat_deg * 1e7, -900_000_000, 900_000_000),
        clip_int(lon_deg * 1e7, -1_800_000_000, 1_800_000_000),
        clip_int(-1000.0 * float(position_ned_m[2]), -_INT32_MAX, _INT32_MAX),
    )
