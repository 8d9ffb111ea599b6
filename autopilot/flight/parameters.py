"""The parameter protocol's table: MAVLink parameter names mapped onto the flight law.

The list is fixed at start (its order and count never change after a ground station has
read it). Each entry names the packed gain it sets, its unit (angles are exchanged in
degrees, as people type them, and converted here once) and its range; a ``PARAM_SET``
outside the range is refused and the current value is sent back unchanged. Beyond the
ranges, a set is refused if it breaks a condition that involves other values: the NTD's
sub-step must resolve its boundary layer (``h sqrt(gamma/delta) < 1``), and the TSMC-only
gains cannot be set while the baseline flies (they are listed, and read 0, all the same,
so the list does not depend on the controller).

A set takes effect at the next step. A surface limit (``LIM_*``) moves the controller's
clip and anti-windup limit and the onboard actuator model's position limit together. A
change of an observer gain (``NDO_L1``, ``NDO_L2``) while the controller is engaged is
made bumpless by :func:`retune_state`, which :func:`autopilot.flight.step.flight_step`
applies to its state before the first step with the new gains.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from autopilot.control import types as ct
from autopilot.control.actuator_model import ActuatorModelParams
from autopilot.control.tracking_differentiator import substep_ratio
from autopilot.errors import ConfigError
from autopilot.estimation import ekf

if TYPE_CHECKING:  # step.py imports this module (retune_state); no import cycle at run time
    from autopilot.flight.step import FlightLaw, FlightState


@dataclass(frozen=True, slots=True)
class Param:
    """One parameter: where it lives, its unit and its valid range (in exchanged units)."""

    name: str  #: MAVLink param_id, at most 16 characters
    index: int  #: index into the packed gains (``types.GN_*``)
    unit: str  #: unit of the exchanged value
    low: float  #: smallest accepted value (excluded if ``low_open``)
    high: float  #: largest accepted value
    to_si: float = 1.0  #: exchanged value times this is the packed SI value
    low_open: bool = False  #: True: the value must exceed ``low`` (a strict condition)
    tsmc_only: bool = False  #: True: has no effect on the baseline (sets refused there)

    def in_range(self, value: float) -> bool:
        """Whether ``value`` (exchanged unit) is finite and inside the range."""
        above = value > self.low if self.low_open else value >= self.low
        return math.isfinite(value) and above and value <= self.high

    def range_text(self) -> str:
        """The range as ``[low, high]`` or ``(low, high]``."""
        return f"{'(' if self.low_open else '['}{self.low:g}, {self.high:g}]"


def _axes(
    prefix: str,
    base: slice,
    suffixes: tuple[str, str, str],
    unit: str,
    low: float,
    high: float,
    to_si: float = 1.0,
    low_open: bool = False,
    tsmc_only: bool = False,
) -> list[Param]:
    return [
        Param(f"{prefix}_{s}", base.start + i, unit, low, high, to_si, low_open, tsmc_only)
        for i, s in enumerate(suffixes)
    ]


_X1, _X2 = ("AOA", "SSA", "ROLL"), ("P", "Q", "R")
_DEG = math.pi / 180.0

#: The gains and limits a ground station may read and set, in this order. The lower
#: bounds of k1 (> 1), k2 (> 0) and k3 (> 0) are the paper's conditions, strict as there.
PARAMS: tuple[Param, ...] = (
    *_axes("CTL_K1", ct.GN_K1, _X1, "1/s", 1.0, 100.0, low_open=True),
    *_axes("CTL_K2", ct.GN_K2, _X2, "1/s^2", 0.0, 100.0, low_open=True),
    *_axes("TSMC_K3", ct.GN_K3, _X2, "rad/s^3", 0.0, 10.0, low_open=True, tsmc_only=True),
    *_axes("TSMC_A", ct.GN_A, _X2, "s^(rho1/rho2)", 1e-3, 100.0, tsmc_only=True),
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
    """A parameter name that does not exist or a value that is refused."""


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


def ntd_step_ratio(gains: ct.FloatArray, dt_s: float) -> float:
    """The NTD's sub-step ratio ``h sqrt(gamma/delta)`` of packed gains at step ``dt_s``.

    See :func:`autopilot.control.tracking_differentiator.substep_ratio`.
    """
    return substep_ratio(
        float(gains[ct.GN_NTD_GAMMA]),
        float(gains[ct.GN_NTD_DELTA]),
        int(gains[ct.GN_NTD_SUBSTEPS]),
        dt_s,
    )


def _actuator_with_limit(actuator: ct.FloatArray, axis: int, limit_rad: float) -> ct.FloatArray:
    """The packed onboard actuator model with one surface's position limit changed."""
    params = ActuatorModelParams.from_packed(actuator)
    limits = params.position_limits.as_array()
    limits[axis] = limit_rad
    try:
        params = dataclasses.replace(
            params, position_limits=ct.SurfaceLimits(*(float(v) for v in limits))
        )
    except ConfigError as exc:
        raise ParamError(str(exc)) from None
    return params.packed


