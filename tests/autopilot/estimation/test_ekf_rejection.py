"""Outliers and non-finite samples: rejected, counted, never fused; the estimate holds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from ekf_truth import SensorNoise, flight, known_start, make_frames

from autopilot.estimation.ekf import step
from autopilot.estimation.initialisation import state_from_known
from autopilot.estimation.layout import FusionStatus, Source
from autopilot.messages import BaroSample, GpsSample, ImuSample, MagSample, PitotSample

SPIKE_FRAME = 1500  #: 6 s in, converged; a frame with air data and a GPS fix
ANGLE_JUMP_RAD = math.radians(0.01)  #: bound on the extra change across a bad frame


def _nan_vector(vec: np.ndarray, index: int = 0, value: float = math.nan) -> np.ndarray:
    out = np.array(vec, dtype=float)
    out[index] = value
    return out


def _corrupt(frame, case):
    """The frame with one sample corrupted, and the source that must reject it."""
    t = frame.time_us
    if case == "vane_spike_20deg":
        return dataclasses.replace(
            frame,
            vanes=dataclasses.replace(
                frame.vanes, alpha_rad=frame.vanes.alpha_rad + math.radians(20.0)
            ),
        ), Source.VANES
    if case == "vane_nan":
        return dataclasses.replace(
            frame, vanes=dataclasses.replace(frame.vanes, beta_rad=math.nan)
        ), Source.VANES
    if case == "mag_nan":
        return dataclasses.replace(
            frame, mag=MagSample(t, _nan_vector(frame.mag.field_b_gauss, 1))
        ), Source.MAG
    if case == "mag_inf":
        return dataclasses.replace(
            frame, mag=MagSample(t, _nan_vector(frame.mag.field_b_gauss, 2, math.inf))
        ), Source.MAG
    if case == "baro_nan":
        return dataclasses.replace(
            frame, baro=BaroSample(t, math.nan, frame.baro.temperature_k)
        ), Source.BARO
    if case == "pitot_nan":
        return dataclasses.replace(frame, pitot=PitotSample(t, math.nan)), Source.PITOT
    if case == "gps_nan":
        return dataclasses.replace(
            frame,
            gps=dataclasses.replace(
                frame.gps, velocity_ned_m_s=_nan_vector(frame.gps.velocity_ned_m_s)
            ),
        ), Source.GPS
    if case == "gps_jump_100m":
        return dataclasses.replace(
            frame,
            gps=dataclasses.replace(frame.gps, position_ned_m=frame.gps.position_ned_m + 100.0),
        ), Source.GPS
    if case == "gps_stale_1s":
        return dataclasses.replace(
            frame,
            gps=GpsSample(
                frame.gps.time_us - 1_000_000, frame.gps.position_ned_m, frame.gps.velocity_ned_m_s
            ),
        ), Source.GPS
    raise ValueError(case)


EXPECTED_STATUS = {
    "vane_spike_20deg": FusionStatus.REJECTED_GATE,
    "gps_jump_100m": FusionStatus.REJECTED_GATE,
    "gps_stale_1s": FusionStatus.REJECTED_STALE,
}


@pytest.fixture(scope="module")
def converged(ekf_params):
    """State just before SPIKE_FRAME, the previous estimate and the frames."""
    truth = flight(8.0)
    frames = make_frames(truth, SensorNoise(), seed=4)
    state = state_from_known(known_start(truth), ekf_params, frames[0].imu)
    estimate = None
    for frame in frames[1:SPIKE_FRAME]:
        state, estimate, _ = step(state, frame, ekf_params)
    assert frames[SPIKE_FRAME].vanes is not None and frames[SPIKE_FRAME].gps is not None
    return state, estimate, frames


def _angles(est):
    return np.array([est.alpha_rad, est.beta_rad, est.phi_rad, est.theta_rad, est.psi_rad])


CASES = [
    "vane_spike_20deg",
    "vane_nan",
    "mag_nan",
    "mag_inf",
    "baro_nan",
    "pitot_nan",
    "gps_nan",
    "gps_jump_100m",
    "gps_stale_1s",
]


@pytest.mark.parametrize("case", CASES)
def test_bad_sample_is_rejected_counted_and_not_fused(converged, ekf_params, case):
    """GIVEN a converged filter WHEN a frame carries one corrupted sample THEN that source
    reports the rejection, its counter (only its) goes up by one, and the result equals
    that of the same frame without the sample: it was not fused."""
    state, _, frames = converged
    bad, source = _corrupt(frames[SPIKE_FRAME], case)
    new_state, estimate, diag = step(state, bad, ekf_params)
    assert diag.status_of(source) == EXPECTED_STATUS.get(case, FusionStatus.REJECTED_NONFINITE)
    assert diag.rejected(source)
    before, after = state.rejections.as_tuple(), new_state.rejections.as_tuple()
    assert [a - b for a, b in zip(after, before, strict=True)] == [int(s == source) for s in Source]
    without = dataclasses.replace(bad, **{source.name.lower(): None})
    ref_state, ref_estimate, _ = step(state, without, ekf_params)
    np.testing.assert_array_equal(new_state.nominal, ref_state.nominal)
    np.testing.assert_array_equal(new_state.covariance, ref_state.covariance)
    np.testing.assert_array_equal(_angles(estimate), _angles(ref_estimate))
    assert estimate.healthy


def test_vane_spike_does_not_move_the_estimate(converged, ekf_params):
    """GIVEN a 20 deg alpha-vane spike WHEN filtered THEN alpha, beta and the Euler angles
    change across that frame by no more than 0.01 deg beyond the normal frame's change."""
    state, previous, frames = converged
    bad, _ = _corrupt(frames[SPIKE_FRAME], "vane_spike_20deg")
    _, spiked, _ = step(state, bad, ekf_params)
    _, normal, _ = step(state, frames[SPIKE_FRAME], ekf_params)
    jump = _angles(spiked) - _angles(previous)
    usual = _angles(normal) - _angles(previous)
    assert np.all(np.abs(jump - usual) <= ANGLE_JUMP_RAD)
    assert np.all(np.abs(jump) <= math.radians(0.05))


def test_nan_imu_sample_is_rejected_and_the_last_one_held(converged, ekf_params):
    """GIVEN a NaN gyro sample WHEN filtered THEN the IMU rejection is counted, the
    prediction uses the previous sample, the state stays finite and the estimate healthy
    and within 0.05 deg of the normal frame's."""
    state, _, frames = converged
    frame = frames[SPIKE_FRAME]
    bad = dataclasses.replace(
        frame,
        imu=ImuSample(
            frame.time_us, frame.imu.specific_force_b_m_s2, _nan_vector(frame.imu.omega_b_rad_s, 0)
        ),
    )
    new_state, estimate, diag = step(state, bad, ekf_params)
    _, normal, _ = step(state, frame, ekf_params)
    assert diag.status_of(Source.IMU) == FusionStatus.REJECTED_NONFINITE
    assert new_state.rejections.imu == state.rejections.imu + 1
    assert np.all(np.isfinite(new_state.nominal)) and np.all(np.isfinite(new_state.covariance))
    assert estimate.healthy
    assert np.all(np.abs(_angles(estimate) - _angles(normal)) <= math.radians(0.05))
