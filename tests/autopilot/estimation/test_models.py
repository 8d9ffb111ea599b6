"""EKF models: measurement Jacobians and the transition against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ekf_truth import Manoeuvre, flight, random_nominal
from scipy.spatial.transform import Rotation

from autopilot.estimation.air_data import isa_pressure_temperature
from autopilot.estimation.layout import (
    ERR_BA,
    ERR_BG,
    ERR_BH,
    ERR_BM,
    ERR_P,
    ERR_TH,
    ERR_V,
    ERR_WIND,
    N_ERROR,
    N_NOMINAL,
    NOM_BA,
    NOM_BG,
    NOM_BH,
    NOM_BM,
    NOM_P,
    NOM_Q,
    NOM_V,
    NOM_WIND,
)
from autopilot.estimation.models import (
    air_angle_rates,
    baro_model,
    error_transition,
    gps_model,
    inject_error,
    mag_model,
    pitot_model,
    propagate_nominal,
    vane_model,
)
from autopilot.estimation.output import compute_estimate
from autopilot.estimation.quaternion import quat_to_euler

EPS = 1e-6
FIELD = np.array([0.21, 0.0, 0.43])


def boxplus(x: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """The error-state composition written independently: q (x) Exp(dtheta), rest additive."""
    out = x.copy()
    rot = Rotation.from_quat(x[NOM_Q], scalar_first=True) * Rotation.from_rotvec(dx[ERR_TH])
    out[NOM_Q] = rot.as_quat(scalar_first=True)
    for nom, err in (
        (NOM_V, ERR_V),
        (NOM_P, ERR_P),
        (NOM_BG, ERR_BG),
        (NOM_BA, ERR_BA),
        (NOM_WIND, ERR_WIND),
        (NOM_BM, ERR_BM),
    ):
        out[nom] += dx[err]
    out[NOM_BH] += dx[ERR_BH]
    return out


def boxminus(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Error state taking b to a."""
    dx = np.zeros(N_ERROR)
    ra = Rotation.from_quat(a[NOM_Q], scalar_first=True)
    rb = Rotation.from_quat(b[NOM_Q], scalar_first=True)
    dx[ERR_TH] = (rb.inv() * ra).as_rotvec()
    for nom, err in (
        (NOM_V, ERR_V),
        (NOM_P, ERR_P),
        (NOM_BG, ERR_BG),
        (NOM_BA, ERR_BA),
        (NOM_WIND, ERR_WIND),
        (NOM_BM, ERR_BM),
    ):
        dx[err] = a[nom] - b[nom]
    dx[ERR_BH] = a[NOM_BH] - b[NOM_BH]
    return dx


def numeric_jacobian(h, x: np.ndarray) -> np.ndarray:
    cols = []
    for i in range(N_ERROR):
        d = np.zeros(N_ERROR)
        d[i] = EPS
        cols.append((h(boxplus(x, d)) - h(boxplus(x, -d))) / (2 * EPS))
    return np.stack(cols, axis=1)


MODELS = {
    "gps": lambda x: gps_model(x, np.array([1.0, -2.0, 0.5]), np.array([0.1, 0.2, -0.3])),
    "baro": baro_model,
    "mag": lambda x: mag_model(x, FIELD),
    "pitot": lambda x: pitot_model(x, *isa_pressure_temperature(4000.0)),
    "vanes": vane_model,
}


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("seed", range(5))
def test_measurement_jacobian_matches_finite_differences(name, seed):
    """GIVEN a random flight-like state WHEN a model's H is compared with central
    differences of its h over the error state THEN they agree to 1e-6 relative."""
    model = MODELS[name]
    x = random_nominal(np.random.default_rng(seed))
    _, H = model(x)
    numeric = numeric_jacobian(lambda xx: model(xx)[0], x)
    scale = np.abs(numeric).max()
    np.testing.assert_allclose(H, numeric, rtol=0, atol=1e-6 * scale)


def test_measurement_values_match_their_definitions():
    """GIVEN a state WHEN the vane, mag and baro models are evaluated THEN they equal
    alpha = atan2(w, u), beta = asin(v/|v_r|), R^T m + b_m and -down + b_h."""
    x = random_nominal(np.random.default_rng(42))
    rot = Rotation.from_quat(x[NOM_Q], scalar_first=True)
    u, v, w = rot.inv().apply(x[NOM_V] - x[NOM_WIND])
    vanes, _ = vane_model(x)
    assert vanes[0] == pytest.approx(math.atan2(w, u), abs=1e-14)
    assert vanes[1] == pytest.approx(math.asin(v / math.sqrt(u * u + v * v + w * w)), abs=1e-14)
    np.testing.assert_allclose(
        mag_model(x, FIELD)[0], rot.inv().apply(FIELD) + x[NOM_BM], atol=1e-15
    )
    assert baro_model(x)[0][0] == pytest.approx(-x[NOM_P][2] + x[NOM_BH], abs=1e-9)


