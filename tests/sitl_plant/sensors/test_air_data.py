"""Air data: barometer and pitot read the truth without errors; vane lag dynamics.

The pitot references are Anderson, *Modern Compressible Flow*, 3rd ed.: the isentropic
total pressure (eq. 3.30) below Mach 1 and the Rayleigh pitot-tube formula (eq. 8.80)
above it, written here in their general-gamma forms, and table A.2 (p02/p1 = 5.640 at
Mach 2).
"""

import dataclasses
import math

import numpy as np
import pytest

from sitl_plant.sensors.air_data import vane_lag_gain
from sitl_plant.sensors.suite import initial_sensor_state, sample_sensors

from .conftest import FRAME_US, draws, frame_with_draws, make_truth, switch_on

GAMMA = 1.4


def isentropic_impact_pressure(p_s, mach):
    """p_t - p_s of isentropic flow brought to rest (Anderson eq. 3.30)."""
    return p_s * ((1.0 + (GAMMA - 1.0) / 2.0 * mach**2) ** (GAMMA / (GAMMA - 1.0)) - 1.0)


def rayleigh_impact_pressure(p_s, mach):
    """p_02 - p_1 behind a normal shock, brought to rest (Anderson eq. 8.80)."""
    m2 = mach**2
    ratio = ((GAMMA + 1.0) ** 2 * m2 / (4.0 * GAMMA * m2 - 2.0 * (GAMMA - 1.0))) ** (
        GAMMA / (GAMMA - 1.0)
    ) * ((1.0 - GAMMA + 2.0 * GAMMA * m2) / (GAMMA + 1.0))
    return p_s * (ratio - 1.0)


def sample_frame(params, truth, fill=0.0, **state_changes):
    """The frame and next state of one kernel frame at switch-on, every draw ``fill``."""
    state = switch_on(truth, params, **state_changes)
    next_state, frame = frame_with_draws(
        state, truth, params, draws(state, truth.time_us, fill=fill)
    )
    return frame, next_state


def pitot_reading(params, static_pressure_pa, mach):
    truth = make_truth(static_pressure_pa=static_pressure_pa, mach=mach)
    frame, _ = sample_frame(params, truth)
    return frame.pitot.differential_pressure_pa


def test_quiet_barometer_reads_static_pressure_and_temperature_exactly(quiet_params):
    # GIVEN a quiet barometer, every draw of the frame 1
    truth = make_truth(time_us=20_000)
    # WHEN it is read
    frame, _ = sample_frame(quiet_params, truth, fill=1.0)
    # THEN it reads the true static pressure and temperature, at the truth's time
    assert frame.baro.time_us == 20_000
    assert frame.baro.static_pressure_pa == truth.static_pressure_pa
    assert frame.baro.temperature_k == truth.temperature_k
    # AND a pressure bias adds to the pressure (and not to the temperature)
    frame, _ = sample_frame(quiet_params, truth, baro_bias_pa=12.5)
    assert frame.baro.static_pressure_pa == truth.static_pressure_pa + 12.5
    assert frame.baro.temperature_k == truth.temperature_k


def test_impact_pressure_at_mach_0_6_is_the_isentropic_value(quiet_params):
    # GIVEN p_s = 61 640 Pa, M = 0.6 (4000 m cruise), a quiet pitot
    p_s, mach = 61_640.0, 0.6
    # WHEN it is read
    q_c = pitot_reading(quiet_params, p_s, mach)
    # THEN it reads p_t - p_s (~16 980 Pa; the incompressible 0.7 p M^2 would give 15 530 Pa)
    assert q_c == pytest.approx(isentropic_impact_pressure(p_s, mach), rel=1e-14)
    assert q_c == pytest.approx(16_982.0, rel=1e-4)


