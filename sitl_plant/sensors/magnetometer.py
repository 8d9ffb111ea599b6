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

from sitl_plant.messages import FloatArray, MagSample, SensorTruth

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


def rotate_ned_to_body(quaternion_bn: FloatArray, vector_ned: FloatArray) -> FloatArray:
    """Express an NED vector in body axes: ``R(q)^T v``.

    Parameters
    ----------
    quaternion_bn : FloatArray
        (4,) unit quaternion body->NED ``[w, x, y, z]``.
    vector_ned : FloatArray
        (3,) vector, NED.

    Returns
    -------
    FloatArray
        (3,) the same vector, body FRD.
    """
    w, x, y, z = quaternion_bn.tolist()
    n, e, d = vector_ned.tolist()
    # Rows of R^T are the columns of the body->NED direction-cosine matrix.
    return np.array(
        (
            (w * w + x * x - y * y - z * z) * n
            + 2.0 * (x * y + w * z) * e
            + 2.0 * (x * z - w * y) * d,
            2.0 * (x * y - w * z) * n
            + (w * w - x * x + y * y - z * z) * e
            + 2.0 * (y * z + w * x) * d,
            2.0 * (x * z + w * y) * n
            + 2.0 * (y * z - w * x) * e
            + (w * w - x * x - y * y + z * z) * d,
        )
    )


def sample_magnetometer(
    truth: SensorTruth, bias_b_gauss: FloatArray, params: MagParams, z: FloatArray
) -> MagSample:
    """One magnetometer reading.

    Parameters
    ----------
    truth : SensorTruth
        True attitude at the sample time.
    bias_b_gauss : FloatArray
        (3,) bias, gauss, body FRD.
    params : MagParams
        Error model and earth field.
    z : FloatArray
        (MAG_DRAWS,) standard-normal draws.

    Returns
    -------
    MagSample
        The reading, taken at ``truth.time_us``.
    """
    field_b = rotate_ned_to_body(truth.quaternion_bn, params.earth_field_ned_gauss)
    return MagSample(truth.time_us, field_b + bias_b_gauss + params.noise_sigma_gauss * z)
