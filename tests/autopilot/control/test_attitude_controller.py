"""TSMC and baseline steps: engagement, NaN guard, speed, and closed loop."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import pytest
from morelli_truth_plant import observe, simulate, trim_level

from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control.onboard_model import evaluate_onboard_model


@pytest.mark.parametrize("ctrl", [attitude_controller, baseline_backstepping])
def test_engagement_in_steady_flight_is_bumpless(ctrl, ap_config, cruise_input):
    """GIVEN the engagement state at a condition with zero rates and target = current
    WHEN one step runs THEN the command equals the actual deflection (no jump)."""
    gains = ap_config.tsmc if ctrl is attitude_controller else ap_config.baseline
    inp = replace(
        cruise_input,
        p_rad_s=0.0,
        q_rad_s=0.0,
        r_rad_s=0.0,
        alpha_target_rad=cruise_input.alpha_rad,
        beta_target_rad=cruise_input.beta_rad,
        phi_target_rad=cruise_input.phi_rad,
    )
    state = ctrl.initial_state(inp, gains, ap_config.onboard_model)
    _, out = ctrl.step(state, inp, 0.004, gains, ap_config.onboard_model)
    cmd = [out.elevator_cmd_rad, out.aileron_cmd_rad, out.rudder_cmd_rad]
    np.testing.assert_allclose(cmd, [inp.elevator_rad, inp.aileron_rad, inp.rudder_rad], atol=1e-9)
    assert out.diagnostics.valid


@pytest.mark.parametrize("ctrl", [attitude_controller, baseline_backstepping])
def test_nan_input_never_reaches_a_surface(ctrl, ap_config, cruise_input):
    """GIVEN a NaN in the estimate WHEN stepped THEN the command holds the actual
    deflections, the state is unchanged and diagnostics.valid is False."""
    gains = ap_config.tsmc if ctrl is attitude_controller else ap_config.baseline
    state = ctrl.initial_state(cruise_input, gains, ap_config.onboard_model)
    bad = replace(cruise_input, q_rad_s=float("nan"))
    new, out = ctrl.step(state, bad, 0.004, gains, ap_config.onboard_model)
    assert not out.diagnostics.valid
    assert out.elevator_cmd_rad == cruise_input.elevator_rad
    np.testing.assert_array_equal(new.to_array(), state.to_array())


@pytest.mark.parametrize("ctrl", [attitude_controller, baseline_backstepping])
def test_inner_observer_is_fed_the_actual_deflections(ctrl, ap_config, cruise_input):
    """GIVEN two steps from the same state whose inputs differ only in the ACTUAL surface
    deflections (A, and A + (2, -1.5, 1) deg) WHEN both are followed by the same step
    THEN M2_hat of that step differs by -(1 - exp(-L2 dt)) (F(A) - F(B)), the exact
    discretisation of eq. (10) with F = f2 + g2 u of the onboard model at each input and
    L2 = c2 (1 + x2^2)."""
    gains = ap_config.tsmc if ctrl is attitude_controller else ap_config.baseline
    model, dt = ap_config.onboard_model, 0.004
    inp_a = cruise_input
    inp_b = replace(
        cruise_input,
        elevator_rad=cruise_input.elevator_rad + math.radians(2.0),
        aileron_rad=cruise_input.aileron_rad - math.radians(1.5),
        rudder_rad=cruise_input.rudder_rad + math.radians(1.0),
    )
    state = ctrl.initial_state(cruise_input, gains, model)
    m2 = []
    for inp in (inp_a, inp_b):
        new, _ = ctrl.step(state, inp, dt, gains, model)
        _, out = ctrl.step(new, cruise_input, dt, gains, model)
        m2.append(out.diagnostics.m2_hat_rad_s2)
    known = []
    for inp in (inp_a, inp_b):
        terms = evaluate_onboard_model(inp, model)
        u = np.array([inp.elevator_rad, inp.aileron_rad, inp.rudder_rad])
        known.append(terms.f2_rad_s2 + terms.g2_rad_s2_per_rad @ u)
    x2 = np.array([cruise_input.p_rad_s, cruise_input.q_rad_s, cruise_input.r_rad_s])
    gain = gains.ndo.inner_gain_1_s * (1.0 + x2**2)
    predicted = -(1.0 - np.exp(-gain * dt)) * (known[0] - known[1])
    assert np.abs(predicted).max() > 1e-4  # far above the tolerance below
    np.testing.assert_allclose(m2[0] - m2[1], predicted, rtol=1e-6, atol=1e-10)


def test_flat_kernel_step_time_under_20_us(ap_config, cruise_input):
    """GIVEN the compiled TSMC kernel WHEN called 20 000 times THEN the median call
    (perf_counter_ns around the flat entry point) is under 20 us."""
    g, m = ap_config.tsmc, ap_config.onboard_model
    s = attitude_controller.initial_state(cruise_input, g, m).to_array()
    x = cruise_input.to_array()
    kernel = attitude_controller.tsmc_step_kernel
    kernel(s, x, 0.004, g.packed, m.packed, m.morelli_coefficients)
    times = []
    for _ in range(20_000):
        t0 = time.perf_counter_ns()
        s, _ = kernel(s, x, 0.004, g.packed, m.packed, m.morelli_coefficients)
        times.append(time.perf_counter_ns() - t0)
    assert np.median(times) / 1e3 < 20.0


def _fly(ap_config, ctrl, gains, uncertain):
    m = ap_config.onboard_model
    trim = trim_level(m, 200.0)

    def schedule(t):
        if t < 1.0:
            return (trim.alpha_rad, 0.0, 0.0)
        if t < 4.0:
            return (math.radians(5.0), 0.0, math.radians(20.0))
        return (trim.alpha_rad, 0.0, 0.0)

    x0 = np.array(
        [
            200 * math.cos(trim.alpha_rad),
            0,
            200 * math.sin(trim.alpha_rad),
            0,
            trim.alpha_rad,
            0,
            0,
            0,
            0,
        ]
    )
    inp = observe(x0, [trim.elevator_rad, 0, 0], schedule(0), 0.2)
    kernel = ctrl.tsmc_step_kernel if ctrl is attitude_controller else ctrl.baseline_step_kernel
    s0 = ctrl.initial_state(inp, gains, m).to_array()
    _, x1, cmd, y_c = simulate(
        kernel, s0, gains, m, ap_config.actuator_model, trim, schedule, 8.0, uncertain
    )
    err_deg = np.degrees(x1 - y_c)
    travel_deg = np.sum(np.abs(np.diff(np.degrees(cmd), axis=0)), axis=0)
    return err_deg, travel_deg


@pytest.mark.slow
@pytest.mark.parametrize("uncertain", [False, True])
def test_closed_loop_tsmc_tracks_alpha_and_roll_steps(ap_config, uncertain):
    """GIVEN the Morelli truth plant at 200 m/s (optionally with the paper's coefficient
    scaling and moment disturbance) WHEN alpha 1 -> 5 deg and phi 0 -> 20 -> 0 deg are
    flown with the shipped TSMC THEN the tracking error of y_c stays below 0.5 deg
    (alpha), 0.2 deg (beta), 1.5 deg (phi) and surface travel stays below 100/200/600 deg
    (no chattering)."""
    err, travel = _fly(ap_config, attitude_controller, ap_config.tsmc, uncertain)
    assert np.all(np.abs(err).max(axis=0) < [0.5, 0.2, 1.5])
    assert np.all(travel < [100.0, 200.0, 600.0])
