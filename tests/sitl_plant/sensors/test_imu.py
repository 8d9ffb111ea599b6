"""IMU: zero-error readings equal the truth; the lever-arm formula; bias walk scaling."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.stats import chi2

from sitl_plant.sensors.imu import IMU_DRAWS, sample_imu, specific_force_at_imu_b_m_s2
from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, make_truth

ZERO3 = np.zeros(3)


def test_zero_error_imu_reads_the_truth_exactly(quiet_params):
    # GIVEN an IMU at the c.g. with no noise and no bias
    truth = make_truth(time_us=123_000)
    # WHEN it is read
    sample, gyro_bias, accel_bias = sample_imu(
        truth, ZERO3, ZERO3, quiet_params.imu, np.ones(IMU_DRAWS)
    )
    # THEN it reports the true rate and specific force, bit for bit, at the truth's time
    assert sample.time_us == 123_000
    np.testing.assert_array_equal(sample.omega_b_rad_s, truth.omega_b_rad_s)
    np.testing.assert_array_equal(sample.specific_force_b_m_s2, truth.specific_force_b_m_s2)
    np.testing.assert_array_equal(gyro_bias, ZERO3)
    np.testing.assert_array_equal(accel_bias, ZERO3)


def test_lever_arm_adds_tangential_and_centripetal_terms_hand_computed():
    # GIVEN yaw rate r = 1 rad/s, yaw acceleration 2 rad/s^2, IMU 1 m ahead of the c.g.
    omega = np.array([0.0, 0.0, 1.0])
    omega_dot = np.array([0.0, 0.0, 2.0])
    lever_arm = np.array([1.0, 0.0, 0.0])
    a_cg = np.array([0.0, 0.0, -9.80665])
    # WHEN the specific force at the IMU is computed
    a_imu = specific_force_at_imu_b_m_s2(a_cg, omega, omega_dot, lever_arm)
    # THEN omega_dot x r = (0, 2, 0) and omega x (omega x r) = (-r^2 x, 0, 0) = (-1, 0, 0)
    np.testing.assert_array_equal(a_imu, [-1.0, 2.0, -9.80665])


def test_lever_arm_matches_the_vector_formula_in_general():
    # GIVEN a general rate, acceleration and offset
    omega, omega_dot = np.array([0.3, -0.7, 1.1]), np.array([2.0, -1.5, 0.4])
    lever_arm, a_cg = np.array([4.2, -0.3, 0.8]), np.array([1.0, 2.0, -9.0])
    # THEN the written-out formula equals numpy's cross products
    expected = a_cg + np.cross(omega_dot, lever_arm) + np.cross(omega, np.cross(omega, lever_arm))
    np.testing.assert_allclose(
        specific_force_at_imu_b_m_s2(a_cg, omega, omega_dot, lever_arm),
        expected,
        rtol=0,
        atol=1e-14,
    )


def test_imu_with_lever_arm_reports_the_offset_specific_force(quiet_params):
    # GIVEN a quiet IMU 3 m ahead and 0.5 m below the c.g.
    lever_arm = np.array([3.0, 0.0, 0.5])
    imu = dataclasses.replace(quiet_params.imu, lever_arm_b_m=lever_arm)
    truth = make_truth()
    # WHEN it is read
    sample, _, _ = sample_imu(truth, ZERO3, ZERO3, imu, np.zeros(IMU_DRAWS))
    # THEN the accelerometers see the lever-arm terms and the gyros do not
    expected = specific_force_at_imu_b_m_s2(
        truth.specific_force_b_m_s2, truth.omega_b_rad_s, truth.omega_dot_b_rad_s2, lever_arm
    )
    np.testing.assert_array_equal(sample.specific_force_b_m_s2, expected)
    np.testing.assert_array_equal(sample.omega_b_rad_s, truth.omega_b_rad_s)


def test_biases_add_to_the_reading(quiet_params):
    gyro_bias, accel_bias = np.array([1e-3, -2e-3, 3e-3]), np.array([0.01, 0.02, -0.03])
    truth = make_truth()
    sample, _, _ = sample_imu(truth, gyro_bias, accel_bias, quiet_params.imu, np.zeros(IMU_DRAWS))
    np.testing.assert_array_equal(sample.omega_b_rad_s, truth.omega_b_rad_s + gyro_bias)
    np.testing.assert_array_equal(
        sample.specific_force_b_m_s2, truth.specific_force_b_m_s2 + accel_bias
    )


def test_quantised_imu_reports_multiples_of_the_lsb(quiet_params):
    imu = dataclasses.replace(
        quiet_params.imu, gyro_resolution_rad_s=1e-3, accel_resolution_m_s2=0.01
    )
    sample, _, _ = sample_imu(make_truth(), ZERO3, ZERO3, imu, np.zeros(IMU_DRAWS))
    np.testing.assert_allclose(sample.omega_b_rad_s, [0.05, -0.02, 0.01], atol=1e-15)
    np.testing.assert_allclose(sample.specific_force_b_m_s2, [0.8, 0.1, -9.9], atol=1e-15)
    sample, _, _ = sample_imu(
        make_truth(omega_b_rad_s=np.array([0.0504, 0.0, 0.0])),
        ZERO3,
        ZERO3,
        imu,
        np.zeros(IMU_DRAWS),
    )
    assert sample.omega_b_rad_s[0] == pytest.approx(0.050, abs=1e-15)


def test_suite_walks_the_imu_biases_with_the_configured_intensity(quiet_params):
    # GIVEN a suite whose only IMU error is the bias walk (shipped intensities x 1e4,
    # so the walk dominates rounding)
    walk_gyro, walk_accel = 2.4e-4, 4.9e-2
    imu = dataclasses.replace(
        quiet_params.imu,
        gyro_bias_walk_rad_s_sqrt_s=walk_gyro,
        accel_bias_walk_m_s2_sqrt_s=walk_accel,
    )
    params = dataclasses.replace(quiet_params, imu=imu)
    rng = np.random.default_rng(3)
    truth = make_truth()
    state = initial_sensor_state(truth, params, rng)
    # WHEN it runs 20 000 frames of constant truth
    errors = []
    for k in range(20_000):
        state, frame = sample_sensors(state, make_truth(k * FRAME_US), params, rng)
        errors.append(
            np.concatenate(
                [
                    frame.imu.omega_b_rad_s - truth.omega_b_rad_s,
                    frame.imu.specific_force_b_m_s2 - truth.specific_force_b_m_s2,
                ]
            )
        )
    steps = np.diff(np.array(errors), axis=0)
    # THEN the frame-to-frame bias steps have variance sigma_walk^2 dt (chi-square band over
    # the 19 999 steps of each axis)
    m = steps.shape[0]
    low, high = chi2.ppf(1e-6, m) / m, chi2.ppf(1 - 1e-6, m) / m
    dt_s = FRAME_US * 1e-6
    for axis, walk in enumerate([walk_gyro] * 3 + [walk_accel] * 3):
        ratio = np.mean(steps[:, axis] ** 2) / (walk**2 * dt_s)
        assert low < ratio < high, (axis, ratio)
    assert math.isclose(imu.period_s, 0.004)
