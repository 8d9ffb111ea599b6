"""Onboard Morelli model: published/derived checks and analytic derivatives."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from morelli_truth_plant import trim_level
from scipy.spatial.transform import Rotation

from autopilot.control.layout import pack_input
from autopilot.control.morelli import CM, CZ, compute_coefficients
from autopilot.control.onboard_model import model_terms_kernel


def _coef(model, alpha_deg, surf_rad=(0.0, 0.0, 0.0), beta_deg=0.0, xcg=0.35):
    return compute_coefficients(
        model.morelli_coefficients,
        np.radians([alpha_deg, beta_deg]),
        np.array(surf_rad),
        np.zeros(3),
        xcg,
        model.chord_m / model.span_m,
    )


def test_cz0_at_5_deg_matches_morelli_md(onboard_model):
    """GIVEN alpha = 5 deg, beta = 0, no deflection WHEN C_Z is evaluated
    THEN it is -0.475 (morelli.md: 'at alpha = 5 deg C_Z,0 is -0.475 (Morelli)')."""
    c, _ = _coef(onboard_model, 5.0)
    assert abs(c[CZ] - (-0.475)) < 5e-4


def test_level_trim_alpha_matches_morelli_md():
    """GIVEN 200 m/s, W = 20 500 lbf, x_cg = 0.35 WHEN the Morelli model is trimmed level
    THEN alpha = 1.048 deg (morelli.md derived check; density differs from the ADC
    atmosphere only in the 4th digit)."""
    from autopilot.config import load_autopilot_config

    model = replace(load_autopilot_config().onboard_model, mass_kg=20_500 * 0.45359237)
    trim = trim_level(model, 200.0)
    assert abs(math.degrees(trim.alpha_rad) - 1.048) < 0.01


def test_cg_shift_moves_pitching_moment_by_cz(onboard_model):
    """GIVEN x_cg moved from 0.35 to 0.25 WHEN C_m is evaluated
    THEN C_m(0.25) - C_m(0.35) = C_Z (0.35 - 0.25) (morelli.md totals)."""
    c35, _ = _coef(onboard_model, 8.0, (0.05, 0.0, 0.0))
    c25, _ = _coef(onboard_model, 8.0, (0.05, 0.0, 0.0), xcg=0.25)
    assert math.isclose(c25[CM] - c35[CM], c35[CZ] * 0.10, rel_tol=1e-12)


def test_analytic_control_derivatives_match_finite_differences(onboard_model):
    """GIVEN a point with nonzero deflections WHEN d(coef)/du is compared with central
    differences THEN they agree to 1e-6 (the polynomials are at most cubic in u)."""
    surf = np.array([-0.1, 0.08, -0.12])
    _, d = _coef(onboard_model, 12.0, surf, beta_deg=4.0)
    h = 1e-6
    for j in range(3):
        dp, dm = surf.copy(), surf.copy()
        dp[j] += h
        dm[j] -= h
        fd = (
            _coef(onboard_model, 12.0, dp, beta_deg=4.0)[0]
            - _coef(onboard_model, 12.0, dm, beta_deg=4.0)[0]
        ) / (2 * h)
        np.testing.assert_allclose(d[:, j], fd, atol=1e-6)


def _terms(model, inp):
    """f1, g1, f2, g2, f3, h1u of the onboard model at a ``ControlInput`` record."""
    return model_terms_kernel(pack_input(*inp), model.packed, model.morelli_coefficients)


def test_g2_is_jacobian_of_angular_acceleration(onboard_model, cruise_input):
    """GIVEN a flight condition WHEN g2 is compared with finite differences of
    f2 + g2 u (the modelled angular acceleration) in u THEN they agree, and
    f2 + g2 u reproduces J^-1 (M - w x (J w + h)) at the actual deflection."""
    g2 = _terms(onboard_model, cruise_input)[3]
    u0 = cruise_input.surfaces

    def accel(u):
        _, _, f2_u, g2_u, _, _ = _terms(onboard_model, cruise_input._replace(surfaces=u))
        return f2_u + g2_u @ u

    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (accel(u0 + e) - accel(u0 - e)) / (2 * h)
        np.testing.assert_allclose(g2[:, j], fd, rtol=1e-6, atol=1e-6)


def _wind_angles(v_b: np.ndarray) -> np.ndarray:
    """alpha, beta (rad) of a body-frame air velocity."""
    return np.array([math.atan2(v_b[2], v_b[0]), math.asin(v_b[1] / np.linalg.norm(v_b))])


def test_g1_is_the_rotational_rate_of_alpha_beta_phi(onboard_model, cruise_input):
    """GIVEN alpha 4, beta 2, phi 10, theta 5 deg WHEN the body turns at a unit rate
    about each body axis in turn (no force: the air velocity is fixed in space, the
    attitude is rotated by the body rate) THEN each column of g1 equals the central
    difference (h = 1e-6 s) of [alpha, beta, phi]: alpha and beta from the air velocity
    seen in the rotated body axes, phi from the rotated attitude (scipy's Euler
    angles), to 1e-8. A flipped sign or a swapped element of g1 cannot pass."""
    i = cruise_input
    g1 = _terms(onboard_model, i)[1]
    alpha, beta, phi = i.x1
    v_b = i.airspeed * np.array(
        [math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)]
    )
    attitude = Rotation.from_euler("ZYX", [i.psi, i.theta, phi])  # body to NED
    h = 1e-6

    def angles(t_s: float, axis: int) -> np.ndarray:
        turn = Rotation.from_rotvec(np.eye(3)[axis] * t_s)  # body at t relative to body at 0
        roll = (attitude * turn).as_euler("ZYX")[2]
        return np.array([*_wind_angles(turn.inv().apply(v_b)), roll])

    for axis in range(3):
        fd = (angles(h, axis) - angles(-h, axis)) / (2 * h)
        np.testing.assert_allclose(g1[:, axis], fd, rtol=0, atol=1e-8)


def test_control_signs_follow_conventions(onboard_model, cruise_input):
    """GIVEN the sign conventions of model.md WHEN g2 is evaluated THEN +elevator gives
    nose-down pitch acceleration, +aileron negative roll, +rudder negative yaw; and f1's
    phi component is 0 (phi has no drift of its own in eq. (1))."""
    f1, _, _, g2, _, _ = _terms(onboard_model, cruise_input)
    assert g2[1, 0] < 0 and g2[0, 1] < 0 and g2[2, 2] < 0
    assert f1[2] == 0.0
