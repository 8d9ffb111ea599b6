"""GPS: quiet fixes read the truth; each fix arrives one latency after it was taken."""

import dataclasses

import numpy as np
import pytest

from sitl_plant.messages import GpsSample
from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, draws, frame_with_draws, make_truth, switch_on


def with_gps(params, **changes):
    return dataclasses.replace(params, gps=dataclasses.replace(params.gps, **changes))


def test_quiet_fix_reads_position_and_velocity_exactly(quiet_params):
    # GIVEN a quiet GPS switched on at 0.3 s, every draw of the frame 1
    truth = make_truth(time_us=300_000)
    state = switch_on(truth, quiet_params)
    # WHEN the frame takes a fix
    state, frame = frame_with_draws(state, truth, quiet_params, draws(state, 300_000, fill=1.0))
    # THEN the fix in flight is valid at 0.3 s and holds the true position and velocity
    assert frame.gps is None  # still one latency from arriving
    (fix,) = state.gps_pending
    assert fix.time_us == 300_000
    np.testing.assert_array_equal(fix.position_ned_m, truth.position_ned_m)
    np.testing.assert_array_equal(fix.velocity_ned_m_s, truth.velocity_ned_m_s)


def test_fix_noise_uses_horizontal_and_vertical_sigmas(shipped_params):
    # GIVEN the shipped GPS (0.5 m / 1.0 m position, 0.05 / 0.1 m/s velocity sigmas, from
    # configs/sensors.toml) delivering at once, every other sensor noisy and due too
    params = with_gps(shipped_params, latency_us=0)
    truth = make_truth()
    state = switch_on(truth, params)
    # AND chosen GPS draws (position N, E, D, velocity N, E, D), the other draws random
    z_gps = np.array([1.0, -2.0, 3.0, 0.5, -1.0, 2.0])
    z = draws(state, 0, gps=z_gps)
    z[:-6] = np.random.default_rng(4).standard_normal(z.size - 6)
    # WHEN the frame takes and delivers its fix
    _, frame = frame_with_draws(state, truth, params, z)
    # THEN each axis is off the truth by its draw times its sigma
    np.testing.assert_allclose(
        frame.gps.position_ned_m - truth.position_ned_m, [0.5, -1.0, 3.0], rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        frame.gps.velocity_ned_m_s - truth.velocity_ned_m_s,
        [0.025, -0.05, 0.2],
        rtol=0,
        atol=1e-12,
    )


def test_delivery_waits_for_the_latency_and_keeps_the_order(quiet_params):
    # GIVEN fixes taken at 0 and 0.1 s in flight, 0.1 s latency, no new fix due
    assert quiet_params.gps.latency_us == 100_000
    fixes = tuple(
        GpsSample(t, np.array([float(t), 1.0, 2.0]), np.array([3.0, 4.0, float(t)]))
        for t in (0, 100_000)
    )
    state = switch_on(make_truth(), quiet_params, gps_pending=fixes, next_gps_us=10**12)

    def frame_at(state, t_us):
        truth = make_truth(t_us)
        return frame_with_draws(state, truth, quiet_params, draws(state, t_us))

    # WHEN a frame runs 1 us before the first is due
    early, frame = frame_at(state, 99_999)
    # THEN nothing arrives and both stay in flight
    assert frame.gps is None
    assert [f.time_us for f in early.gps_pending] == [0, 100_000]
    # WHEN a frame runs when the first is due
    later, frame = frame_at(state, 100_000)
    # THEN the first arrives with its own time and numbers, and the second waits
    assert frame.gps.time_us == 0
    np.testing.assert_array_equal(frame.gps.position_ned_m, fixes[0].position_ned_m)
    np.testing.assert_array_equal(frame.gps.velocity_ned_m_s, fixes[0].velocity_ned_m_s)
    assert [f.time_us for f in later.gps_pending] == [100_000]
    # WHEN both are long overdue
    late, frame = frame_at(state, 10**9)
    # THEN one arrives per frame, oldest first
    assert frame.gps.time_us == 0 and [f.time_us for f in late.gps_pending] == [100_000]
    late, frame = frame_at(late, 10**9 + FRAME_US)
    assert frame.gps.time_us == 100_000 and late.gps_pending == ()
    np.testing.assert_array_equal(frame.gps.position_ned_m, fixes[1].position_ned_m)
    # AND with nothing in flight nothing arrives, however late
    late, frame = frame_at(late, 10**9 + 2 * FRAME_US)
    assert frame.gps is None and late.gps_pending == ()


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
    # GIVEN a GPS with no latency
    params = with_gps(quiet_params, latency_us=0)
    rng = np.random.default_rng(1)
    state = initial_sensor_state(make_truth(0), params, rng)
    # WHEN the first frame takes a fix
    state, frame = sample_sensors(state, make_truth(0), params, rng)
    # THEN it arrives in that frame and nothing stays in flight
    assert frame.gps is not None and frame.gps.time_us == 0 and state.gps_pending == ()


def test_more_fixes_in_flight_than_the_ring_holds_is_an_error(quiet_params):
    # GIVEN a fix every frame and a latency of 1 s: 16 frames put 16 fixes in flight
    params = with_gps(quiet_params, period_us=FRAME_US, latency_us=1_000_000)
    rng = np.random.default_rng(1)
    state = initial_sensor_state(make_truth(0), params, rng)
    for k in range(16):
        state, _ = sample_sensors(state, make_truth(k * FRAME_US), params, rng)
    assert len(state.gps_pending) == 16
    # WHEN a 17th fix is due before any has arrived
    # THEN the suite refuses rather than losing a fix
    with pytest.raises(ValueError, match="GPS fixes in flight"):
        sample_sensors(state, make_truth(16 * FRAME_US), params, rng)
