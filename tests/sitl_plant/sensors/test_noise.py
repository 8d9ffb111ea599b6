"""Noise models of the suite's kernel: white-noise sigma, bias random walk, quantisation.

Exercised on the IMU, the one sensor with all three; the per-sensor sigmas of the other
channels are checked statistically in test_suite.py.

Sampling bounds used here (N independent Gaussian samples of std sigma):
- sample mean: standard error sigma/sqrt(N); 4 standard errors is a 6e-5 two-sided tail.
- sample std: standard error ~ sigma/sqrt(2(N-1)) = 0.5 % of sigma at N = 20 000, so a
  3 % band is 6 standard errors (tail ~ 2e-9).
- a variance estimated from M zero-mean samples is sigma^2 chi2(M)/M; the band used is
  the chi-square quantiles at 1e-6 and 1 - 1e-6.
The seeds are fixed, so the tests are deterministic; the bounds say why they are not tuned.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.stats import chi2

from sitl_plant.sensors.imu import white_noise_sigma
from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, draws, frame_with_draws, make_truth, switch_on

N = 20_000


def chi2_band(m):
    """Bounds on (estimated variance / true variance) from m zero-mean samples."""
    return chi2.ppf(1e-6, m) / m, chi2.ppf(1.0 - 1e-6, m) / m


def with_imu(params, **changes):
    return dataclasses.replace(params, imu=dataclasses.replace(params.imu, **changes))


def test_noise_density_gives_sigma_over_root_dt(quiet_params):
    # GIVEN 0.01 unit/sqrt(Hz) sampled at 250 Hz
    # THEN the per-sample sigma is 0.01 * sqrt(250)
    assert white_noise_sigma(0.01, 0.004) == pytest.approx(0.01 * math.sqrt(250.0), rel=1e-15)
    # AND GIVEN gyros of 0.01 rad/s/sqrt(Hz) and accelerometers of 0.02 m/s^2/sqrt(Hz) at
    # 250 Hz, read with chosen noise draws (and zero walk draws)
    assert quiet_params.imu.period_us == FRAME_US == 4000
    params = with_imu(
        quiet_params, gyro_noise_density_rad_s_sqrt_hz=0.01, accel_noise_density_m_s2_sqrt_hz=0.02
    )
    truth = make_truth()
    state = switch_on(truth, params)
    z_gyro, z_accel = np.array([1.0, -2.0, 0.5]), np.array([3.0, -1.0, 0.25])
    z = draws(state, truth.time_us, imu=np.concatenate([z_gyro, z_accel, np.zeros(6)]))
    # WHEN one frame is sampled
    _, frame = frame_with_draws(state, truth, params, z)
    # THEN each channel is off the truth by its draw times density * sqrt(250 Hz)
    np.testing.assert_allclose(
        frame.imu.omega_b_rad_s - truth.omega_b_rad_s,
        0.01 * math.sqrt(250.0) * z_gyro,
        rtol=0,
        atol=1e-14,
    )
    np.testing.assert_allclose(
        frame.imu.specific_force_b_m_s2 - truth.specific_force_b_m_s2,
        0.02 * math.sqrt(250.0) * z_accel,
        rtol=0,
        atol=1e-13,
    )


def test_random_walk_variance_grows_as_sigma_squared_times_time(quiet_params):
    # GIVEN six bias walks from 0 (three gyro axes at 0.02 rad/s/sqrt(s), three
    # accelerometer axes at 0.05 m/s^2/sqrt(s)), dt = 4 ms, and no other IMU error
    sigma_walk = np.array([0.02] * 3 + [0.05] * 3)
    params = with_imu(
        quiet_params, gyro_bias_walk_rad_s_sqrt_s=0.02, accel_bias_walk_m_s2_sqrt_s=0.05
    )
    rng = np.random.default_rng(5)
    truth = make_truth()
    state = initial_sensor_state(truth, params, rng)
    # WHEN the suite runs N frames (80 s), recording the biases it carries
    biases = [np.concatenate([state.gyro_bias_b_rad_s, state.accel_bias_b_m_s2])]
    for k in range(N):
        state, _ = sample_sensors(state, make_truth(k * FRAME_US), params, rng)
        biases.append(np.concatenate([state.gyro_bias_b_rad_s, state.accel_bias_b_m_s2]))
    biases = np.array(biases)
    np.testing.assert_array_equal(biases[0], np.zeros(6))
    # THEN over every window length T = L dt the increments over the non-overlapping windows
    # have variance sigma_walk^2 T within the chi-square band: the variance grows linearly
    # with time (so the steps are independent and scale with sqrt(dt))
    dt_s = FRAME_US * 1e-6
    for frames in (1, 20, 500):
        increments = biases[frames::frames] - biases[:-frames:frames]
        normalised = increments / (sigma_walk * math.sqrt(frames * dt_s))
        for triad, axes in (("gyro", slice(0, 3)), ("accel", slice(3, 6))):
            m = normalised[:, axes].size
            low, high = chi2_band(m)
            ratio = np.mean(normalised[:, axes] ** 2)
            assert low < ratio < high, (triad, frames, m, ratio)


def test_random_walk_step_is_exact_arithmetic(quiet_params):
    # GIVEN gyro biases of 1 rad/s and accelerometer biases of -1 m/s^2, walk intensities
    # 0.5 /sqrt(s) and 0.25 /sqrt(s), dt = 4 ms, and chosen walk draws
    params = with_imu(
        quiet_params, gyro_bias_walk_rad_s_sqrt_s=0.5, accel_bias_walk_m_s2_sqrt_s=0.25
    )
    truth = make_truth()
    state = switch_on(truth, params, gyro_bias_b_rad_s=np.ones(3), accel_bias_b_m_s2=-np.ones(3))
    z_gyro_walk, z_accel_walk = np.array([2.0, -1.0, 0.5]), np.array([-3.0, 1.0, 4.0])
    z = draws(state, 0, imu=np.concatenate([np.zeros(6), z_gyro_walk, z_accel_walk]))
    # WHEN one frame is sampled
    next_state, frame = frame_with_draws(state, truth, params, z)
    # THEN each bias steps by sigma_walk sqrt(dt) z (e.g. 0.5 * sqrt(0.004) * 2 = 0.0632)
    root_dt = math.sqrt(0.004)
    np.testing.assert_allclose(
        next_state.gyro_bias_b_rad_s, 1.0 + 0.5 * root_dt * z_gyro_walk, rtol=0, atol=1e-15
    )
    np.testing.assert_allclose(
        next_state.accel_bias_b_m_s2, -1.0 + 0.25 * root_dt * z_accel_walk, rtol=0, atol=1e-15
    )
    # AND the reading of this frame carries the bias from before the step
    np.testing.assert_array_equal(frame.imu.omega_b_rad_s, truth.omega_b_rad_s + 1.0)
    # AND with no walk intensity the biases stay exactly where they were
    still = with_imu(quiet_params, gyro_bias_walk_rad_s_sqrt_s=0.0, accel_bias_walk_m_s2_sqrt_s=0.0)
    next_state, _ = frame_with_draws(state, truth, still, z)
    np.testing.assert_array_equal(next_state.gyro_bias_b_rad_s, np.ones(3))
    np.testing.assert_array_equal(next_state.accel_bias_b_m_s2, -np.ones(3))


def test_quantise_rounds_to_the_nearest_lsb_and_zero_resolution_is_identity(quiet_params):
    # GIVEN gyros with a 0.5 rad/s LSB and accelerometers with a 2 m/s^2 LSB
    params = with_imu(quiet_params, gyro_resolution_rad_s=0.5, accel_resolution_m_s2=2.0)
    truth = make_truth(
        omega_b_rad_s=np.array([0.24, 0.26, -0.26]),
        specific_force_b_m_s2=np.array([7.3, -0.9, 1.1]),
    )
    state = switch_on(truth, params)
    # WHEN they are read
    _, frame = frame_with_draws(state, truth, params, draws(state, 0))
    # THEN each reading is the nearest multiple of its LSB
    np.testing.assert_array_equal(frame.imu.omega_b_rad_s, [0.0, 0.5, -0.5])
    np.testing.assert_array_equal(frame.imu.specific_force_b_m_s2, [8.0, 0.0, 2.0])
    # AND an exact multiple stays itself
    truth = make_truth(omega_b_rad_s=np.array([1.0, -1.5, 0.0]))
    _, frame = frame_with_draws(state, truth, params, draws(state, 0))
    np.testing.assert_array_equal(frame.imu.omega_b_rad_s, [1.0, -1.5, 0.0])
    # AND a zero resolution leaves the reading unchanged
    assert quiet_params.imu.gyro_resolution_rad_s == 0.0
    truth = make_truth(omega_b_rad_s=np.array([0.123456, 0.0, 0.0]))
    _, frame = frame_with_draws(state, truth, quiet_params, draws(state, 0))
    assert frame.imu.omega_b_rad_s[0] == 0.123456
