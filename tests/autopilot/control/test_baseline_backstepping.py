"""Baseline backstepping law: u = g2^-1 (x2c' - k2 e2 - f2 - M2_hat - g1^T e1)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from autopilot.control import baseline_backstepping
from autopilot.control.onboard_model import evaluate_onboard_model

#: Outer tracking error the state is built with, on [alpha, beta, phi], rad.
E1 = np.radians([0.8, -0.5, 1.5])
#: Inner disturbance estimate the observer state is built to give, rad/s^2.
M2_HAT = np.array([0.4, -0.3, 0.2])


def _off_target_step(ap_config, cruise_input):
    """Step the baseline once from a state with e1 = E1 and M2_hat = M2_HAT.

    The command filter rests at the target x1 - E1 (so it stays there and e1 = E1); the
    outer observer holds the engagement estimate M1_hat = -(f1 + g1 x2), so eq. (8) gives
    x2c_bar = x2 - g1^-1 k1 E1, where the NTD rests (x2c' ~ 0, e2 = g1^-1 k1 E1 != 0);
    the inner observer holds z2 = M2_HAT - p2(x2), p2 = c2 (x2 + x2^3/3) (eq. (10)).
    """
    gains, model = ap_config.baseline, ap_config.onboard_model
    x1 = np.array([cruise_input.alpha_rad, cruise_input.beta_rad, cruise_input.phi_rad])
    x2 = np.array([cruise_input.p_rad_s, cruise_input.q_rad_s, cruise_input.r_rad_s])
    y_c = x1 - E1
    inp = replace(
        cruise_input, alpha_target_rad=y_c[0], beta_target_rad=y_c[1], phi_target_rad=y_c[2]
    )
    terms = evaluate_onboard_model(inp, model)
    x2c = x2 - np.linalg.solve(terms.g1, gains.k1 * E1)
    c2 = gains.ndo.inner_gain_1_s
    state = replace(
        baseline_backstepping.initial_state(inp, gains, model),
        y_c_rad=y_c,
        y_c_dot_rad_s=np.zeros(3),
        x2c_rad_s=x2c,
        x2c_dot_rad_s2=np.zeros(3),
        z2_rad_s2=M2_HAT - c2 * (x2 + x2**3 / 3),
    )
    _, out = baseline_backstepping.step(state, inp, 0.004, gains, model)
    return out, terms, x2


def test_command_matches_the_backstepping_law_off_target(ap_config, cruise_input):
    """GIVEN a state with e1 = (0.8, -0.5, 1.5) deg, e2 = g1^-1 k1 e1 and
    M2_hat = (0.4, -0.3, 0.2) rad/s^2 WHEN one baseline step runs THEN the unsaturated law
    and the command equal g2^-1 (x2c' - k2 e2 - f2 - M2_hat - g1^T e1), evaluated in numpy
    with f2, g1, g2 of the onboard model, e2 = x2 - x2c."""
    out, terms, x2 = _off_target_step(ap_config, cruise_input)
    d = out.diagnostics
    assert d.valid
    np.testing.assert_allclose(d.e1_rad, E1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.m2_hat_rad_s2, M2_HAT, rtol=0, atol=1e-12)
    e2 = x2 - d.x2c_rad_s
    np.testing.assert_allclose(
        e2, np.linalg.solve(terms.g1, ap_config.baseline.k1 * E1), rtol=1e-6, atol=1e-9
    )
    k2 = ap_config.baseline.k2
    g2_inv = np.linalg.inv(terms.g2_rad_s2_per_rad)
    expected = g2_inv @ (d.x2c_dot_rad_s2 - k2 * e2 - terms.f2_rad_s2 - M2_HAT - terms.g1.T @ E1)
    # each error term moves the command far beyond the tolerance: a flipped k2 or a
    # dropped -g1^T e1 cannot pass
    for share in (k2 * e2, terms.g1.T @ E1):
        assert np.abs(g2_inv @ share).max() > math.radians(0.01)
    np.testing.assert_allclose(d.u1_rad, expected, rtol=0, atol=1e-9)
    limits = ap_config.baseline.limits.as_array()
    assert np.all(np.abs(expected) < limits)  # inside the limits: the command is the law
    cmd = [out.elevator_cmd_rad, out.aileron_cmd_rad, out.rudder_cmd_rad]
    np.testing.assert_allclose(cmd, expected, rtol=0, atol=1e-9)
