"""The parameter protocol's table: MAVLink parameter names mapped onto the flight law.

The list is fixed at start (its order and count never change after a ground station has
read it). Each entry names the packed gain it sets, its unit (angles are exchanged in
degrees, as people type them, and converted here once) and its range, which is the
config loader's (``autopilot.control.gains`` states each once); a ``PARAM_SET`` outside
the range is refused and the current value is sent back unchanged. Beyond the ranges, a
set is refused if it breaks a condition that involves other values: the NTD's sub-step
must resolve its boundary layer (``h sqrt(gamma/delta) < 1``), and the TSMC-only gains
cannot be set while the baseline flies (they are listed, and read 0, all the same, so the
list does not depend on the controller).

A set takes effect at the next step. A surface limit (``LIM_*``) moves the controller's
clip and anti-windup limit and the onboard actuator model's position limit together. A
change of an observer gain (``NDO_L1``, ``NDO_L2``) while the controller is engaged is
made bumpless by :func:`autopilot.flight.step.retune_state`, which
:func:`autopilot.flight.step.flight_step` applies before the first step with the new gains.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from autopilot.control import gains as cg
from autopilot.control import layout
from autopilot.control.actuator_model import ActuatorModelParams
from autopilot.control.tracking_differentiator import substep_ratio
from autopilot.errors import Interval
from autopilot.flight.step import FlightLaw
from simlink.config import ConfigError


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter: where it lives, its unit and its valid range (the config's)."""

    name: str  #: MAVLink param_id, at most 16 characters
    index: int  #: index into the packed gains (``layout.GN_*``)
    unit: str  #: unit of the exchanged value
    allowed: Interval  #: the config's range of the SI value (``autopilot.control.gains``)
    #: the config key the value starts from (``configs/autopilot.toml``); ``[i]`` names
    #: element i of a vector, ``{law}`` the flying controller's section
    key: str
    to_si: float = 1.0  #: exchanged value times this is the packed SI value
    tsmc_only: bool = False  #: True: has no effect on the baseline (sets refused there)

    def in_range(self, value: float) -> bool:
        """Whether ``value`` (exchanged unit) is finite and inside the config's range.

        Parameters
        ----------
        value : float
            The value as a ground station sends it, in :attr:`unit` (degrees for ``LIM_*``).

        Returns
        -------
        bool
            True if finite and ``value * to_si`` lies in :attr:`allowed`.
        """
        return math.isfinite(value) and self.allowed.contains(value * self.to_si)

    def range_text(self) -> str:
        """The range in the exchanged unit, e.g. ``in (0, 34.37] deg`` or ``> 1 1/s``."""
        return self.allowed.text(1.0 / self.to_si, self.unit).removeprefix("must be ")


def _axes(
    prefix: str,
    base: slice,
    suffixes: tuple[str, str, str],
    unit: str,
    allowed: Interval,
    key: str,
    tsmc_only: bool = False,
) -> list[Param]:
    return [
        Param(f"{prefix}_{s}", base.start + i, unit, allowed, f"{key}[{i}]", 1.0, tsmc_only)
        for i, s in enumerate(suffixes)
    ]


_X1, _X2 = ("AOA", "SSA", "ROLL"), ("P", "Q", "R")
_DEG = math.pi / 180.0
_LIMITS = ("ELEV_DEG", "AIL_DEG", "RUD_DEG")

#: The gains and limits a ground station may read and set, in this order. Each range is
#: the config's (``autopilot.control.gains``), so a value the config would refuse is
#: refused here too; k1 > 1, k2 > 0 and k3 > 0 are the paper's conditions.
PARAMS: tuple[Param, ...] = (
    *_axes("CTL_K1", layout.GN_K1, _X1, "1/s", cg.K1_RANGE, "control.{law}.k1"),
    *_axes("CTL_K2", layout.GN_K2, _X2, "1/s^2", cg.K2_RANGE, "control.{law}.k2"),
    *_axes("TSMC_K3", layout.GN_K3, _X2, "rad/s^3", cg.K3_RANGE, "control.tsmc.k3", tsmc_only=True),
    *_axes(
        "TSMC_A",
        layout.GN_A,
        _X2,
        "s^(rho1/rho2)",
        cg.SURFACE_COEFFICIENT_RANGE,
        "control.tsmc.surface_coefficient",
        tsmc_only=True,
    ),
    Param("NTD_GAMMA", layout.GN_NTD_GAMMA, "rad/s^3", cg.NTD_GAMMA_RANGE, "control.ntd.gamma"),
    Param("NTD_DELTA", layout.GN_NTD_DELTA, "rad/s", cg.NTD_DELTA_RANGE, "control.ntd.delta"),
    Param("NDO_L1", layout.GN_L1, "1/s", cg.NDO_OUTER_RANGE, "control.ndo.outer_gain_1_s"),
    Param("NDO_L2", layout.GN_L2, "1/s", cg.NDO_INNER_RANGE, "control.ndo.inner_gain_1_s"),
    Param(
        "CF_WN",
        layout.GN_CF_WN,
        "rad/s",
        cg.CF_WN_RANGE,
        "control.command_filter.natural_frequency_rad_s",
    ),
    Param(
        "CF_ZETA", layout.GN_CF_ZETA, "", cg.CF_ZETA_RANGE, "control.command_filter.damping_ratio"
    ),
    *[
        Param(
            f"LIM_{s}",
            layout.GN_LIMIT.start + i,
            "deg",
            cg.SURFACE_LIMIT_RANGE_RAD,
            f"control.limits.{axis}_deg",
            _DEG,
        )
        for i, (s, axis) in enumerate(zip(_LIMITS, cg.SURFACE_AXES, strict=True))
    ],
)
_BY_NAME = {p.name: i for i, p in enumerate(PARAMS)}


