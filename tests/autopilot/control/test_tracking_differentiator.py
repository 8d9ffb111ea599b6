"""NTD eq. (2)-(3) with the stable sign: tracking bound derived from gamma and delta.

Derivation of the bound: once the NTD tracks, the switching function
sigma = e + y2|y2|/(2 gamma) (e = y1 - v0) stays inside the boundary layer, where
y2' = -(gamma/delta) sigma; following v0'' needs |sigma| = delta |v0''|/gamma <= delta
(possible only while |v0''| <= A w^2 < gamma). With y2 ~ v0' this gives
|e| <= delta + (A w)^2 / (2 gamma), and differentiating e gives
|y2 - v0'| <= delta w + A^2 w^3 / gamma.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import tracking_differentiator as ntd
from autopilot.control.types import NtdGains


@pytest.mark.parametrize(("gamma", "amp", "omega"), [(200.0, 0.5, 2 * math.pi),
                                                     (300.0, 0.2, 10.0), (100.0, 0.3, 5.0)])
def test_tracks_sinusoid_within_gamma_bound(gamma, amp, omega):
    """GIVEN v0 = A sin(w t) with A w^2 < gamma WHEN the NTD runs at 250 Hz for 10 s
    THEN after 2 s |y1 - v0| <= delta + (A w)^2/(2 gamma) and
    |y2 - v0'| <= delta w + A^2 w^3/gamma."""
    assert amp * omega**2 < gamma
    gains = NtdGains(gamma=gamma, delta=0.01, substeps=4)
    state = ntd.NtdState(np.zeros(3), np.full(3, amp * omega))
    dt = 0.004
    err, derr = 0.0, 0.0
    for k in range(1, 2501):
        t = k * dt
        state = ntd.step(state, np.full(3, amp * math.sin(omega * t)), dt, gains)
        if t > 2.0:
            err = max(err, np.abs(state.y1 - amp * math.sin(omega * t)).max())
            derr = max(derr, np.abs(state.y2 - amp * omega * math.cos(omega * t)).max())
    assert err <= 0.01 + (amp * omega) ** 2 / (2 * gamma)
    assert derr <= 0.01 * omega + amp**2 * omega**3 / gamma


def test_constant_input_converges_without_divergence():
    """GIVEN a step of the input WHEN run 2 s THEN y1 settles at v0 (the stable sign)."""
    gains = NtdGains(gamma=200.0, delta=0.01, substeps=4)
    state = ntd.NtdState(np.zeros(3), np.zeros(3))
    for _ in range(500):
        state = ntd.step(state, np.array([1.0, -0.5, 0.2]), 0.004, gains)
    np.testing.assert_allclose(state.y1, [1.0, -0.5, 0.2], atol=0.01)
    assert np.all(np.abs(state.y2) < 0.5)