def test_impact_pressure_is_continuous_at_mach_1_and_matches_the_rayleigh_table(quiet_params):
    # GIVEN a quiet pitot at p_s = 1 Pa
    # THEN at Mach 2 it reads p02/p1 - 1 of Anderson's table A.2 (5.640 - 1)
    assert pitot_reading(quiet_params, 1.0, 2.0) == pytest.approx(5.640 - 1.0, abs=2e-3)
    # AND above Mach 1 the Rayleigh formula, below it the isentropic one
    for mach in (1.2, 2.0, 3.5):
        assert pitot_reading(quiet_params, 1.0, mach) == pytest.approx(
            rayleigh_impact_pressure(1.0, mach), rel=1e-12
        ), mach
    for mach in (0.1, 0.9, 1.0):
        assert pitot_reading(quiet_params, 1.0, mach) == pytest.approx(
            isentropic_impact_pressure(1.0, mach), rel=1e-12
        ), mach
    # AND the two branches meet at Mach 1 (the shock vanishes there)
    below, above = pitot_reading(quiet_params, 1.0, 1.0), pitot_reading(quiet_params, 1.0, 1 + 1e-9)
    assert above == pytest.approx(below, abs=1e-8)
    # AND at rest there is no impact pressure
    assert pitot_reading(quiet_params, 50_000.0, 0.0) == 0.0


def test_quiet_pitot_reads_the_impact_pressure_exactly(quiet_params):
    # GIVEN a quiet pitot, every draw of the frame 1
    truth = make_truth(time_us=60_000)
    # WHEN it is read
    frame, _ = sample_frame(quiet_params, truth, fill=1.0)
    # THEN it reads the impact pressure of the true static pressure and Mach, at its time
    q_c = isentropic_impact_pressure(truth.static_pressure_pa, truth.mach)
    assert frame.pitot.time_us == 60_000
    assert frame.pitot.differential_pressure_pa == pytest.approx(q_c, rel=1e-14)
    # AND a zero-offset bias adds to it
    biased, _ = sample_frame(quiet_params, truth, pitot_bias_pa=-3.0)
    assert biased.pitot.differential_pressure_pa == frame.pitot.differential_pressure_pa - 3.0


def test_vane_lag_gain_is_exact_discretisation(quiet_params):
    # GIVEN a 4 ms step and tau = 20 ms
    # THEN the gain is 1 - exp(-dt/tau), and 1 without lag
    assert vane_lag_gain(0.004, 0.02) == pytest.approx(1.0 - math.exp(-0.2), rel=1e-15)
    assert vane_lag_gain(0.004, 0.0) == 1.0
    # AND GIVEN a vane at 0 and a true angle of 0.1 rad held over one frame
    assert quiet_params.vanes.time_constant_s == 0.02
    assert quiet_params.imu.period_us == 4000
    truth = make_truth(alpha_rad=0.1, beta_rad=-0.05)
    _, state = sample_frame(quiet_params, truth, vane_lag_alpha_rad=0.0, vane_lag_beta_rad=0.0)
    # THEN one frame later the vane is that gain of the way there
    assert state.vane_lag_alpha_rad == pytest.approx(0.1 * (1.0 - math.exp(-0.2)), rel=1e-14)
    assert state.vane_lag_beta_rad == pytest.approx(-0.05 * (1.0 - math.exp(-0.2)), rel=1e-14)
    # AND a vane at the true angle stays there bit for bit
    truth = make_truth(alpha_rad=0.123, beta_rad=-0.004)
    _, state = sample_frame(quiet_params, truth)
    assert (state.vane_lag_alpha_rad, state.vane_lag_beta_rad) == (0.123, -0.004)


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
    assert len(samples) == 10
    assert all(s[1] == 0.046 and s[2] == -0.003 for s in samples)


def test_vanes_without_lag_follow_the_previous_frame(quiet_params):
    # GIVEN tau = 0: the lag output is the angle held from the frame before
    params = dataclasses.replace(
        quiet_params, vanes=dataclasses.replace(quiet_params.vanes, time_constant_s=0.0)
    )
    # WHEN alpha steps from 0 to 0.2 rad at t = 0 and then ramps by 0.01 rad a frame
    alphas = [0.2 + 0.01 * k for k in range(15)]
    samples = run_vanes(params, alphas)
    # THEN the vane reads 0 at the step, and at each later sample exactly the angle of the
    # frame before it (frames 5 and 10 are the 50 Hz sample frames)
    assert samples[0] == (0, 0.0, 0.0)
    assert [s[0] for s in samples] == [0, 20_000, 40_000]
    assert samples[1][1] == alphas[4] and samples[2][1] == alphas[9]
