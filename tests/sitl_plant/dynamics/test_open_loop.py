"""Open-loop behaviour from a trim: holding, elevator sign, gyroscopic coupling, guards."""

import dataclasses
import math

import numpy as np
import pytest

from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.params import inertia_matrix_kg_m2
from sitl_plant.messages import ActuatorCommand, InvalidCommandError, PlantState
from sitl_plant.simulation.model import compute_outputs, derivative, step
from sitl_plant.trim.solver import TrimRequest, trim


@pytest.fixture(scope="module")
def trimmed(standard_model):
    return trim(TrimRequest(200.0, 4000.0), standard_model)


def fly(state, command, model, seconds):
    return step(state, command, model, int(round(seconds * 1e6 / model.step_us)))


def test_trim_holds_for_ten_seconds_open_loop(trimmed, standard_model):
    """GIVEN the 200 m/s, 4000 m trim WHEN flown 10 s with the trim command THEN the drift is
    below 1e-3 m/s in speed, 1e-2 m in altitude and 1e-4 deg in every angle."""
    start = compute_outputs(trimmed.state(), trimmed.command, standard_model)
    end_state = fly(trimmed.state(), trimmed.command, standard_model, 10.0)
    end = compute_outputs(end_state, trimmed.command, standard_model)
    assert end_state.time_us == 10_000_000
    assert abs(end.airspeed_m_s - start.airspeed_m_s) < 1e-3
    assert abs(end.altitude_m - start.altitude_m) < 1e-2
    for name in ("alpha_rad", "beta_rad", "phi_rad", "theta_rad", "psi_rad"):
        assert abs(math.degrees(getattr(end, name) - getattr(start, name))) < 1e-4, name
    assert np.linalg.norm(end_state.omega_b_rad_s) < 1e-5
    assert not end_state.envelope_exceeded
    # Straight and level at 200 m/s for 10 s covers 2000 m north.
    assert end_state.position_ned_m[0] == pytest.approx(2000.0, abs=0.01)


@pytest.mark.parametrize(("step_deg", "sign"), [(+1.0, -1.0), (-1.0, +1.0)])
def test_elevator_step_gives_the_expected_pitch_rate_sign(trimmed, standard_model, step_deg, sign):
    """GIVEN trim WHEN the elevator steps trailing-edge down (+) THEN the nose pitches down."""
    c = trimmed.command
    cmd = ActuatorCommand(
        c.elevator_rad + math.radians(step_deg), c.aileron_rad, c.rudder_rad, c.throttle_frac
    )
    state = fly(trimmed.state(), cmd, standard_model, 0.5)
    q = state.omega_b_rad_s[1]
    assert sign * q > math.radians(0.5)


def test_surfaces_follow_a_first_order_lag_then_the_rate_limit(trimmed, standard_model):
    """GIVEN a 0.5 deg elevator step (inside the rate limit) WHEN 50 ms pass THEN the
    surface has covered 1 - exp(-20.2 * 0.05) of it; a 20 deg step moves at 60 deg/s."""
    c = trimmed.command
    small = dataclasses.replace(c, elevator_rad=c.elevator_rad + math.radians(0.5))
    state = fly(trimmed.state(), small, standard_model, 0.05)
    moved = math.degrees(state.surfaces_rad[0] - c.elevator_rad)
    assert moved == pytest.approx(0.5 * (1 - math.exp(-20.2 * 0.05)), rel=1e-6)
    big = dataclasses.replace(c, elevator_rad=c.elevator_rad + math.radians(20.0))
    state = fly(trimmed.state(), big, standard_model, 0.1)
    assert math.degrees(state.surfaces_rad[0] - c.elevator_rad) == pytest.approx(6.0, rel=1e-6)


def test_gyroscopic_term_couples_pitch_and_yaw_with_the_right_sign(trimmed, make_plant_model):
    """GIVEN body rates WHEN the engine's angular momentum h is switched on THEN the change in
    angular acceleration is J^-1 (-omega x h): +q gives +r-dot, +r gives -q-dot."""
    with_h = make_plant_model()
    without_h = make_plant_model(engine_momentum_kg_m2_s=0.0)
    x = trimmed.state().x.copy()
    omega = np.array([0.0, 0.2, 0.1])
    x[sl.P : sl.R + 1] = omega
    state = PlantState(0, x)
    delta = (
        derivative(state, trimmed.command, with_h) - derivative(state, trimmed.command, without_h)
    )[sl.P : sl.R + 1]
    h_vec = np.array([with_h.params.engine_momentum_kg_m2_s, 0.0, 0.0])
    inertia = inertia_matrix_kg_m2(12874.8472, 75673.6230, 85552.1125, 1331.41323)
    expected = np.linalg.solve(inertia, -np.cross(omega, h_vec))
    np.testing.assert_allclose(delta, expected, rtol=1e-6)
    only_q = np.linalg.solve(inertia, -np.cross([0.0, 1.0, 0.0], h_vec))
    only_r = np.linalg.solve(inertia, -np.cross([0.0, 0.0, 1.0], h_vec))
    assert only_q[2] > 0 and only_r[1] < 0


@pytest.mark.parametrize("field", ["elevator_rad", "aileron_rad", "rudder_rad", "throttle_frac"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_rejected_by_name_and_never_enters_the_state(
    trimmed, standard_model, field, bad
):
    state = trimmed.state()
    before = state.x.copy()
    cmd = dataclasses.replace(trimmed.command, **{field: bad})
    with pytest.raises(InvalidCommandError, match=field):
        step(state, cmd, standard_model)
    np.testing.assert_array_equal(state.x, before)


def test_leaving_the_tables_range_raises_the_envelope_flag(trimmed, standard_model):
    """GIVEN a full nose-up elevator WHEN flown until alpha passes 45 deg THEN the latched
    flag is set and the outputs say the state is out of the envelope."""
    c = trimmed.command
    state = trimmed.state()
    x = state.x.copy()
    vt = 200.0
    alpha = math.radians(50.0)
    x[sl.U], x[sl.W] = vt * math.cos(alpha), vt * math.sin(alpha)
    assert not state.envelope_exceeded
    after = step(PlantState(0, x), c, standard_model)
    assert after.envelope_exceeded
    assert not compute_outputs(after, c, standard_model).in_envelope
    # The flag is latched: flying back inside keeps it.
    back = step(dataclasses.replace(after, x=state.x.copy()), c, standard_model)
    assert back.envelope_exceeded
    assert compute_outputs(back, c, standard_model).in_envelope
