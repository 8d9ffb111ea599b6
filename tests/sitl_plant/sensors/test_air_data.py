"""Air data: barometer and pitot read the truth without errors; vane lag dynamics."""

import dataclasses
import math

import numpy as np
import pytest

from sitl_plant.sensors.air_data import (
    BARO_DRAWS,
    PITOT_DRAWS,
    impact_pressure_pa,
    sample_barometer,
    sample_pitot,
    step_vane_lag,
    vane_lag_gain,
)
from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, make_truth


def test_quiet_barometer_reads_static_pressure_and_temperature_exactly(quiet_params):
    truth = make_truth(time_us=20_000)
    sample = sample_barometer(truth, 0.0, quiet_params.baro, np.ones(BARO_DRAWS))
    assert sample.time_us == 20_000
    assert sample.static_pressure_pa == truth.static_pressure_pa
    assert sample.temperature_k == truth.temperature_k
    biased = sample_barometer(truth, 12.5, quiet_params.baro, np.zeros(BARO_DRAWS))
    assert biased.static_pressure_pa == truth.static_pressure_pa + 12.5


def test_impact_pressure_at_mach_0_6_is_the_isentropic_value():
    # GIVEN p_s = 61 640 Pa, M = 0.6 (4000 m cruise)
    p_s, mach, gamma = 61_640.0, 0.6, 1.4
    # AND the total pressure written from the general isentropic relation
    p_t = p_s * (1.0 + (gamma - 1.0) / 2.0 * mach**2) ** (gamma / (gamma - 1.0))
    # THEN q_c = p_t - p_s (~16 980 Pa; the incompressible 0.7 p M^2 would give 15 530 Pa)
    assert impact_pressure_pa(p_s, mach) == pytest.approx(p_t - p_s, rel=1e-14)
    assert impact_pressure_pa(p_s, mach) == pytest.approx(16_982.0, rel=1e-4)


def test_impact_pressure_is_continuous_at_mach_1_and_matches_the_rayleigh_table():
    # Anderson, Modern Compressible Flow, table A.2: p02/p1 = 5.640 at M = 2
    assert impact_pressure_pa(1.0, 2.0) == pytest.approx(5.640 - 1.0, abs=2e-3)
    below, above = impact_pressure_pa(1.0, 1.0), impact_pressure_pa(1.0, 1.0 + 1e-9)
    assert above == pytest.approx(below, abs=1e-8)
    assert impact_pressure_pa(50_000.0, 0.0) == 0.0


def test_quiet_pitot_reads_the_impact_pressure_exactly(quiet_params):
    truth = make_truth(time_us=60_000)
    sample = sample_pitot(truth, 0.0, quiet_params.pitot, np.ones(PITOT_DRAWS))
    assert sample.time_us == 60_000
    assert sample.differential_pressure_pa == impact_pressure_pa(
        truth.static_pressure_pa, truth.mach
    )


def test_vane_lag_gain_is_exact_discretisation():
    assert vane_lag_gain(0.004, 0.02) == pytest.approx(1.0 - math.exp(-0.2), rel=1e-15)
    assert vane_lag_gain(0.004, 0.0) == 1.0
    # a vane at the true angle stays there bit for bit
    assert step_vane_lag(0.123, 0.123, 0.3) == 0.123


def run_vanes(params, alphas_rad, beta_rad=0.0, alpha0_rad=0.0):
    """Vane samples (time_us, alpha, beta) over frames of the given true alphas."""
    rng = np.random.default_rng(0)
    state = initial_sensor_state(make_truth(alpha_rad=alpha0_rad, beta_rad=beta_rad), params, rng)
    samples = []
    for k, alpha in enumerate(alphas_rad):
        state, frame = sample_sensors(
            state, make_truth(k * FRAME_US, alpha_rad=alpha, beta_rad=beta_rad), params, rng
        )
        if frame.vanes is not None:
            samples.append((frame.vanes.time_us, frame.vanes.alpha_rad, frame.vanes.beta_rad))
    return samples


def test_vane_step_response_at_one_time_constant_is_1_minus_exp_minus_1(quiet_params):
    # GIVEN quiet vanes with tau = 20 ms read at 50 Hz, resting at alpha = 0
    assert quiet_params.vanes.time_constant_s == 0.02
    assert quiet_params.vanes.period_us == 20_000
    # WHEN alpha steps to 0.1 rad at t = 0 and stays
    samples = run_vanes(quiet_params, [0.1] * 400)
    # THEN the vane reads 0 at the step, 0.1 (1 - e^-1) one time constant later
    assert samples[0] == (0, 0.0, 0.0)
    assert samples[1][0] == 20_000
    assert samples[1][1] == pytest.approx(0.1 * (1.0 - math.exp(-1.0)), abs=1e-9)
    assert samples[2][1] == pytest.approx(0.1 * (1.0 - math.exp(-2.0)), abs=1e-9)
    # AND once settled (80 time constants) it reads the truth
    assert samples[-1][1] == pytest.approx(0.1, rel=1e-12)


def test_vanes_at_rest_read_the_truth_exactly(quiet_params):
    # GIVEN vanes switched on at the true angles, and constant angles
    samples = run_vanes(quiet_params, [0.046] * 50, beta_rad=-0.003, alpha0_rad=0.046)
    # THEN every reading equals the truth bit for bit
    assert all(s[1] == 0.046 and s[2] == -0.003 for s in samples)


def test_vanes_without_lag_follow_the_previous_frame(quiet_params):
    # GIVEN tau = 0: the lag output is the angle held from the frame before
    params = dataclasses.replace(
        quiet_params, vanes=dataclasses.replace(quiet_params.vanes, time_constant_s=0.0)
    )
    samples = run_vanes(params, [0.2] * 10)
    assert samples[1][1] == 0.2
