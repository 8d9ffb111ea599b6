"""Truth feedback: the true state passed on as the estimate, judged only for finiteness."""

import dataclasses
import math

import numpy as np
import pytest

from autopilot.estimation import truth
from autopilot.estimation.layout import N_INNOV, N_SOURCES
from autopilot.messages import StateEstimate


def _state(**changes) -> StateEstimate:
    values = {
        "time_us": 4000,
        "alpha_rad": 0.05,
        "beta_rad": -0.01,
        "phi_rad": 0.2,
        "theta_rad": 0.06,
        "psi_rad": 1.0,
        "omega_b_rad_s": np.array([0.01, -0.02, 0.03]),
        "airspeed_m_s": 200.0,
        "altitude_m": 4000.0,
        "qbar_pa": 16_000.0,
        "variance": np.zeros(11),
    }
    return StateEstimate(**{**values, **changes})


def test_a_finite_true_state_is_passed_on_unchanged():
    # GIVEN a finite true state
    frame = _state()
    # WHEN truth feedback steps
    state, estimate, diag = truth.step(frame, truth.TruthFeedback())
    # THEN the estimate is that very record, healthy, and it is what truth remembers
    assert estimate is frame and estimate.healthy
    assert state is frame
    # AND no aiding source was fused (every innovation NaN, status absent)
    assert diag.innovations.shape == (N_INNOV,) and np.isnan(diag.innovations).all()
    assert (diag.status == 0).all() and diag.status.shape == (N_SOURCES,)


@pytest.mark.parametrize(
    "change",
    [
        {"alpha_rad": math.nan},
        {"beta_rad": math.inf},
        {"phi_rad": math.nan},
        {"theta_rad": -math.inf},
        {"psi_rad": math.nan},
        {"airspeed_m_s": math.nan},
        {"qbar_pa": math.inf},
        {"omega_b_rad_s": np.array([0.0, math.nan, 0.0])},
    ],
)
def test_any_non_finite_value_the_controller_reads_makes_the_estimate_unhealthy(change):
    # GIVEN a true state with one value the controller reads not finite
    frame = _state(**change)
    # WHEN truth feedback steps
    _, estimate, _ = truth.step(frame, truth.TruthFeedback())
    # THEN the estimate is unhealthy and otherwise the same record
    assert not estimate.healthy
    assert dataclasses.replace(estimate, healthy=True) == dataclasses.replace(frame)


def test_altitude_is_not_read_by_the_controller_so_does_not_judge_health():
    # GIVEN a non-finite altitude (the controller input has no altitude)
    _, estimate, _ = truth.step(_state(altitude_m=math.nan), truth.TruthFeedback())
    # THEN the estimate stays healthy
    assert estimate.healthy
