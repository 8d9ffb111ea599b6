"""EKF accuracy and consistency on a synthetic manoeuvring flight at 200 m/s.

The flight (``ekf_truth.Manoeuvre``): turn reversals to +-50 deg bank with roll rates
up to 0.94 rad/s, alpha 2..10 deg, beta +-1 deg, airspeed 195..205 m/s, wind (8, -5, 0)
m/s, constant gyro, accelerometer and magnetometer biases. Sensors: IMU 250 Hz,
mag/baro/pitot/vanes 50 Hz (vanes with a 20 ms lag, baro temperature with 0.2 K noise),
GPS 10 Hz delivered 0.1 s late. Errors are scored after a 5 s convergence window.

Measured with these seeds (60 s, 15 000 frames, start 0.3 deg and 0.5 m/s off): RMS phi
0.014 deg, theta 0.012 deg, psi 0.014 deg, alpha 0.013 deg, beta 0.014 deg, rates
0.030 deg/s (the gyro's per-sample noise); the 6-dof attitude/velocity NEES lies in its
two-sided 95 % chi-square interval 97 % of the time, mean 3.5 (a little conservative: the
filter's bias and wind walks exceed the truth's constant values). GPS outage of 10 s:
attitude error at most 0.043 deg during it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from ekf_truth import (
    FrameOptions,
    SensorNoise,
    flight,
    known_start,
    make_frames,
    rms,
    run_filter,
)
from scipy.stats import chi2

from autopilot.estimation.initialisation import state_from_known
from autopilot.estimation.layout import INNOV_SLICE, FusionStatus, Source

DURATION_S = 60.0
ZERO_NOISE_S = 30.0
CONVERGED_S = 5.0
NEES_FRACTION_MIN = 0.85  #: measured 0.97; two-sided 95 % bounds, 6 dof
DEG = math.radians(1.0)


@pytest.fixture(scope="module")
def truth():
    return flight(DURATION_S)


@pytest.fixture(scope="module")
def noisy_run(truth, ekf_params):
    frames = make_frames(truth, SensorNoise(), seed=1)
    start = state_from_known(known_start(truth, math.radians(0.3), 0.5), ekf_params, frames[0].imu)
    return run_filter(truth, frames[1:], start, ekf_params, first_index=1)


@pytest.fixture(scope="module")
def zero_noise_truth():
    return flight(ZERO_NOISE_S)


def zero_noise_run(truth, params, attitude_offset_rad, velocity_offset_m_s):
    """Ideal sensors (no noise, no vane lag) and a filter told the vanes have no lag."""
    params = dataclasses.replace(params, vane_time_constant_s=0.0)
    frames = make_frames(truth, SensorNoise.zero(), seed=1)
    start = state_from_known(
        known_start(truth, attitude_offset_rad, velocity_offset_m_s), params, frames[0].imu
    )
    return run_filter(truth, frames[1:], start, params, first_index=1)


def test_the_flight_is_the_advertised_manoeuvre(truth):
    """GIVEN the synthetic flight THEN it banks to 50 deg at ~1 rad/s with alpha to 10 deg."""
    assert np.degrees(np.abs(truth.euler_rad[:, 0]).max()) == pytest.approx(50.0, abs=1.0)
    assert 0.85 < np.abs(truth.omega_b_rad_s[:, 0]).max() < 1.2
    assert np.degrees(truth.alpha_rad.max()) == pytest.approx(10.0, abs=0.1)


def test_zero_noise_estimate_equals_truth(zero_noise_truth, ekf_params):
    """GIVEN noise-free sensors and a start at the truth WHEN filtered for 30 s THEN the
    estimate equals the truth to 1e-3 deg, 1e-3 deg/s and 1e-3 m/s, nothing is rejected."""
    run = zero_noise_run(zero_noise_truth, ekf_params, 0.0, 0.0)
    assert np.degrees(np.abs(run.euler_error_rad).max()) < 1e-3
    assert np.degrees(np.abs(run.air_angle_error_rad).max()) < 1e-3
    assert np.degrees(np.abs(run.rate_error_rad_s).max()) < 1e-3
    assert np.abs(run.velocity_error_m_s).max() < 1e-3
    assert sum(run.final_state.rejections.as_tuple()) == 0


def test_zero_noise_innovations_tend_to_zero(zero_noise_truth, ekf_params):
    """GIVEN noise-free sensors and a start 0.3 deg and 0.5 m/s off WHEN filtered THEN the
    innovations of the last 5 s are below 5e-3 m (GPS, baro), 1e-5 gauss, 1e-2 Pa, 1e-5 rad
    and below 5 % of those of the first second, and the estimate has converged to the
    truth within 2e-3 deg after 20 s."""
    run = zero_noise_run(zero_noise_truth, ekf_params, math.radians(0.3), 0.5)
    last = np.nanmax(np.abs([d.innovations for d in run.diagnostics[-1250:]]), axis=0)
    first = np.nanmax(np.abs([d.innovations for d in run.diagnostics[:250]]), axis=0)
    bounds = {
        Source.GPS: 5e-3,
        Source.BARO: 5e-3,
        Source.MAG: 1e-5,
        Source.PITOT: 1e-2,
        Source.VANES: 1e-5,
    }
    for source, bound in bounds.items():
        part = INNOV_SLICE[source]
        assert last[part].max() < bound, source.name
        assert last[part].max() < 0.05 * first[part].max(), source.name
    late = run.t_s >= 20.0
    assert np.degrees(np.abs(run.euler_error_rad[late]).max()) < 2e-3
    assert np.degrees(np.abs(run.air_angle_error_rad[late]).max()) < 2e-3


def test_manoeuvring_accuracy_with_default_noise(noisy_run):
    """GIVEN default sensor noise, biases and wind, a start 0.3 deg and 0.5 m/s off WHEN
    filtered through the manoeuvres THEN after 5 s the RMS errors are phi, theta <= 0.2 deg,
    psi <= 1 deg, alpha, beta <= 0.2 deg, rates <= 0.5 deg/s."""
    run = noisy_run
    after = run.t_s >= CONVERGED_S
    phi, theta, psi = rms(run.euler_error_rad, after)
    alpha, beta = rms(run.air_angle_error_rad, after)
    assert phi <= 0.2 * DEG and theta <= 0.2 * DEG
    assert psi <= 1.0 * DEG
    assert alpha <= 0.2 * DEG and beta <= 0.2 * DEG
    assert np.all(rms(run.rate_error_rad_s, after) <= 0.5 * DEG)


def test_nees_stays_within_its_chi_square_bounds(noisy_run):
    """GIVEN the noisy run WHEN the 6-dof NEES of the attitude and velocity errors is
    compared with its two-sided 95 % chi-square interval THEN it is inside for at least
    85 % of the frames after convergence (measured 97 %), and no 1 s stretch has its
    median above the upper bound."""
    after = noisy_run.t_s >= CONVERGED_S
    nees = noisy_run.nees[after]
    lo, hi = chi2.ppf(0.025, 6), chi2.ppf(0.975, 6)
    assert np.mean((nees >= lo) & (nees <= hi)) >= NEES_FRACTION_MIN
    windows = nees[: nees.size // 250 * 250].reshape(-1, 250)
    assert np.median(windows, axis=1).max() < hi


def test_every_sample_is_fused_and_the_quaternion_stays_unit(noisy_run):
    """GIVEN the noisy run THEN the delayed GPS fixes pass the gate (latency handled) with
    unbiased innovations, each source is rejected at about the gate's 0.1 % rate (at most
    3x + 2), its mean NIS is near its dimension, and |q| = 1."""
    counts = noisy_run.final_state.rejections
    for n, samples in (
        (counts.gps, 600),
        (counts.baro, 3000),
        (counts.mag, 3000),
        (counts.pitot, 3000),
        (counts.vanes, 3000),
    ):
        assert n <= 3 * 0.001 * samples + 2
    after = noisy_run.t_s >= CONVERGED_S
    nis = np.array([d.nis for d in noisy_run.diagnostics])[after]
    for source in (Source.GPS, Source.BARO, Source.MAG, Source.PITOT, Source.VANES):
        dim = INNOV_SLICE[source].stop - INNOV_SLICE[source].start
        assert 0.5 * dim < np.nanmean(nis[:, source]) < 1.5 * dim, source.name
    assert np.nanmax(noisy_run.quat_norm_error) < 1e-14
    gps = [
        d.innovation(Source.GPS)[:3]
        for d in noisy_run.diagnostics
        if d.status_of(Source.GPS) == FusionStatus.ACCEPTED
    ]
    assert np.abs(np.mean(gps, axis=0)).max() < 0.1  # m: no lag bias (v * 0.1 s = 20 m)


def test_gps_outage_keeps_the_attitude(truth, ekf_params):
    """GIVEN a 10 s GPS outage in the manoeuvres (20 s to 30 s) WHEN filtered THEN the
    attitude error stays below 0.5 deg, and the first fix after it is fused, not rejected."""
    frames = make_frames(
        truth, SensorNoise(), seed=2, options=FrameOptions(gps_outage_s=(20.0, 30.0))
    )
    start = state_from_known(known_start(truth), ekf_params, frames[0].imu)
    run = run_filter(truth, frames[1:], start, ekf_params, first_index=1)
    after = run.t_s >= CONVERGED_S
    assert np.degrees(np.abs(run.attitude_error_rad[after]).max()) <= 0.5
    assert np.degrees(np.abs(run.euler_error_rad[after]).max()) <= 0.5
    first_fix = next(
        d
        for t, d in zip(run.t_s, run.diagnostics, strict=True)
        if t >= 30.0 and d.status_of(Source.GPS) != FusionStatus.ABSENT
    )
    assert first_fix.status_of(Source.GPS) == FusionStatus.ACCEPTED
