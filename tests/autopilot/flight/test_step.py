"""Flight step: holds of the command, and re-engagement after them.

The decisions are ``frame_step.step_frame``'s; these tests drive it through its typed face
(``flight_step``, ``fly_frame``) and, for an unhealthy estimate, through its frame record
with the estimate given whole and flagged unhealthy (how the filter's start and truth
feedback enter the step).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import attitude_controller, layout
from autopilot.control.layout import gains_view, input_view, output_view
from autopilot.control.onboard_model import model_terms_kernel
from autopilot.flight import frame_step as fs
from autopilot.flight.step import (
    FlightState,
    estimate_vector,
    flight_step,
    output_of,
    schedule_record,
)
from autopilot.flight.targets import TargetSchedule

HOLD_CAUSES = ("unhealthy estimate", "invalid step")


def _unhealthy_step(state: FlightState, frame, target, law):
    """``flight_step`` with the frame's estimate given whole and unhealthy (NaN)."""
    memory = state.memory.copy()
    f = fs.new_record(fs.FRAME)
    f.time_us, f.reported = frame.time_us, math.nan
    f.estimate_given, f.given, f.given_variance, f.given_healthy = True, math.nan, math.nan, False
    out = fs.new_record(fs.STEP)
    fs.step_frame(memory, schedule_record(TargetSchedule(target)), f, law.record, out)
    gains = law.gains if memory[0].engaged else None
    return FlightState(memory, gains, None), output_of(out, frame.time_us)


def _hold(turn, n: int, cause: str):
    """Fly ``n`` frames from ``turn`` with the command held for ``cause``; the state after.

    ``unhealthy estimate``: the estimate of each frame is flagged unhealthy.
    ``invalid step``: a NaN throttle makes the onboard model's f1 NaN, so the
    controller's step is invalid (the throttle is restored afterwards).
    """
    state = turn.state
    for j in range(n):
        frame = turn.frames[turn.k + j]
        held = state.surfaces_rad
        if cause == "invalid step":
            state = state.replace(throttle_frac=math.nan)
            state, out = flight_step(state, frame, turn.target, turn.law)
        else:
            state, out = _unhealthy_step(state, frame, turn.target, turn.law)
        assert output_view(out.diagnostics).valid[0] == 0.0
        cmd = out.command
        np.testing.assert_array_equal([cmd.elevator_rad, cmd.aileron_rad, cmd.rudder_rad], held)
    return state.replace(throttle_frac=turn.state.throttle_frac)


def _input(out, target, state):
    t = np.array([target.alpha_rad, target.beta_rad, target.phi_rad])
    return fs.controller_input(
        estimate_vector(out.estimate), state.throttle_frac, t, state.surfaces_rad
    )


@pytest.mark.parametrize("cause", HOLD_CAUSES)
def test_resuming_after_a_hold_reengages_bumplessly(turn, ap_config, cause):
    """GIVEN the TSMC engaged in a 50-degree turn (measured e2-dot, tau 2 ms)
    WHEN the command is held for 50 steps (0.2 s) and the next step is valid again
    THEN the controller restarts as at first engagement, at this step's input: the
    observers read the steady-flight estimates M1_hat = -(f1 + g1 x2) and
    M2_hat = -(f2 + g2 u) of the onboard model at the held deflections u, the measured
    e2-dot starts from rest ((1 - exp(-dt/tau)) e2/dt, not (e2 - e2_stale)/dt over the
    gap), and the command stays within 1 deg of the held deflections (resuming the
    stale state puts the rudder 12.8 deg off)."""
    held = _hold(turn, 50, cause)
    assert held.held_steps == 50
    new, out = flight_step(held, turn.frames[turn.k + 50], turn.target, turn.law)
    d = output_view(out.diagnostics)
    assert d.valid[0] == 1.0 and new.held_steps == 0
    inp = _input(out, turn.target, held)
    model = ap_config.onboard_model
    f1, g1, f2, g2, _, _ = model_terms_kernel(inp, model.packed, model.morelli_coefficients)
    x2 = input_view(inp).x2
    np.testing.assert_allclose(d.m1_hat, -(f1 + g1 @ x2), rtol=0, atol=1e-9)
    np.testing.assert_allclose(d.m2_hat, -(f2 + g2 @ held.surfaces_rad), rtol=0, atol=1e-9)
    gains = gains_view(turn.law.gains)
    dt, tau = turn.law.dt_s, gains.e2dot_tau
    assert tau == 0.002 and gains.e2dot_source == layout.E2DOT_MEASURED
    np.testing.assert_allclose(d.e2_dot, (1 - math.exp(-dt / tau)) * d.e2 / dt, rtol=1e-12, atol=0)
    assert np.abs(np.degrees(d.command - held.surfaces_rad)).max() < 1.0


