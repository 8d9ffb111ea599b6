"""The suite: sample rates, noise statistics against the config, seeds and repeatability.

Sampling bounds (N = 20 000 samples per channel; see test_noise.py): sample std within
3 % (6 standard errors of 0.5 %), mean within 4 sigma/sqrt(N), and the correlation of
two independent channels within 5/sqrt(N).
"""

import dataclasses
import math

import numpy as np
import pytest

from sitl_plant.messages import GpsSample
from sitl_plant.sensors.suite import (
    SensorParams,
    initial_sensor_state,
    pack_sensors,
    sample_sensors,
    truth_of,
    truth_vectors,
    unpack_sensors,
)

from .conftest import FRAME_US, make_truth, silence

N = 20_000


def run(params, frames, seed=1, start_us=0):
    rng = np.random.default_rng(seed)
    state = initial_sensor_state(make_truth(start_us), params, rng)
    out = []
    for k in range(frames):
        state, frame = sample_sensors(state, make_truth(start_us + k * FRAME_US), params, rng)
        out.append(frame)
    return state, out


def test_one_second_gives_each_sensor_its_rate_in_samples(shipped_params):
    # GIVEN the shipped suite: IMU 250 Hz; mag, baro, pitot, vanes 50 Hz; GPS 10 Hz
    # WHEN 1 s + one GPS latency of frames run from t = 0
    latency_us = shipped_params.gps.latency_us
    _, frames = run(shipped_params, 250 + latency_us // FRAME_US)
    first_second = [f for f in frames if f.time_us < 1_000_000]
    # THEN the first second holds 250 IMU samples and 50 of each 50 Hz sensor
    assert len(first_second) == 250
    assert all(f.imu.time_us == f.time_us for f in first_second)
    for name in ("mag", "baro", "pitot", "vanes"):
        samples = [getattr(f, name) for f in first_second if getattr(f, name) is not None]
        assert len(samples) == 50, name
        assert [s.time_us for s in samples] == list(range(0, 1_000_000, 20_000)), name
    # AND 10 GPS fixes were taken in it, each arriving one latency after its time
    fixes = [(f.time_us, f.gps) for f in frames if f.gps is not None]
    assert [g.time_us for _, g in fixes] == list(range(0, 1_000_000, 100_000))
    assert all(arrival - g.time_us == latency_us for arrival, g in fixes)


def test_schedule_starts_at_switch_on_time(shipped_params):
    # GIVEN a suite switched on at t = 7 s
    _, frames = run(shipped_params, 250, start_us=7_000_000)
    # THEN the first frame reads every sensor and the 50 Hz ones follow every 20 ms
    assert frames[0].mag is not None and frames[0].baro is not None
    assert sum(f.pitot is not None for f in frames) == 50
    assert frames[5].vanes.time_us == 7_020_000


def measure_all(params):
    """Errors (measured - true) of every channel over N frames, all sensors at 250 Hz."""
    r = dataclasses.replace
    every_frame = {"period_us": FRAME_US}
    params = r(
        params,
        imu=r(
            params.imu,
            gyro_bias_sigma_rad_s=0.0,
            accel_bias_sigma_m_s2=0.0,
            gyro_bias_walk_rad_s_sqrt_s=0.0,
            accel_bias_walk_m_s2_sqrt_s=0.0,
        ),
        mag=r(params.mag, bias_sigma_gauss=0.0, **every_frame),
        baro=r(params.baro, pressure_bias_sigma_pa=0.0, **every_frame),
        pitot=r(params.pitot, bias_sigma_pa=0.0, **every_frame),
        vanes=r(params.vanes, bias_sigma_rad=0.0, **every_frame),
        gps=r(params.gps, latency_us=0, **every_frame),
    )
    truth = make_truth()
    quiet_frame = run(silence(params), 1)[1][0]
    _, frames = run(params, N, seed=42)
    rows = []
    for f in frames:
        rows.append(
            np.concatenate(
                [
                    f.imu.omega_b_rad_s - truth.omega_b_rad_s,
                    f.imu.specific_force_b_m_s2 - truth.specific_force_b_m_s2,
                    f.mag.field_b_gauss - quiet_frame.mag.field_b_gauss,
                    [
                        f.baro.static_pressure_pa - truth.static_pressure_pa,
                        f.baro.temperature_k - truth.temperature_k,
                        f.pitot.differential_pressure_pa
                        - quiet_frame.pitot.differential_pressure_pa,
                        f.vanes.alpha_rad - truth.alpha_rad,
                        f.vanes.beta_rad - truth.beta_rad,
                    ],
                    f.gps.position_ned_m - truth.position_ned_m,
                    f.gps.velocity_ned_m_s - truth.velocity_ned_m_s,
                ]
            )
        )
    return np.array(rows)


def test_noise_of_every_channel_matches_the_config(shipped_params):
    # GIVEN the shipped noise levels, biases off, every sensor read every frame
    errors = measure_all(shipped_params)
    # AND the per-sample sigmas worked out here from the file's datasheet numbers
    dt_s = FRAME_US * 1e-6
    gyro = math.radians(0.12) / 60.0 / math.sqrt(dt_s)  # 0.12 deg/sqrt(h) ARW
    accel = 0.04 / 60.0 / math.sqrt(dt_s)  # 0.04 m/s/sqrt(h) VRW
    vane = math.radians(0.1)
    expected = np.array(
        [gyro] * 3
        + [accel] * 3
        + [0.002] * 3
        + [2.0, 0.2, 5.0, vane, vane]
        + [0.5, 0.5, 1.0, 0.05, 0.05, 0.1]
    )
    # THEN each channel's std is within 3 % and its mean within 4 sigma/sqrt(N)
    std = np.std(errors, axis=0, ddof=1)
    np.testing.assert_allclose(std, expected, rtol=0.03)
    assert np.all(np.abs(np.mean(errors, axis=0)) < 4 * expected / math.sqrt(N))
    # AND the channels are uncorrelated
    corr = np.corrcoef(errors, rowvar=False)
    off_diagonal = corr[~np.eye(len(expected), dtype=bool)]
    assert np.max(np.abs(off_diagonal)) < 5 / math.sqrt(N)


def test_turn_on_biases_have_the_configured_sigmas(shipped_params):
    # GIVEN 20 000 independent switch-ons
    rng = np.random.default_rng(9)
    truth = make_truth()
    states = [initial_sensor_state(truth, shipped_params, rng) for _ in range(N)]
    gyro = np.array([s.gyro_bias_b_rad_s for s in states])
    baro = np.array([s.baro_bias_pa for s in states])
    # THEN the biases spread as configured (3 deg/h per gyro axis, 20 Pa static)
    np.testing.assert_allclose(np.std(gyro, axis=0, ddof=1), math.radians(3.0) / 3600, rtol=0.03)
    assert np.std(baro, ddof=1) == pytest.approx(20.0, rel=0.03)
    # AND the vanes start at the true angles, every sensor due now
    assert states[0].vane_lag_alpha_rad == truth.alpha_rad
    assert states[0].next_gps_us == truth.time_us and states[0].gps_pending == ()


def frame_bytes(frames):
    """Every number and time of a list of frames, as bytes (NaN-safe, bit-exact)."""
    values = []
    for frame in frames:
        for sample in (frame.imu, frame.mag, frame.baro, frame.pitot, frame.vanes, frame.gps):
            if sample is None:
                values.append(np.array([-1.0]))
                continue
            for field in dataclasses.fields(sample):
                values.append(np.atleast_1d(np.asarray(getattr(sample, field.name), float)))
    return np.concatenate(values).tobytes()


def test_same_seed_gives_bit_identical_frames_and_another_seed_does_not(shipped_params):
    # GIVEN two runs of 0.5 s with seed 1, and one with seed 2
    state_a, frames_a = run(shipped_params, 125, seed=1)
    state_b, frames_b = run(shipped_params, 125, seed=1)
    _, frames_c = run(shipped_params, 125, seed=2)
    # THEN the first two agree bit for bit and the third differs
    assert frame_bytes(frames_a) == frame_bytes(frames_b)
    np.testing.assert_array_equal(state_a.gyro_bias_b_rad_s, state_b.gyro_bias_b_rad_s)
    assert frame_bytes(frames_a) != frame_bytes(frames_c)


def test_a_period_off_the_imu_grid_is_rejected(shipped_params):
    mag = dataclasses.replace(shipped_params.mag, period_us=6000)
    with pytest.raises(ValueError, match="mag period 6000 us is not a multiple"):
        SensorParams(
            shipped_params.imu,
            mag,
            shipped_params.baro,
            shipped_params.pitot,
            shipped_params.vanes,
            shipped_params.gps,
        )


def test_negative_sigma_is_rejected_by_the_params_record(shipped_params):
    with pytest.raises(ValueError, match="noise_sigma_pa"):
        dataclasses.replace(shipped_params.pitot, noise_sigma_pa=-1.0)


def test_state_and_truth_survive_the_kernel_layout(shipped_params):
    # GIVEN a suite state with drawn biases, moved vanes and two fixes in flight
    truth = make_truth(time_us=3_000_000)
    fixes = tuple(
        GpsSample(t, np.array([1.0, 2.0, float(t)]), np.array([float(t), 5.0, 6.0]))
        for t in (2_800_000, 2_900_000)
    )
    state = dataclasses.replace(
        initial_sensor_state(truth, shipped_params, np.random.default_rng(8)),
        vane_lag_alpha_rad=0.01,
        vane_lag_beta_rad=-0.02,
        gps_pending=fixes,
        next_mag_us=3_020_000,
        next_gps_us=3_100_000,
    )
    # WHEN it is packed into the kernel's arrays and read back
    back = unpack_sensors(pack_sensors(state))
    # THEN every field is the same number
    for field in dataclasses.fields(state):
        a, b = getattr(state, field.name), getattr(back, field.name)
        if field.name == "gps_pending":
            assert [f.time_us for f in a] == [f.time_us for f in b]
            for fa, fb in zip(a, b, strict=True):
                np.testing.assert_array_equal(fa.position_ned_m, fb.position_ned_m)
                np.testing.assert_array_equal(fa.velocity_ned_m_s, fb.velocity_ned_m_s)
        else:
            np.testing.assert_array_equal(a, b, err_msg=field.name)
    # AND a truth put into the kernel's state and truth vectors reads back the same
    again = truth_of(truth.time_us, *truth_vectors(truth))
    for field in dataclasses.fields(truth):
        np.testing.assert_array_equal(
            getattr(again, field.name), getattr(truth, field.name), err_msg=field.name
        )
