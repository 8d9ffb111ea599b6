"""Onboard actuator model: first-order lag with rate and position limits, per surface.

    delta' = clip(w (c - delta), -rate_limit, rate_limit),   c = clip(cmd, -pos, pos)

with w = 20.2 rad/s (1/0.0495 s) and the F-16 limits (elevator 25 deg, 60 deg/s;
aileron 21.5 deg, 80 deg/s; rudder 30 deg, 120 deg/s). Its output is the ACTUAL
deflection estimate the inner disturbance observer must be fed: feeding it the raw
commands would make the observer try to cancel the actuators' own dynamics.

The step is exact for a command held over it: a rate-limited ramp while
``w |c - delta| > rate_limit``, then the exponential approach.

References
----------
Stevens & Lewis, Aircraft Control and Simulation, App. A.4 (actuator data).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from autopilot.control.gains import SURFACE_AXES, SurfaceLimits
from autopilot.control.layout import FloatArray
from autopilot.errors import FieldError, Interval, check_elements, check_range


@dataclass(frozen=True, slots=True)
class ActuatorModelParams:
    """Parameters of the onboard actuator model (order elevator, aileron, rudder)."""

    bandwidth_rad_s: float  #: first-order lag corner, rad/s, (0, 200]
    position_limits: SurfaceLimits  #: position limits, rad
    rate_limits_rad_s: FloatArray  #: (3,) rate limits, rad/s, > 0 (inf: none)
    packed: FloatArray = field(init=False, repr=False, compare=False)  #: (7,) w, pos, rate

    def __post_init__(self) -> None:
        check_range("bandwidth_rad_s", self.bandwidth_rad_s, Interval(0.0, 200.0, unit="rad/s"))
        rates = np.array(self.rate_limits_rad_s, dtype=np.float64).reshape(-1)
        if rates.shape != (3,):
            raise FieldError(
                "rate_limits_rad_s", rates.shape, "must have 3 elements", got=f"shape {rates.shape}"
            )
        check_elements(
            "rate_limits_rad_s",
            rates,
            Interval(0.0, unit="rad/s", inf_ok=True),
            SURFACE_AXES,
            note="inf: no rate limit",
        )
        rates.setflags(write=False)
        object.__setattr__(self, "rate_limits_rad_s", rates)
        packed = np.concatenate([[self.bandwidth_rad_s], self.position_limits.as_array(), rates])
        packed.setflags(write=False)
        object.__setattr__(self, "packed", packed)

    @classmethod
    def from_packed(cls, packed: FloatArray) -> ActuatorModelParams:
        """The parameters back from their ``packed`` vector (bandwidth, positions, rates).

        Parameters
        ----------
        packed : FloatArray
            (7,) bandwidth (rad/s), elevator, aileron, rudder position limits (rad) and rate
            limits (rad/s), as :attr:`packed`.

        Returns
        -------
        ActuatorModelParams
            The validated parameters.

        Raises
        ------
        ConfigError
            If a value is out of its range.
        """
        return cls(
            float(packed[0]),
            SurfaceLimits(*(float(v) for v in packed[1:4])),
            np.array(packed[4:7], dtype=np.float64),
        )

    @property
    def rate_saturation_gap_rad(self) -> FloatArray:
        """(3,) |command - deflection| beyond which a servo runs at its rate limit, rad."""
        return self.rate_limits_rad_s / self.bandwidth_rad_s


@numba.njit(cache=True)
def _lag_one(delta: float, cmd: float, dt_s: float, w: float, rate: float) -> float:
    """Exact held-input step of one rate-limited first-order lag, rad."""
    err = cmd - delta
    sgn = 1.0 if err >= 0.0 else -1.0
    edge = rate / w
    if abs(err) <= edge:
        return cmd - err * math.exp(-w * dt_s)
    t_ramp = (abs(err) - edge) / rate
    if t_ramp >= dt_s:
        return delta + sgn * rate * dt_s
    return cmd - sgn * edge * math.exp(-w * (dt_s - t_ramp))


@numba.njit(cache=True)
def actuator_kernel(
    delta: FloatArray, cmd: FloatArray, dt_s: float, packed: FloatArray
) -> FloatArray:
    """Advance the three surfaces by ``dt_s`` with the commands held.

    Parameters
    ----------
    delta : numpy.ndarray
        (3,) current deflections [elevator, aileron, rudder], rad.
    cmd : numpy.ndarray
        (3,) commands, rad (clipped to the position limits first).
    dt_s : float
        Step, s.
    packed : numpy.ndarray
        (7,) ``ActuatorModelParams.packed``: bandwidth rad/s, 3 position limits rad,
        3 rate limits rad/s.

    Returns
    -------
    numpy.ndarray
        (3,) new deflections, rad.
    """
    out = np.empty(3)
    for i in range(3):
        lim = packed[1 + i]
        c = min(max(cmd[i], -lim), lim)
        out[i] = min(max(_lag_one(delta[i], c, dt_s, packed[0], packed[4 + i]), -lim), lim)
    return out