@pytest.mark.parametrize("cause", HOLD_CAUSES)
def test_a_hold_of_one_step_flies_on_with_the_kept_state(turn, cause):
    """GIVEN the TSMC engaged in a 50-degree turn
    WHEN the command is held for one step only
    THEN the controller state is kept through the hold and the next step advances it (no
    re-engagement): the output is the TSMC kernel's on the state before the hold."""
    held = _hold(turn, 1, cause)
    assert held.held_steps == 1
    np.testing.assert_array_equal(held.controller, turn.state.controller)
    new, out = flight_step(held, turn.frames[turn.k + 1], turn.target, turn.law)
    law = turn.law
    expected_state, expected = attitude_controller.tsmc_step_kernel(
        turn.state.controller, _input(out, turn.target, held), law.dt_s, law.gains, law.model,
        law.morelli,
    )  # fmt: skip
    np.testing.assert_array_equal(out.diagnostics, expected)
    np.testing.assert_array_equal(new.controller, expected_state)
    assert new.held_steps == 0


def test_a_flight_without_holds_is_the_kernel_chain(engaged):
    """GIVEN the TSMC engaged at frame 1 WHEN 150 healthy, valid frames are flown THEN
    every step's output and controller state are the TSMC kernel's on the previous state
    (bit for bit: no re-engagement, no retuning), and the held-step count stays 0."""
    state, law = engaged.state, engaged.law
    for k in range(engaged.k, engaged.k + 150):
        prev = state
        state, out = flight_step(prev, engaged.frames[k], engaged.target, law)
        expected_state, expected = attitude_controller.tsmc_step_kernel(
            prev.controller, _input(out, engaged.target, prev), law.dt_s, law.gains, law.model,
            law.morelli,
        )  # fmt: skip
        np.testing.assert_array_equal(out.diagnostics, expected)
        np.testing.assert_array_equal(state.controller, expected_state)
        assert state.held_steps == 0 and state.controller_gains is law.gains


def test_a_failsafe_override_keeps_the_mission_and_it_resumes_after(turn):
    """GIVEN the engaged TSMC with an uploaded mission: target A in force and B due at a
    frame inside a failsafe
    WHEN wings level overrides the target for some frames and then ends
    THEN the override is flown while it lasts, the schedule is kept and advances
    underneath (B comes into force on time), and the first frame after the failsafe flies
    B: the mission is never discarded."""
    from autopilot.flight.step import fly_frame
    from autopilot.messages import AttitudeTarget

    a = AttitudeTarget(math.radians(4.0), 0.0, math.radians(20.0))
    b = AttitudeTarget(math.radians(6.0), 0.0, math.radians(-10.0))
    wings = AttitudeTarget(math.radians(2.6), 0.0, 0.0)
    frames = turn.frames[turn.k : turn.k + 30]
    b_due_us = frames[10].time_us
    schedule = TargetSchedule(a, ((b_due_us, b),))
    state, reported = turn.state, (None, None)
    flown = []
    for j, frame in enumerate(frames):
        override = wings if 5 <= j < 20 else None
        state, schedule, out = fly_frame(state, schedule, frame, turn.law, reported, override)
        flown.append(out.target)
        assert schedule.current == (a if j < 10 else b)
    assert flown[:5] == [a] * 5
    assert flown[5:20] == [wings] * 15
    assert flown[20:] == [b] * 10
    assert schedule.pending == ()
