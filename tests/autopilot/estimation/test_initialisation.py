"""Starting the EKF: from sensors in steady flight, across frames, from a known state."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from ekf_truth import (
    Manoeuvre,
    SensorNoise,
    flight,
    known_start,
    make_frames,
    rms,
    run_filter,
)

from autopilot.estimation.ekf import estimate_of, step
from autopilot.estimation.initialisation import (
    initial_state,
    merge_pending,
    missing_for_initialisation,
    state_from_known,
    uninitialised_state,
)
from autopilot.estimation.layout import NOM_BH, NOM_P, NOM_Q, NOM_V, FusionStatus, Source
from autopilot.messages import SensorFrame

DEG = math.radians(1.0)
STEADY_THEN_MANOEUVRE = Manoeuvre(onset_s=10.0)  #: steady 10 s, manoeuvres fade in over 2 s


@pytest.fixture(scope="module")
def steady_start(ekf_params):
    truth = flight(40.0, STEADY_THEN_MANOEUVRE)
    frames = make_frames(truth, SensorNoise(), seed=5)
    return truth, frames, run_filter(truth, frames, uninitialised_state(ekf_params), ekf_params)


def test_sensor_start_in_steady_flight_then_converges(steady_start):
    """GIVEN steady flight with wind and sensor biases WHEN the EKF starts from sensors THEN
    it initialises in the first frame to within 0.5 deg in roll and pitch (accelerometer)
    and 2 deg in heading (one magnetometer sample: 0.55 deg sigma), the first GPS fix
    resets the position, and once the
    manoeuvres make everything observable (after 20 s) the RMS attitude error is below
    0.05 deg and alpha, beta below 0.1 deg."""
    truth, frames, run = steady_start
    assert run.diagnostics is not None and np.isfinite(run.nees[0])
    assert np.all(np.abs(run.euler_error_rad[0]) < np.radians([0.5, 0.5, 2.0]))
    first_fix = next(i for i, f in enumerate(frames) if f.gps is not None)
    assert run.diagnostics[first_fix].status_of(Source.GPS) == FusionStatus.RESET
    assert run.diagnostics[first_fix + 25].status_of(Source.GPS) == FusionStatus.ACCEPTED
    late = run.t_s >= 20.0
    assert np.all(rms(run.euler_error_rad, late) < 0.05 * DEG)
    assert np.all(rms(run.air_angle_error_rad, late) < 0.1 * DEG)
    assert run.final_state.rejections.gps <= 2  # the 0.1 % gate on 400 fixes


def test_start_waits_for_steady_flight(ekf_params):
    """GIVEN frames in a 0.9 rad/s roll WHEN stepped from the uninitialised state THEN the
    EKF does not start ('steady flight' missing) and its estimate is unhealthy NaN."""
    truth = flight(0.2)
    frames = make_frames(truth, SensorNoise(), seed=6)
    state = uninitialised_state(ekf_params)
    for frame in frames:
        state, estimate, diag = step(state, frame, ekf_params)
    assert not state.initialised
    assert "steady flight" in missing_for_initialisation(state.pending, ekf_params)
    assert not estimate.healthy and math.isnan(estimate.alpha_rad)
    assert np.all(diag.status == FusionStatus.ABSENT)


def test_start_gathers_samples_across_frames(ekf_params):
    """GIVEN magnetometer, baro and pitot/vanes in three different frames of steady flight
    WHEN stepped THEN the EKF starts at the third frame, with the newest of each."""
    truth = flight(0.1, Manoeuvre(onset_s=100.0))
    frames = make_frames(truth, SensorNoise(), seed=7)
    full = frames[0]
    split = [
        SensorFrame(full.time_us, full.imu, mag=full.mag),
        SensorFrame(frames[1].time_us, frames[1].imu, baro=full.baro),
        SensorFrame(frames[2].time_us, frames[2].imu, pitot=full.pitot, vanes=full.vanes),
    ]
    state = uninitialised_state(ekf_params)
    started = []
    for frame in split:
        state, estimate, _ = step(state, frame, ekf_params)
        started.append(state.initialised)
    assert started == [False, False, True]
    assert state.time_us == split[2].time_us and estimate.healthy
    euler_error = (
        np.array([estimate.phi_rad, estimate.theta_rad, estimate.psi_rad]) - truth.euler_rad[2]
    )
    assert np.all(np.abs(euler_error) < np.radians([0.5, 0.5, 2.0]))
    assert merge_pending(None, split[0]) is split[0]


def test_initial_state_needs_its_samples(ekf_params):
    """GIVEN a frame with the IMU only WHEN initial_state is called THEN ValueError names
    the missing samples."""
    truth = flight(0.1, Manoeuvre(onset_s=100.0))
    frame = make_frames(truth, SensorNoise(), seed=8)[1]
    with pytest.raises(ValueError, match="mag, baro, gps or pitot and vanes"):
        initial_state(frame, ekf_params)


def test_start_with_a_gps_fix_uses_it(ekf_params):
    """GIVEN steady flight and a frame with a (0.1 s old) GPS fix WHEN initialised THEN the
    velocity and position come from the fix (advanced by its age), the position counts as
    aligned and the baro bias takes the baro-minus-GPS altitude."""
    truth = flight(0.2, Manoeuvre(onset_s=100.0))
    frames = make_frames(truth, SensorNoise.zero(), seed=9)
    k = 25
    frame = dataclasses.replace(frames[k], mag=frames[k - 5].mag, baro=frames[k - 5].baro)
    state = initial_state(frame, ekf_params)
    assert state.gps_aligned and state.initialised
    np.testing.assert_allclose(state.nominal[NOM_V], truth.velocity_ned_m_s[0], atol=1e-9)
    np.testing.assert_allclose(state.nominal[NOM_P], truth.position_ned_m[k], atol=0.05)
    assert abs(state.nominal[NOM_BH]) < 0.5


def test_known_start(ekf_params):
    """GIVEN a known state with an unnormalised quaternion WHEN the EKF starts from it THEN
    the quaternion is unit, the attitude variance is the given sigma squared and the
    estimate is healthy (unhealthy before an IMU sample gives the rates)."""
    truth = flight(0.1)
    known = dataclasses.replace(known_start(truth), attitude_q=2.0 * truth.quaternion(0))
    imu = make_frames(truth, SensorNoise.zero(), seed=0)[0].imu
    state = state_from_known(known, ekf_params, imu)
    assert np.linalg.norm(state.nominal[NOM_Q]) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(np.diag(state.covariance)[0:3], math.radians(0.5) ** 2)
    estimate = estimate_of(state, ekf_params)
    assert estimate.healthy and estimate.variance.shape == (11,)
    assert estimate.phi_rad == pytest.approx(truth.euler_rad[0, 0], abs=1e-12)
    assert not estimate_of(uninitialised_state(ekf_params), ekf_params).healthy
    assert not estimate_of(state_from_known(known, ekf_params), ekf_params).healthy
