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

from sitl_plant.messages import FloatArray, ImuSample, SensorTruth
from sitl_plant.sensors.noise import quantise, random_walk_step, white_noise_sigma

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


def specific_force_at_imu_b_m_s2(
    specific_force_cg_b_m_s2: FloatArray,
    omega_b_rad_s: FloatArray,
    omega_dot_b_rad_s2: FloatArray,
    lever_arm_b_m: FloatArray,
) -> FloatArray:
    """Specific force at a point offset from the c.g. of a rigid body.

    Parameters
    ----------
    specific_force_cg_b_m_s2 : FloatArray
        (3,) specific force at the c.g., m/s^2, body FRD.
    omega_b_rad_s : FloatArray
        (3,) body rate, rad/s, body FRD.
    omega_dot_b_rad_s2 : FloatArray
        (3,) body angular acceleration, rad/s^2, body FRD.
    lever_arm_b_m : FloatArray
        (3,) position of the point from the c.g. r, m, body FRD.

    Returns
    -------
    FloatArray
        (3,) ``a_cg + omega_dot x r + omega x (omega x r)``, m/s^2, body FRD.

    References
    ----------
    Titterton & Weston, eq. 3.61.
    """
    # Written out in floats: numpy's cross on (3,) vectors costs ~15 us per call.
    p, q, r = omega_b_rad_s.tolist()
    pd, qd, rd = omega_dot_b_rad_s2.tolist()
    x, y, z = lever_arm_b_m.tolist()
    wr_x, wr_y, wr_z = q * z - r * y, r * x - p * z, p * y - q * x
    return specific_force_cg_b_m_s2 + np.array(  # type: ignore[no-any-return]  # ndarray sum
        (
            qd * z - rd * y + q * wr_z - r * wr_y,
            rd * x - pd * z + r * wr_x - p * wr_z,
            pd * y - qd * x + p * wr_y - q * wr_x,
        )
    )


def sample_imu(
    truth: SensorTruth,
    gyro_bias_b_rad_s: FloatArray,
    accel_bias_b_m_s2: FloatArray,
    params: ImuParams,
    z: FloatArray,
) -> tuple[ImuSample, FloatArray, FloatArray]:
    """One IMU reading, and the biases walked on to the next frame.

    Parameters
    ----------
    truth : SensorTruth
        True quantities at the sample time.
    gyro_bias_b_rad_s : FloatArray
        (3,) gyro bias now, rad/s, body FRD.
    accel_bias_b_m_s2 : FloatArray
        (3,) accelerometer bias now, m/s^2, body FRD.
    params : ImuParams
        Error model.
    z : FloatArray
        (IMU_DRAWS,) standard-normal draws, in the order of :data:`IMU_DRAWS`.

    Returns
    -------
    ImuSample
        The reading, taken at ``truth.time_us``.
    FloatArray
        (3,) gyro bias for the next frame, rad/s.
    FloatArray
        (3,) accelerometer bias for the next frame, m/s^2.
    """
    specific_force = specific_force_at_imu_b_m_s2(
        truth.specific_force_b_m_s2,
        truth.omega_b_rad_s,
        truth.omega_dot_b_rad_s2,
        params.lever_arm_b_m,
    )
    gyro = truth.omega_b_rad_s + gyro_bias_b_rad_s + params.gyro_sigma_rad_s * z[0:3]
    accel = specific_force + accel_bias_b_m_s2 + params.accel_sigma_m_s2 * z[3:6]
    sample = ImuSample(
        truth.time_us,
        quantise(accel, params.accel_resolution_m_s2),
        quantise(gyro, params.gyro_resolution_rad_s),
    )
    dt_s = params.period_s
    return (
        sample,
        random_walk_step(gyro_bias_b_rad_s, params.gyro_bias_walk_rad_s_sqrt_s, dt_s, z[6:9]),
        random_walk_step(accel_bias_b_m_s2, params.accel_bias_walk_m_s2_sqrt_s, dt_s, z[9:12]),
    )
