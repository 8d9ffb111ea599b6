"""Baseline backstepping law: u = g2^-1 (x2c' - k2 e2 - f2 - M2_hat - g1^T e1)."""

from __future__ import annotations

import math

import numpy as np

from autopilot.control import baseline_backstepping
from autopilot.control.layout import output_view, pack_input, state_view
from autopilot.control.onboard_model import model_terms_kernel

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
    x1, x2 = cruise_input.x1, cruise_input.x2
    y_c = x1 - E1
    inp = pack_input(*cruise_input._replace(target=y_c))
    f1, g1, f2, g2, _, _ = model_terms_kernel(inp, model.packed, model.morelli_coefficients)
    x2c = x2 - np.linalg.solve(g1, gains.k1 * E1)
    c2 = gains.ndo.inner_gain_1_s
    state = baseline_backstepping.initial_state_kernel(
        inp, gains.packed, model.packed, model.morelli_coefficients
    )
    st = state_view(state)  # views: writing a field writes the state vector
    st.y_c[:], st.y_c_dot[:] = y_c, 0.0
    st.x2c[:], st.x2c_dot[:] = x2c, 0.0
    st.z2[:] = M2_HAT - c2 * (x2 + x2**3 / 3)
    _, out = baseline_backstepping.baseline_step_kernel(
        state, inp, 0.004, gains.packed, model.packed, model.morelli_coefficients
    )
    return output_view(out), (f1, g1, f2, g2), x2


def test_command_matches_the_backstepping_law_off_target(ap_config, cruise_input):
    """GIVEN a state with e1 = (0.8, -0.5, 1.5) deg, e2 = g1^-1 k1 e1 and
    M2_hat = (0.4, -0.3, 0.2) rad/s^2 WHEN one baseline step runs THEN the unsaturated law
    and the command equal g2^-1 (x2c' - k2 e2 - f2 - M2_hat - g1^T e1), evaluated in numpy
    with f2, g1, g2 of the onboard model, e2 = x2 - x2c."""
    d, (_, g1, f2, g2), x2 = _off_target_step(ap_config, cruise_input)
    assert d.valid[0] == 1.0
    np.testing.assert_allclose(d.e1, E1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.m2_hat, M2_HAT, rtol=0, atol=1e-12)
    e2 = x2 - d.x2c
    np.testing.assert_allclose(
        e2, np.linalg.solve(g1, ap_config.baseline.k1 * E1), rtol=1e-6, atol=1e-9
    )
    k2 = ap_config.baseline.k2
    g2_inv = np.linalg.inv(g2)
    expected = g2_inv @ (d.x2c_dot - k2 * e2 - f2 - M2_HAT - g1.T @ E1)
    # each error term moves the command far beyond the tolerance: a flipped k2 or a
    # dropped -g1^T e1 cannot pass
    for share in (k2 * e2, g1.T @ E1):
        assert np.abs(g2_inv @ share).max() > math.radians(0.01)
    np.testing.assert_allclose(d.u1, expected, rtol=0, atol=1e-9)
    limits = ap_config.baseline.limits.as_array()
    assert np.all(np.abs(expected) < limits)  # inside the limits: the command is the law
    np.testing.assert_allclose(d.command, expected, rtol=0, atol=1e-9)
