"""IMU: zero-error readings equal the truth; the lever-arm formula; bias walk scaling.

The lever-arm reference is the rigid-body specific force at an offset point,
``a_imu = a_cg + omega_dot x r + omega x (omega x r)`` (Titterton & Weston eq. 3.61),
written here with numpy's cross products.
"""

import dataclasses

import numpy as np
import pytest
from scipy.stats import chi2

from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, draws, frame_with_draws, make_truth, switch_on


def with_imu(params, **changes):
    return dataclasses.replace(params, imu=dataclasses.replace(params.imu, **changes))


def read_imu(params, truth, state=None, fill=0.0):
    """The IMU sample and the next state of one kernel frame, every draw ``fill``."""
    state = switch_on(truth, params) if state is None else state
    next_state, frame = frame_with_draws(
        state, truth, params, draws(state, truth.time_us, fill=fill)
    )
    return frame.imu, next_state


def offset_specific_force(a_cg, omega, omega_dot, lever_arm):
    return a_cg + np.cross(omega_dot, lever_arm) + np.cross(omega, np.cross(omega, lever_arm))


def test_zero_error_imu_reads_the_truth_exactly(quiet_params):
    # GIVEN an IMU at the c.g. with no noise and no bias, and every draw of the frame 1
    np.testing.assert_array_equal(quiet_params.imu.lever_arm_b_m, np.zeros(3))
    truth = make_truth(time_us=123_000)
    # WHEN it is read
    sample, state = read_imu(quiet_params, truth, fill=1.0)
    # THEN it reports the true rate and specific force, bit for bit, at the truth's time
    assert sample.time_us == 123_000
    np.testing.assert_array_equal(sample.omega_b_rad_s, truth.omega_b_rad_s)
    np.testing.assert_array_equal(sample.specific_force_b_m_s2, truth.specific_force_b_m_s2)
    # AND its biases do not walk
    np.testing.assert_array_equal(state.gyro_bias_b_rad_s, np.zeros(3))
    np.testing.assert_array_equal(state.accel_bias_b_m_s2, np.zeros(3))


def test_lever_arm_adds_tangential_and_centripetal_terms_hand_computed(quiet_params):
    # GIVEN yaw rate r = 1 rad/s, yaw acceleration 2 rad/s^2, a quiet IMU 1 m ahead of the c.g.
    params = with_imu(quiet_params, lever_arm_b_m=np.array([1.0, 0.0, 0.0]))
    truth = make_truth(
        omega_b_rad_s=np.array([0.0, 0.0, 1.0]),
        omega_dot_b_rad_s2=np.array([0.0, 0.0, 2.0]),
        specific_force_b_m_s2=np.array([0.0, 0.0, -9.80665]),
    )
    # WHEN it is read
    sample, _ = read_imu(params, truth)
    # THEN omega_dot x r = (0, 2, 0) and omega x (omega x r) = (-r^2 x, 0, 0) = (-1, 0, 0)
    np.testing.assert_array_equal(sample.specific_force_b_m_s2, [-1.0, 2.0, -9.80665])


def test_lever_arm_matches_the_vector_formula_in_general(quiet_params):
    # GIVEN a general rate, acceleration and offset
    omega, omega_dot = np.array([0.3, -0.7, 1.1]), np.array([2.0, -1.5, 0.4])
    lever_arm, a_cg = np.array([4.2, -0.3, 0.8]), np.array([1.0, 2.0, -9.0])
    params = with_imu(quiet_params, lever_arm_b_m=lever_arm)
    truth = make_truth(
        omega_b_rad_s=omega, omega_dot_b_rad_s2=omega_dot, specific_force_b_m_s2=a_cg
    )
    # WHEN the quiet IMU there is read
    sample, _ = read_imu(params, truth)
    # THEN its accelerometers read the vector formula
    np.testing.assert_allclose(
        sample.specific_force_b_m_s2,
        offset_specific_force(a_cg, omega, omega_dot, lever_arm),
        rtol=0,
        atol=1e-14,
    )


def test_imu_with_lever_arm_reports_the_offset_specific_force(quiet_params):
    # GIVEN a quiet IMU 3 m ahead and 0.5 m below the c.g.
    lever_arm = np.array([3.0, 0.0, 0.5])
    params = with_imu(quiet_params, lever_arm_b_m=lever_arm)
    truth = make_truth()
    # WHEN it is read
    sample, _ = read_imu(params, truth)
    # THEN the accelerometers see the lever-arm terms and the gyros do not
    expected = offset_specific_force(
        truth.specific_force_b_m_s2, truth.omega_b_rad_s, truth.omega_dot_b_rad_s2, lever_arm
    )
    np.testing.assert_allclose(sample.specific_force_b_m_s2, expected, rtol=0, atol=1e-14)
    assert np.max(np.abs(expected - truth.specific_force_b_m_s2)) > 0.5  # the terms matter
    np.testing.assert_array_equal(sample.omega_b_rad_s, truth.omega_b_rad_s)


def test_biases_add_to_the_reading(quiet_params):
    # GIVEN a quiet IMU carrying gyro and accelerometer biases
    gyro_bias, accel_bias = np.array([1e-3, -2e-3, 3e-3]), np.array([0.01, 0.02, -0.03])
    truth = make_truth()
    state = switch_on(
        truth, quiet_params, gyro_bias_b_rad_s=gyro_bias, accel_bias_b_m_s2=accel_bias
    )
    # WHEN it is read
    sample, next_state = read_imu(quiet_params, truth, state=state)
    # THEN each reading is the truth plus its bias, and the biases are kept
    np.testing.assert_array_equal(sample.omega_b_rad_s, truth.omega_b_rad_s + gyro_bias)
    np.testing.assert_array_equal(
        sample.specific_force_b_m_s2, truth.specific_force_b_m_s2 + accel_bias
    )
    np.testing.assert_array_equal(next_state.gyro_bias_b_rad_s, gyro_bias)
    np.testing.assert_array_equal(next_state.accel_bias_b_m_s2, accel_bias)


def test_quantised_imu_reports_multiples_of_the_lsb(quiet_params):
    # GIVEN a quiet IMU with a 1 mrad/s gyro LSB and a 0.01 m/s^2 accelerometer LSB
    params = with_imu(quiet_params, gyro_resolution_rad_s=1e-3, accel_resolution_m_s2=0.01)
    # WHEN it reads a truth on the LSB grid
    sample, _ = read_imu(params, make_truth())
    # THEN it reads it back
    np.testing.assert_allclose(sample.omega_b_rad_s, [0.05, -0.02, 0.01], atol=1e-15)
    np.testing.assert_allclose(sample.specific_force_b_m_s2, [0.8, 0.1, -9.9], atol=1e-15)
    # AND a rate 0.4 LSB off the grid reads the nearest multiple
    sample, _ = read_imu(params, make_truth(omega_b_rad_s=np.array([0.0504, 0.0, 0.0])))
    assert sample.omega_b_rad_s[0] == pytest.approx(0.050, abs=1e-15)


def test_suite_walks_the_imu_biases_with_the_configured_intensity(quiet_params):
    # GIVEN a suite whose only IMU error is the bias walk (shipped intensities x 1e4,
    # so the walk dominates rounding), at the shipped 4 ms frame
    walk_gyro, walk_accel = 2.4e-4, 4.9e-2
    params = with_imu(
        quiet_params, gyro_bias_walk_rad_s_sqrt_s=walk_gyro, accel_bias_walk_m_s2_sqrt_s=walk_accel
    )
    assert params.imu.period_s == pytest.approx(0.004, rel=1e-15)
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