def test_inject_error_is_the_error_state_composition():
    """GIVEN a state and an error WHEN injected THEN the result is q (x) Exp(dtheta) etc."""
    rng = np.random.default_rng(7)
    x = random_nominal(rng)
    dx = rng.normal(0.0, 0.01, N_ERROR)
    np.testing.assert_allclose(inject_error(x, dx), boxplus(x, dx), atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_error_transition_matches_finite_differences(seed):
    """GIVEN a state and IMU sample WHEN a perturbed and the nominal state are propagated
    one 4 ms step THEN their difference is F times the perturbation: F keeps the terms of
    first order in dt, so the difference is within a few dt^2 |f| (first-order terms are
    dt |f|, ~100x larger)."""
    rng = np.random.default_rng(seed)
    x = random_nominal(rng)
    omega_m = rng.normal(0, 1.0, 3)
    force_m = rng.normal(0, 5.0, 3) + np.array([0, 0, -9.8])
    dt = 0.004

    def propagated(state):
        out, *_ = propagate_nominal(
            state, omega_m - state[NOM_BG], force_m - state[NOM_BA], dt, 9.80665
        )
        return out

    base = propagated(x)
    numeric = np.zeros((N_ERROR, N_ERROR))
    for i in range(N_ERROR):
        d = np.zeros(N_ERROR)
        d[i] = EPS
        numeric[:, i] = (
            boxminus(propagated(boxplus(x, d)), base) - boxminus(propagated(boxplus(x, -d)), base)
        ) / (2 * EPS)
    _, r_mid, _, _ = propagate_nominal(x, omega_m - x[NOM_BG], force_m - x[NOM_BA], dt, 9.80665)
    F = error_transition(r_mid, omega_m - x[NOM_BG], force_m - x[NOM_BA], dt)
    second_order = 2.0 * dt**2 * max(1.0, float(np.linalg.norm(force_m)))
    np.testing.assert_allclose(F, numeric, rtol=0, atol=second_order)


def test_quaternion_stays_unit_norm_over_a_long_propagation():
    """GIVEN 100 000 strapdown steps at up to 2 rad/s WHEN propagated THEN |q| = 1 to 1e-14."""
    rng = np.random.default_rng(3)
    x = random_nominal(rng)
    worst = 0.0
    for k in range(100_000):
        omega = 2.0 * np.array([math.sin(1e-3 * k), math.cos(7e-4 * k), math.sin(3e-4 * k)])
        x, *_ = propagate_nominal(x, omega, np.array([0.0, 0.0, -9.8]), 0.004, 9.80665)
        worst = max(worst, abs(float(np.linalg.norm(x[NOM_Q])) - 1.0))
    assert worst < 1e-14


def test_output_variances_are_the_linearised_covariance():
    """GIVEN a state and covariance WHEN the estimate's variances are computed THEN each is
    J P J^T with J the finite-difference Jacobian of that output."""
    rng = np.random.default_rng(11)
    x = random_nominal(rng)
    a = rng.normal(size=(N_ERROR, N_ERROR)) * 1e-3
    P = a @ a.T
    gyro, air = rng.normal(0, 0.3, 3), np.array([61640.0, 262.0])

    def outputs(state):
        est, _ = compute_estimate(state, P, gyro, air, 0.0)
        eul = quat_to_euler(state[NOM_Q])
        est[2:5] = eul  # keep the Euler angles continuous for the difference
        return est

    J = numeric_jacobian(outputs, x)
    _, var = compute_estimate(x, P, gyro, air, 0.0)
    np.testing.assert_allclose(var, np.einsum("ij,jk,ik->i", J, P, J), rtol=1e-6)


def test_air_angle_rates_match_the_trajectory():
    """GIVEN the manoeuvring truth WHEN alpha' and beta' are computed from the state and the
    true IMU (as the vane-lag compensation does) THEN they equal the time derivatives of
    the true alpha and beta (central differences over 8 ms) to 1e-4 rad/s."""
    truth = flight(10.0)
    t = truth.t_s
    for k in range(100, 2400, 97):
        x = np.zeros(N_NOMINAL)
        x[NOM_Q] = truth.quaternion(k)
        x[NOM_V] = truth.velocity_ned_m_s[k]
        x[NOM_WIND] = Manoeuvre().wind_ned_m_s
        rates = air_angle_rates(x, truth.omega_b_rad_s[k], truth.force_b_m_s2[k], 9.80665)
        dt = t[k + 1] - t[k - 1]
        assert rates[0] == pytest.approx(
            (truth.alpha_rad[k + 1] - truth.alpha_rad[k - 1]) / dt, abs=1e-4
        )
        assert rates[1] == pytest.approx(
            (truth.beta_rad[k + 1] - truth.beta_rad[k - 1]) / dt, abs=1e-4
        )