class ParamError(ValueError):
    """A parameter name that does not exist or a value that is refused."""


def param_index(name: str) -> int:
    """Position of ``name`` in :data:`PARAMS`.

    Parameters
    ----------
    name : str
        MAVLink ``param_id``.

    Returns
    -------
    int
        Index into :data:`PARAMS` (the MAVLink ``param_index``).

    Raises
    ------
    ParamError
        If no parameter has that name.
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ParamError(f"unknown parameter {name!r}") from None


def param_value(law: FlightLaw, index: int) -> float:
    """The current value of parameter ``index`` in its exchanged unit.

    Parameters
    ----------
    law : FlightLaw
        The law flying; its packed gains hold the SI value.
    index : int
        Index into :data:`PARAMS`.

    Returns
    -------
    float
        The value in the parameter's exchanged unit (degrees for ``LIM_*``).
    """
    p = PARAMS[index]
    return float(law.gains[p.index] / p.to_si)


def ntd_step_ratio(gains: layout.FloatArray, dt_s: float) -> float:
    """The NTD's sub-step ratio ``h sqrt(gamma/delta)`` of packed gains at step ``dt_s``.

    See :func:`autopilot.control.tracking_differentiator.substep_ratio`.

    Parameters
    ----------
    gains : FloatArray
        (N_GAINS,) packed gains, layout ``layout.GN_*``.
    dt_s : float
        Control step, s.

    Returns
    -------
    float
        The dimensionless ratio; the NTD resolves its boundary layer below 1.
    """
    g = layout.gains_view(gains)
    return substep_ratio(float(g.ntd_gamma), float(g.ntd_delta), int(g.ntd_substeps), dt_s)


def _actuator_with_limit(
    actuator: layout.FloatArray, axis: int, limit_rad: float
) -> layout.FloatArray:
    """The packed onboard actuator model with one surface's position limit changed."""
    params = ActuatorModelParams.from_packed(actuator)
    limits = params.position_limits.as_array()
    limits[axis] = limit_rad
    try:
        params = dataclasses.replace(
            params, position_limits=cg.SurfaceLimits(*(float(v) for v in limits))
        )
    except ConfigError as exc:
        raise ParamError(str(exc)) from None
    return params.packed


def set_param(law: FlightLaw, name: str, value: float) -> FlightLaw:
    """A copy of ``law`` with one parameter changed (takes effect at the next step).

    A ``LIM_*`` changes the controller's limit and the onboard actuator model's position
    limit of that surface. An observer gain change needs
    :func:`autopilot.flight.step.retune_state` on the flight's state to be bumpless
    (``flight_step`` does that).

    Parameters
    ----------
    law : FlightLaw
        The law flying.
    name : str
        MAVLink ``param_id``, one of :data:`PARAMS`.
    value : float
        New value in the parameter's exchanged unit (degrees for ``LIM_*``).

    Returns
    -------
    FlightLaw
        ``law`` with the packed gain (and, for ``LIM_*``, the actuator model) changed.

    Raises
    ------
    ParamError
        If the name is unknown, the value is not finite or outside the range, a TSMC-only
        gain is set while the baseline flies, or the NTD would become unresolved
        (``h sqrt(gamma/delta) >= 1``). The message says why.
    """
    p = PARAMS[param_index(name)]
    if not p.in_range(value):
        raise ParamError(f"{name} = {value:g} refused: {p.range_text()}")
    if p.tsmc_only and law.controller != "tsmc":
        raise ParamError(f"{name} refused: TSMC only, {law.controller} flies")
    gains = np.array(law.gains)
    gains[p.index] = value * p.to_si
    if p.index in (layout.GN_NTD_GAMMA, layout.GN_NTD_DELTA):
        ratio = ntd_step_ratio(gains, law.dt_s)
        if not ratio < 1.0:
            raise ParamError(f"{name} = {value:g} refused: h sqrt(g/d) = {ratio:.2f} >= 1")
    gains.setflags(write=False)
    actuator = law.actuator
    limits = layout.GN_LIMIT
    if limits.start <= p.index < limits.stop:
        actuator = _actuator_with_limit(actuator, p.index - limits.start, value * p.to_si)
    return dataclasses.replace(law, gains=gains, actuator=actuator)
