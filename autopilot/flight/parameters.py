"""The parameter protocol's table: MAVLink parameter names mapped onto the flight law.

The list is fixed at start (its order and count never change after a ground station has
read it). Each entry names the packed gain it sets, its unit (angles are exchanged in
degrees, as people type them, and converted here once) and its range; a ``PARAM_SET``
outside the range is refused and the current value is sent back unchanged.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from autopilot.control import types as ct
from autopilot.flight.step import FlightLaw


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter: where it lives, its unit and its valid range (in exchanged units)."""

    name: str  #: MAVLink param_id, at most 16 characters
    index: int  #: index into the packed gains (``types.GN_*``)
    unit: str  #: unit of the exchanged value
    low: float  #: smallest accepted value
    high: float  #: largest accepted value
    to_si: float = 1.0  #: exchanged value times this is the packed SI value


def _axes(prefix: str, base: slice, suffixes: tuple[str, str, str], unit: str, low: float,
          high: float, to_si: float = 1.0) -> list[Param]:
    return [Param(f"{prefix}_{s}", base.start + i, unit, low, high, to_si)
            for i, s in enumerate(suffixes)]


_X1, _X2 = ("AOA", "SSA", "ROLL"), ("P", "Q", "R")
_DEG = math.pi / 180.0

#: The gains and limits a ground station may read and set, in this order.
PARAMS: tuple[Param, ...] = (
    *_axes("CTL_K1", ct.GN_K1, _X1, "1/s", 1.0, 100.0),
    *_axes("CTL_K2", ct.GN_K2, _X2, "1/s^2", 0.0, 100.0),
    *_axes("TSMC_K3", ct.GN_K3, _X2, "rad/s^3", 0.0, 10.0),
    *_axes("TSMC_A", ct.GN_A, _X2, "s^(rho1/rho2)", 1e-3, 100.0),
    Param("NTD_GAMMA", ct.GN_NTD_GAMMA, "rad/s^3", 1.0, 1e4),
    Param("NTD_DELTA", ct.GN_NTD_DELTA, "rad/s", 1e-4, 1.0),
    Param("NDO_L1", ct.GN_L1, "1/s", 0.26, 100.0),
    Param("NDO_L2", ct.GN_L2, "1/s", 0.01, 100.0),
    Param("CF_WN", ct.GN_CF_WN, "rad/s", 0.1, 50.0),
    Param("CF_ZETA", ct.GN_CF_ZETA, "", 0.05, 0.99),
    *_axes("LIM", ct.GN_LIMIT, ("ELEV_DEG", "AIL_DEG", "RUD_DEG"), "deg", 1.0, 34.0, _DEG),
)
_BY_NAME = {p.name: i for i, p in enumerate(PARAMS)}


class ParamError(ValueError):
    """A parameter name that does not exist or a value outside its range."""


def param_index(name: str) -> int:
    """Position of ``name`` in :data:`PARAMS` (raises :class:`ParamError` if unknown)."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ParamError(f"unknown parameter {name!r}") from None


def param_value(law: FlightLaw, index: int) -> float:
    """The current value of parameter ``index`` in its exchanged unit."""
    p = PARAMS[index]
    return float(law.gains[p.index] / p.to_si)


def set_param(law: FlightLaw, name: str, value: float) -> FlightLaw:
    """A copy of ``law`` with one parameter changed (takes effect at the next step).

    Raises
    ------
    ParamError
        If the name is unknown or the value is not finite or outside the range.
    """
    p = PARAMS[param_index(name)]
    if not math.isfinite(value) or not p.low <= value <= p.high:
        raise ParamError(f"{name} = {value} refused: range [{p.low:g}, {p.high:g}] {p.unit}")
    gains = np.array(law.gains)
    gains[p.index] = value * p.to_si
    gains.setflags(write=False)
    return dataclasses.replace(law, gains=gains)
