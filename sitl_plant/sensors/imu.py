"""Strapdown IMU: gyro and accelerometer triads with bias, noise and a lever arm.

measured = truth + bias + white noise, then (optionally) quantised; each bias then walks
by one random-walk step. The accelerometers sit at ``lever_arm_b_m`` from the c.g., so
they feel the rotational terms as well:
``a_imu = a_cg + omega_dot x r + omega x (omega x r)``. The gyros see the body rate
wherever they are.

References
----------
Titterton & Weston, *Strapdown Inertial Navigation Technology*, 2nd ed., sec. 4.2.4
(sensor error models) and eq. 3.61 (specific force at an offset point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl_plant.messages import FloatArray


def white_noise_sigma(noise_density: float, sample_period_s: float) -> float:
    """Per-sample standard deviation of band-limited white noise of a given density.

    Parameters
    ----------
    noise_density : float
        One-sided noise density, unit/sqrt(Hz) (for a gyro, rad/s/sqrt(Hz) = rad/sqrt(s),
        the angle random walk; IEEE Std 952-1997, Annex C), >= 0.
    sample_period_s : float
        Sample period, s, > 0.

    Returns
    -------
    float
        sigma = density / sqrt(dt), in the unit of the quantity.
    """
    return noise_density / math.sqrt(sample_period_s)


#: Normal draws one IMU frame takes: gyro noise (3), accel noise (3), gyro walk (3),
#: accel walk (3), in that order.
IMU_DRAWS = 12


@dataclass(frozen=True, slots=True)
class ImuParams:
    """Error model of a gyro triad and an accelerometer triad (SI, body FRD)."""

    period_us: int  #: sample period = frame period, us, > 0
    gyro_noise_density_rad_s_sqrt_hz: float  #: angle random walk, rad/s/sqrt(Hz), >= 0
    gyro_bias_sigma_rad_s: float  #: turn-on bias sigma per axis, rad/s, >= 0
    gyro_bias_walk_rad_s_sqrt_s: float  #: rate random walk, rad/s/sqrt(s), >= 0
    gyro_resolution_rad_s: float  #: output LSB, rad/s, >= 0 (0: not quantised)
    accel_noise_density_m_s2_sqrt_hz: float  #: velocity random walk, m/s^2/sqrt(Hz), >= 0
    accel_bias_sigma_m_s2: float  #: turn-on bias sigma per axis, m/s^2, >= 0
    accel_bias_walk_m_s2_sqrt_s: float  #: bias random walk, m/s^2/sqrt(s), >= 0
    accel_resolution_m_s2: float  #: output LSB, m/s^2, >= 0 (0: not quantised)
    lever_arm_b_m: FloatArray  #: (3,) IMU position from the c.g. r, m, body FRD

    def __post_init__(self) -> None:
        if self.period_us <= 0:
            raise ValueError(f"IMU period_us must be > 0, got {self.period_us}")
        for name in (
            "gyro_noise_density_rad_s_sqrt_hz",
            "gyro_bias_sigma_rad_s",
            "gyro_bias_walk_rad_s_sqrt_s",
            "gyro_resolution_rad_s",
            "accel_noise_density_m_s2_sqrt_hz",
            "accel_bias_sigma_m_s2",
            "accel_bias_walk_m_s2_sqrt_s",
            "accel_resolution_m_s2",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"IMU {name} must be finite and >= 0, got {value}")
        if np.shape(self.lever_arm_b_m) != (3,):
            raise ValueError("IMU lever_arm_b_m must have shape (3,)")

    @property
    def period_s(self) -> float:
        """Sample period, s."""
        return self.period_us * 1e-6

    @property
    def gyro_sigma_rad_s(self) -> float:
        """Per-sample white-noise sigma of each gyro, rad/s."""
        return white_noise_sigma(self.gyro_noise_density_rad_s_sqrt_hz, self.period_s)

    @property
    def accel_sigma_m_s2(self) -> float:
        """Per-sample white-noise sigma of each accelerometer, m/s^2."""
        return white_noise_sigma(self.accel_noise_density_m_s2_sqrt_hz, self.period_s)
