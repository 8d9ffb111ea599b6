"""GPS receiver: position and velocity fixes with white noise, delivered after a latency.

A fix is taken at time ``t`` (its ``time_us``) and arrives in the first frame at or after
``t + latency``. Fixes in flight are kept, oldest first, in a tuple owned by the caller's
state; at most one is delivered per frame (the oldest that is due), as a receiver's serial
link delivers them in order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Normal draws one fix takes: position N, E, D, then velocity N, E, D.
GPS_DRAWS = 6


@dataclass(frozen=True, slots=True)
class GpsParams:
    """Fix rate, latency and error model of a GPS receiver."""

    period_us: int  #: time between fixes, us, a multiple of the IMU period
    latency_us: int  #: delay from taking a fix to delivering it, us, >= 0
    position_horizontal_sigma_m: float  #: white noise, north and east each, m, >= 0
    position_vertical_sigma_m: float  #: white noise, down, m, >= 0
    velocity_horizontal_sigma_m_s: float  #: white noise, north and east each, m/s, >= 0
    velocity_vertical_sigma_m_s: float  #: white noise, down, m/s, >= 0

    def __post_init__(self) -> None:
        if self.period_us <= 0 or self.latency_us < 0:
            raise ValueError(
                f"GPS period_us must be > 0 and latency_us >= 0, got "
                f"{self.period_us}, {self.latency_us}"
            )
        for name in (
            "position_horizontal_sigma_m",
            "position_vertical_sigma_m",
            "velocity_horizontal_sigma_m_s",
            "velocity_vertical_sigma_m_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"GPS {name} must be finite and >= 0, got {value}")
