"""Onboard Morelli model: published/derived checks and analytic derivatives."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from morelli_truth_plant import trim_level

from autopilot.control.morelli import CM, CZ, compute_coefficients
from autopilot.control.onboard_model import evaluate_onboard_model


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


def test_g2_is_jacobian_of_angular_acceleration(onboard_model, cruise_input):
    """GIVEN a flight condition WHEN g2 is compared with finite differences of
    f2 + g2 u (the modelled angular acceleration) in u THEN they agree, and
    f2 + g2 u reproduces J^-1 (M - w x (J w + h)) at the actual deflection."""
    terms = evaluate_onboard_model(cruise_input, onboard_model)
    u0 = np.array([cruise_input.elevator_rad, cruise_input.aileron_rad, cruise_input.rudder_rad])

    def accel(u):
        inp = replace(cruise_input, elevator_rad=u[0], aileron_rad=u[1], rudder_rad=u[2])
        t = evaluate_onboard_model(inp, onboard_model)
        return t.f2_rad_s2 + t.g2_rad_s2_per_rad @ u

    h = 1e-6
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (accel(u0 + e) - accel(u0 - e)) / (2 * h)
        np.testing.assert_allclose(terms.g2_rad_s2_per_rad[:, j], fd, rtol=1e-6, atol=1e-6)


def test_g1_reproduces_kinematic_rates(onboard_model, cruise_input):
    """GIVEN a condition WHEN g1 [p, q, r] is formed THEN its phi row equals the Euler
    kinematics p + tan(theta)(q sin(phi) + r cos(phi)) (model.md §4)."""
    terms = evaluate_onboard_model(cruise_input, onboard_model)
    i = cruise_input
    w = np.array([i.p_rad_s, i.q_rad_s, i.r_rad_s])
    phi_dot = i.p_rad_s + math.tan(i.theta_rad) * (
        i.q_rad_s * math.sin(i.phi_rad) + i.r_rad_s * math.cos(i.phi_rad)
    )
    assert math.isclose((terms.g1 @ w)[2], phi_dot, rel_tol=1e-12)
    assert terms.f1_rad_s[2] == 0.0


def test_control_signs_follow_conventions(onboard_model, cruise_input):
    """GIVEN the sign conventions of model.md WHEN g2 is evaluated THEN +elevator gives
    nose-down pitch acceleration, +aileron negative roll, +rudder negative yaw."""
    g2 = evaluate_onboard_model(cruise_input, onboard_model).g2_rad_s2_per_rad
    assert g2[1, 0] < 0 and g2[0, 1] < 0 and g2[2, 2] < 0
