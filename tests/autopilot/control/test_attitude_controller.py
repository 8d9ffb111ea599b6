"""TSMC and baseline steps: engagement, NaN guard, the inner observer, and closed loop.

The step's wall time is measured in ``benchmarks/closed_loop_speed.py``, not here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from morelli_truth_plant import observe, simulate, trim_level

from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control.layout import output_view, pack_input
from autopilot.control.onboard_model import model_terms_kernel

KERNELS = {
    "tsmc": (attitude_controller.tsmc_step_kernel, attitude_controller.initial_state_kernel),
    "baseline": (
        baseline_backstepping.baseline_step_kernel,
        baseline_backstepping.initial_state_kernel,
    ),
}


def _gains(ap_config, ctrl: str) -> np.ndarray:
    return ap_config.tsmc.packed if ctrl == "tsmc" else ap_config.baseline.packed


def _engage_and_step(ap_config, ctrl, engage_at, steps):
    """The engagement state at ``engage_at`` (a ControlInput) stepped on each of ``steps``."""
    step, init = KERNELS[ctrl]
    m, gains = ap_config.onboard_model, _gains(ap_config, ctrl)
    state = init(pack_input(*engage_at), gains, m.packed, m.morelli_coefficients)
    out = None
    for inp in steps:
        state, out = step(state, pack_input(*inp), 0.004, gains, m.packed, m.morelli_coefficients)
    return state, out


@pytest.mark.parametrize("ctrl", ["tsmc", "baseline"])
def test_engagement_in_steady_flight_is_bumpless(ctrl, ap_config, cruise_input):
    """GIVEN the engagement state at a condition with zero rates and target = current
    WHEN one step runs THEN the command equals the actual deflection (no jump)."""
    inp = cruise_input._replace(x2=np.zeros(3), target=cruise_input.x1.copy())
    _, out = _engage_and_step(ap_config, ctrl, inp, [inp])
    o = output_view(out)
    np.testing.assert_allclose(o.command, inp.surfaces, atol=1e-9)
    assert o.valid[0] == 1.0


@pytest.mark.parametrize("ctrl", ["tsmc", "baseline"])
def test_nan_input_never_reaches_a_surface(ctrl, ap_config, cruise_input):
    """GIVEN a NaN in the estimate WHEN stepped THEN the command holds the actual
    deflections, the state is unchanged and the output's valid flag is 0."""
    step, _ = KERNELS[ctrl]
    m, gains = ap_config.onboard_model, _gains(ap_config, ctrl)
    state, _ = _engage_and_step(ap_config, ctrl, cruise_input, [])
    bad = cruise_input._replace(x2=np.array([0.1, math.nan, -0.04]))
    new, out = step(state, pack_input(*bad), 0.004, gains, m.packed, m.morelli_coefficients)
    o = output_view(out)
    assert o.valid[0] == 0.0
    np.testing.assert_array_equal(o.command, cruise_input.surfaces)
    np.testing.assert_array_equal(new, state)


@pytest.mark.parametrize("ctrl", ["tsmc", "baseline"])
def test_inner_observer_is_fed_the_actual_deflections(ctrl, ap_config, cruise_input):
    """GIVEN two steps from the same state whose inputs differ only in the ACTUAL surface
    deflections (A, and A + (2, -1.5, 1) deg) WHEN both are followed by the same step
    THEN M2_hat of that step differs by -(1 - exp(-L2 dt)) (F(A) - F(B)), the exact
    discretisation of eq. (10) with F = f2 + g2 u of the onboard model at each input and
    L2 = c2 (1 + x2^2)."""
    model, dt = ap_config.onboard_model, 0.004
    inp_a = cruise_input
    inp_b = cruise_input._replace(surfaces=cruise_input.surfaces + np.radians([2.0, -1.5, 1.0]))
    m2 = []
    for inp in (inp_a, inp_b):
        _, out = _engage_and_step(ap_config, ctrl, cruise_input, [inp, cruise_input])
        m2.append(output_view(out).m2_hat.copy())
    known = []
    for inp in (inp_a, inp_b):
        _, _, f2, g2, _, _ = model_terms_kernel(
            pack_input(*inp), model.packed, model.morelli_coefficients
        )
        known.append(f2 + g2 @ inp.surfaces)
    x2 = cruise_input.x2
    gain = ap_config.tsmc.ndo.inner_gain_1_s * (1.0 + x2**2)
    predicted = -(1.0 - np.exp(-gain * dt)) * (known[0] - known[1])
    assert np.abs(predicted).max() > 1e-4  # far above the tolerance below
    np.testing.assert_allclose(m2[0] - m2[1], predicted, rtol=1e-6, atol=1e-10)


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
    s0 = ctrl.initial_state_kernel(inp, gains.packed, m.packed, m.morelli_coefficients)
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