def set_param(law: FlightLaw, name: str, value: float) -> FlightLaw:
    """A copy of ``law`` with one parameter changed (takes effect at the next step).

    A ``LIM_*`` changes the controller's limit and the onboard actuator model's position
    limit of that surface. An observer gain change needs :func:`retune_state` on the
    flight's state to be bumpless (``flight_step`` does that).

    Raises
    ------
    ParamError
        If the name is unknown, the value is not finite or outside the range, a TSMC-only
        gain is set while the baseline flies, or the NTD would become unresolved
        (``h sqrt(gamma/delta) >= 1``). The message says why.
    """
    p = PARAMS[param_index(name)]
    if not p.in_range(value):
        raise ParamError(f"{name} = {value} refused: range {p.range_text()} {p.unit}")
    if p.tsmc_only and law.controller != "tsmc":
        raise ParamError(f"{name} refused: TSMC only, {law.controller} flies")
    gains = np.array(law.gains)
    gains[p.index] = value * p.to_si
    if p.index in (ct.GN_NTD_GAMMA, ct.GN_NTD_DELTA):
        ratio = ntd_step_ratio(gains, law.dt_s)
        if not ratio < 1.0:
            raise ParamError(f"{name} = {value:g} refused: h sqrt(g/d) = {ratio:.2f} >= 1")
    gains.setflags(write=False)
    actuator = law.actuator
    if ct.GN_LIMIT.start <= p.index < ct.GN_LIMIT.stop:
        actuator = _actuator_with_limit(actuator, p.index - ct.GN_LIMIT.start, value * p.to_si)
    return dataclasses.replace(law, gains=gains, actuator=actuator)


def _observer_shape(x: ct.FloatArray, c: float) -> ct.FloatArray:
    """``p(x) = c (x + x^3/3)``, as ``disturbance_observer.observer_shape`` computes it.

    Plain numpy: calling the compiled one from Python would compile a new signature at
    the first set in flight (a stall of the loop on a fresh install).
    """
    return c * (x + x * x * x / 3.0)


def retune_state(state: FlightState, law: FlightLaw) -> FlightState:
    """The flight state for flying on with ``law`` after its gains changed (pure).

    Each observer reads ``M_hat = z + p(x)`` with ``p = c (x + x^3/3)``, so a new gain
    scale ``c`` would move the estimate at once by ``(c_new - c_old)(x + x^3/3)``. Shifting
    ``z`` by ``p_old(x) - p_new(x)`` keeps ``M_hat`` where it was at the state ``x`` of the
    last control input (x1 = [alpha, beta, phi] for the outer observer, x2 = [p, q, r] for
    the inner one); from there the observer converges at its new rate.

    Parameters
    ----------
    state : FlightState
        The state after the last step; ``controller_gains`` are the gains it was flown
        with (None: unknown, nothing is shifted).
    law : FlightLaw
        The law about to fly, with the new gains.

    Returns
    -------
    FlightState
        ``state`` itself if the controller is not engaged; else with the observers
        shifted (where a gain scale changed and the last input is finite) and
        ``controller_gains`` set to ``law.gains``.
    """
    old, new = state.controller_gains, law.gains
    if state.controller is None:
        return state
    if old is None:
        return dataclasses.replace(state, controller_gains=new)
    changed = [
        (z, float(old[g]), float(new[g]))
        for z, g in ((ct.ST_Z1, ct.GN_L1), (ct.ST_Z2, ct.GN_L2))
        if old[g] != new[g]
    ]
    if not changed:
        return dataclasses.replace(state, controller_gains=new)
    # The last control input's x1 and x2: the estimate of the EKF state it was made from.
    last = ekf.estimate_of(state.estimator, law.estimator)
    x1 = np.array([last.alpha_rad, last.beta_rad, last.phi_rad])
    x2 = np.array(last.omega_b_rad_s, dtype=np.float64)
    controller = np.array(state.controller, dtype=np.float64)
    for z, c_old, c_new in changed:
        x = x1 if z == ct.ST_Z1 else x2
        if not np.isfinite(x).all():
            continue  # no input to hold the estimate at (the controller held, too)
        controller[z] = controller[z] + (_observer_shape(x, c_old) - _observer_shape(x, c_new))
    return dataclasses.replace(state, controller=controller, controller_gains=new)
