"""GPS: quiet fixes read the truth; each fix arrives one latency after it was taken."""

import dataclasses

import numpy as np

from sitl_plant.messages import GpsSample
from sitl_plant.sensors.gps import GPS_DRAWS, deliver_gps_fix, take_gps_fix
from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, make_truth


def test_quiet_fix_reads_position_and_velocity_exactly(quiet_params):
    truth = make_truth(time_us=300_000)
    fix = take_gps_fix(truth, quiet_params.gps, np.ones(GPS_DRAWS))
    assert fix.time_us == 300_000
    np.testing.assert_array_equal(fix.position_ned_m, truth.position_ned_m)
    np.testing.assert_array_equal(fix.velocity_ned_m_s, truth.velocity_ned_m_s)


def test_fix_noise_uses_horizontal_and_vertical_sigmas(shipped_params):
    fix = take_gps_fix(make_truth(), shipped_params.gps, np.ones(GPS_DRAWS))
    np.testing.assert_allclose(
        fix.position_ned_m - make_truth().position_ned_m, [0.5, 0.5, 1.0], rtol=1e-12
    )
    np.testing.assert_allclose(
        fix.velocity_ned_m_s - make_truth().velocity_ned_m_s, [0.05, 0.05, 0.1], rtol=1e-9
    )


def test_delivery_waits_for_the_latency_and_keeps_the_order():
    fixes = tuple(GpsSample(t, np.zeros(3), np.zeros(3)) for t in (0, 100_000))
    assert deliver_gps_fix(fixes, 99_999, 100_000) == (fixes, None)
    pending, delivered = deliver_gps_fix(fixes, 100_000, 100_000)
    assert delivered is fixes[0] and pending == fixes[1:]
    assert deliver_gps_fix((), 10**9, 0) == ((), None)


def test_suite_delivers_each_fix_one_latency_late_with_the_truth_of_its_time(quiet_params):
    # GIVEN a quiet GPS at 10 Hz with 0.1 s latency, and a truth that moves each frame
    assert quiet_params.gps.latency_us == 100_000
    rng = np.random.default_rng(1)
    state = initial_sensor_state(make_truth(0), quiet_params, rng)
    arrivals = []

    def truth_at(t_us):
        return make_truth(t_us, position_ned_m=np.array([200.0 * t_us * 1e-6, 0.0, -4000.0]))

    # WHEN 0.5 s of frames run
    for k in range(125):
        state, frame = sample_sensors(state, truth_at(k * FRAME_US), quiet_params, rng)
        if frame.gps is not None:
            arrivals.append((frame.time_us, frame.gps))
        # fixes in flight are held in the state until they are due
        assert all(frame.time_us < f.time_us + 100_000 for f in state.gps_pending)
    # THEN fixes taken at 0, 0.1, ... 0.3 s arrive 0.1 s later, carrying their own time
    assert [t for t, _ in arrivals] == [100_000, 200_000, 300_000, 400_000]
    for arrival_us, fix in arrivals:
        assert arrival_us - fix.time_us == 100_000
        np.testing.assert_array_equal(fix.position_ned_m, truth_at(fix.time_us).position_ned_m)


def test_zero_latency_delivers_in_the_frame_the_fix_is_taken(quiet_params):
    params = dataclasses.replace(
        quiet_params, gps=dataclasses.replace(quiet_params.gps, latency_us=0)
    )
    rng = np.random.default_rng(1)
    state = initial_sensor_state(make_truth(0), params, rng)
    state, frame = sample_sensors(state, make_truth(0), params, rng)
    assert frame.gps is not None and frame.gps.time_us == 0 and state.gps_pending == ()
