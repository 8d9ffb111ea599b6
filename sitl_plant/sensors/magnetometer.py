"""Three-axis magnetometer: a constant earth field seen in body axes, plus bias and noise.

``field_b = R(q)^T field_ned + bias + noise``, where ``R(q)`` rotates body to NED. The bias
stands for the residual hard-iron error after calibration and is constant over a run.

References
----------
Stevens, Lewis & Johnson, *Aircraft Control and Simulation*, 3rd ed., eq. 1.8-16
(direction-cosine matrix of a quaternion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl_plant.messages import FloatArray

#: Normal draws one magnetometer sample takes: noise x, y, z.
MAG_DRAWS = 3


@dataclass(frozen=True, slots=True)
class MagParams:
    """Error model of a magnetometer triad, and the field it measures."""

    period_us: int  #: sample period, us, a multiple of the IMU period
    earth_field_ned_gauss: FloatArray  #: (3,) earth field, gauss, NED
    noise_sigma_gauss: float  #: per-sample white noise per axis, gauss, >= 0
    bias_sigma_gauss: float  #: turn-on (hard-iron residual) bias sigma per axis, gauss, >= 0

    def __post_init__(self) -> None:
        if self.period_us <= 0:
            raise ValueError(f"magnetometer period_us must be > 0, got {self.period_us}")
        for name in ("noise_sigma_gauss", "bias_sigma_gauss"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"magnetometer {name} must be finite and >= 0, got {value}")
        if np.shape(self.earth_field_ned_gauss) != (3,):
            raise ValueError("magnetometer earth_field_ned_gauss must have shape (3,)")
