"""Covariance kernels against filterpy, the reference implementation, on random inputs."""

from __future__ import annotations

import numpy as np
import pytest
from ekf_truth import random_nominal
from filterpy.kalman import predict as filterpy_predict
from filterpy.kalman import update as filterpy_update

from autopilot.estimation.kalman import predict, update
from autopilot.estimation.layout import N_ERROR
from autopilot.estimation.models import error_transition, vane_model

RTOL = 1e-10


def spd(rng: np.random.Generator, n: int, scale: float = 1.0) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return scale * (a @ a.T + n * np.eye(n))


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@pytest.mark.parametrize("seed", range(20))
def test_predict_equals_filterpy(seed):
    """GIVEN random x, P, F, Q (22 states) WHEN predicted THEN x and P equal
    filterpy.kalman.predict's to 1e-10 relative."""
    rng = np.random.default_rng(seed)
    x, P = rng.normal(size=N_ERROR), spd(rng, N_ERROR)
    F, Q = np.eye(N_ERROR) + 0.1 * rng.normal(size=(N_ERROR, N_ERROR)), spd(rng, N_ERROR, 1e-3)
    ours = predict(x, P, F, Q)
    ref = filterpy_predict(x, P, F, Q)
    assert rel_err(ours[0], ref[0]) < RTOL
    assert rel_err(ours[1], ref[1]) < RTOL


@pytest.mark.parametrize("dim_z", [1, 2, 3, 6])
@pytest.mark.parametrize("seed", range(10))
def test_update_equals_filterpy(dim_z, seed):
    """GIVEN random x, P, z, dense H and a diagonal R WHEN updated (sequentially, no gate)
    THEN x and P equal filterpy.kalman.update's (batch, Joseph form) to 1e-10 relative, and
    the NIS is y^T S^-1 y."""
    rng = np.random.default_rng(100 * dim_z + seed)
    x, P = rng.normal(size=N_ERROR), spd(rng, N_ERROR)
    H, r = rng.normal(size=(dim_z, N_ERROR)), rng.uniform(0.05, 2.0, dim_z)
    z = H @ x + rng.normal(size=dim_z)
    x_new, P_new, nis, accepted = update(x, P, z, r, H, np.inf)
    ref_x, ref_P, y, _, S, _ = filterpy_update(x, P, z, np.diag(r), H, return_all=True)
    assert accepted
    assert rel_err(x_new, ref_x) < RTOL
    assert rel_err(P_new, ref_P) < RTOL
    assert nis == pytest.approx(float(y @ np.linalg.solve(S, y)), rel=RTOL)


@pytest.mark.parametrize("seed", range(10))
def test_error_state_update_equals_filterpy_on_a_sparse_model_jacobian(seed):
    """GIVEN the vane model's sparse H and a random covariance WHEN an innovation inside
    the gate is fused into the zero error state THEN dx and P equal filterpy's update of
    x = 0 with z = y."""
    rng = np.random.default_rng(seed)
    _, H = vane_model(random_nominal(rng))
    P = spd(rng, N_ERROR, 1e-4)
    r = np.array([3e-6, 3e-6])
    y = rng.normal(0.0, 1e-3, 2)
    dx, P_new, _, accepted = update(np.zeros(N_ERROR), P, y, r, H, 1e9)
    ref_x, ref_P = filterpy_update(np.zeros(N_ERROR), P, y, np.diag(r), H)
    assert accepted
    assert rel_err(dx, ref_x) < RTOL
    assert rel_err(P_new, ref_P) < RTOL


def test_update_rejects_above_the_gate():
    """GIVEN an innovation whose NIS exceeds the gate WHEN updated THEN it is not: the
    prior comes back unchanged, accepted False, and the NIS is reported."""
    rng = np.random.default_rng(5)
    P = spd(rng, N_ERROR, 1e-4)
    _, H = vane_model(random_nominal(rng))
    x = np.zeros(N_ERROR)
    x_new, P_new, nis, accepted = update(x, P, np.array([0.3, 0.0]), np.full(2, 3e-6), H, 13.8)
    assert not accepted and nis > 13.8
    np.testing.assert_array_equal(x_new, x)
    np.testing.assert_array_equal(P_new, P)


@pytest.mark.parametrize("seed", range(5))
def test_predict_with_the_error_transition_equals_filterpy(seed):
    """GIVEN the sparse error-state F of a random flight state and a diagonal Q WHEN
    predicted THEN P equals filterpy.kalman.predict's to 1e-10 relative."""
    rng = np.random.default_rng(seed)
    F = error_transition(
        np.linalg.qr(rng.normal(size=(3, 3)))[0], rng.normal(0, 1, 3), rng.normal(0, 10, 3), 0.004
    )
    P, Q = spd(rng, N_ERROR), np.diag(rng.uniform(1e-9, 1e-6, N_ERROR))
    x = rng.normal(size=N_ERROR)
    ours = predict(x, P, F, Q)
    ref = filterpy_predict(x, P, F, Q)
    assert rel_err(ours[0], ref[0]) < RTOL
    assert rel_err(ours[1], ref[1]) < RTOL
