"""The compiled EKF loop records the Python loop's numbers (and the byte link's), bit for bit.

Every comparison is ``np.array_equal`` of every recorded array: the compiled loop calls
the same kernels and writes out the sensor models and the wire's rounding with the same
operations in the same order, so any difference at all is a fault (a draw out of place,
a rounding done in another precision, a decision of ``fly_frame`` not reproduced).
"""

import dataclasses

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from gcs_tools import ekf_loop
from gcs_tools.closed_loop import prepare
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config
from sitl_plant.sensors.suite import INITIAL_DRAWS, initial_sensor_state, sample_sensors
from sitl_plant.simulation.frame import sensor_truth

from ..conftest import CONFIGS  # noqa: TID252

_RECORDS = ("time_s", "truth", "target_rad", "y_c_rad", "command_rad", "surface_rad", "diagnostics")


def _setup(controller="tsmc", uncertainty=True):
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(
        uncertainty
    )
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml", overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    return prepare(scenario, controller, load_plant_config(CONFIGS / "plant.toml"), autopilot)


def _sensors():
    return load_sensor_config(CONFIGS / "sensors.toml").params


def _assert_identical(a, b):
    assert a.loop.diverged == b.loop.diverged
    for name in _RECORDS:
        x, y = getattr(a.loop, name), getattr(b.loop, name)
        assert x.shape == y.shape, name
        assert np.array_equal(x, y, equal_nan=True), name
    assert np.array_equal(a.estimate, b.estimate, equal_nan=True)
    assert a.rejections == b.rejections


@pytest.fixture
def spans(monkeypatch):
    """Counts the compiled spans flown (proof that the compiled loop flew)."""
    flown = []
    original = ekf_loop.CompiledEkfRun.fly_span

    def spy(self, k0, k1):
        result = original(self, k0, k1)
        flown.append((k0, k1, result))
        return result

    monkeypatch.setattr(ekf_loop.CompiledEkfRun, "fly_span", spy)
    return flown


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("uncertainty", [False, True])
@pytest.mark.parametrize("controller", ["tsmc", "baseline"])
def test_the_paper_scenario_flies_the_python_loops_and_the_bytes_numbers(
    controller, uncertainty, seed, spans
):
    # GIVEN the paper scenario on sensors and the EKF
    setup, sensors = _setup(controller, uncertainty), _sensors()
    # WHEN it flies compiled (the default), in Python, and through real MAVLink bytes
    compiled = fly_estimated(setup, sensors, seed)
    # THEN the compiled loop flew nearly all of it, to the end, with no fallback
    assert spans, "the compiled loop never took over"
    assert spans[-1][2][1] == ekf_loop.STOP_DONE
    assert spans[0][0] < 100  # handed over within the first 0.4 s of 20 s
    reference = fly_estimated(setup, sensors, seed, reference=True)
    byte_run = fly_estimated(setup, sensors, seed, wire="bytes")
    # AND every record is the Python loop's and the byte link's, bit for bit
    _assert_identical(compiled, reference)
    _assert_identical(compiled, byte_run)
    assert compiled.loop.time_s.size == 5000  # 20 s at 250 Hz, not diverged


def test_a_field_the_compiled_wire_stops_at_is_flown_in_python(monkeypatch, spans):
    # GIVEN a compiled wire whose x-accelerometer bound (1e-9 m/s^2) refuses every frame
    bounds = ekf_loop._bounds()
    bounds[0] = (-1e-9, 1e-9)
    monkeypatch.setattr(ekf_loop, "_bounds", lambda: bounds)
    setup, sensors = _setup(), _sensors()
    # WHEN the run flies
    run = fly_estimated(setup, sensors, 1)
    # THEN the compiled loop stopped at its first frame and the whole run was flown in
    # Python instead, with the real bounds: the reference's numbers
    assert spans[0][2][1] == ekf_loop.STOP_UNSUPPORTED
    _assert_identical(run, fly_estimated(setup, sensors, 1, reference=True))


def test_the_noise_drawn_ahead_is_the_suites_draws(monkeypatch):
    # GIVEN the sensor suite at switch-on and a generator per path, same seed
    setup, params = _setup(), _sensors()
    truth = sensor_truth(setup.trim.state(), setup.trim.command, setup.plant)
    per_frame, ahead = np.random.default_rng(7), np.random.default_rng(7)
    state = initial_sensor_state(truth, params, per_frame)
    sn = np.array(
        (
            state.next_mag_us,
            state.next_baro_us,
            state.next_pitot_us,
            state.next_vanes_us,
            state.next_gps_us,
        ),
        dtype=np.int64,
    )
    sp = np.array(
        (
            params.imu.period_us,
            params.mag.period_us,
            params.baro.period_us,
            params.pitot.period_us,
            params.vanes.period_us,
            params.gps.period_us,
            params.gps.latency_us,
        ),
        dtype=np.int64,
    )
    # WHEN 600 frames (2.4 s, every sensor due many times) sample one call per frame
    frames = 600
    for k in range(frames):
        t = truth.time_us + k * params.imu.period_us
        state, _ = sample_sensors(state, dataclasses.replace(truth, time_us=t), params, per_frame)
    # AND the other generator draws the counted block in one call
    ahead.standard_normal(INITIAL_DRAWS)
    block = ahead.standard_normal(ekf_loop.draw_count(truth.time_us, sn, sp, frames))
    # THEN both generators stand at the same place of the stream
    assert per_frame.bit_generator.state == ahead.bit_generator.state
    # AND the block is the values of one call per frame (numpy draws each value afresh)
    again = np.random.default_rng(11)
    split = np.concatenate([again.standard_normal(n) for n in (12, 15, 3, 26)])
    assert np.array_equal(split, np.random.default_rng(11).standard_normal(56))
    assert block.size > 12 * frames
