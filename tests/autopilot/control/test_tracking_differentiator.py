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


@pytest.mark.parametrize(
    ("gamma", "amp", "omega"), [(200.0, 0.5, 2 * math.pi), (300.0, 0.2, 10.0), (100.0, 0.3, 5.0)]
)
def test_tracks_sinusoid_within_gamma_bound(gamma, amp, omega):
    """GIVEN v0 = A sin(w t) with A w^2 < gamma WHEN the NTD runs at 250 Hz for 10 s
    THEN after 2 s |y1 - v0| <= delta + (A w)^2/(2 gamma) and
    |y2 - v0'| <= delta w + A^2 w^3/gamma."""
    assert amp * omega**2 < gamma
    y1, y2 = np.zeros(3), np.full(3, amp * omega)
    dt = 0.004
    err, derr = 0.0, 0.0
    for k in range(1, 2501):
        t = k * dt
        y1, y2 = ntd.ntd_kernel(
            y1, y2, np.full(3, amp * math.sin(omega * t)), dt, gamma, 0.01, 4, 0.0
        )
        if t > 2.0:
            err = max(err, np.abs(y1 - amp * math.sin(omega * t)).max())
            derr = max(derr, np.abs(y2 - amp * omega * math.cos(omega * t)).max())
    assert err <= 0.01 + (amp * omega) ** 2 / (2 * gamma)
    assert derr <= 0.01 * omega + amp**2 * omega**3 / gamma


def test_constant_input_converges_without_divergence():
    """GIVEN a step of the input WHEN run 2 s THEN y1 settles at v0 (the stable sign)."""
    y1, y2 = np.zeros(3), np.zeros(3)
    for _ in range(500):
        y1, y2 = ntd.ntd_kernel(y1, y2, np.array([1.0, -0.5, 0.2]), 0.004, 200.0, 0.01, 4, 0.0)
    np.testing.assert_allclose(y1, [1.0, -0.5, 0.2], atol=0.01)
    assert np.all(np.abs(y2) < 0.5)


def _ringing_envelope(zeta: float, t0_s: float, t1_s: float) -> float:
    """Peak |y1 - v0| over [t0, t1] after a 1e-4 step held at 250 Hz (gamma 200, delta
    0.01): deep inside the boundary layer, where the quadratic term is negligible."""
    y1, y2 = np.zeros(1), np.zeros(1)
    peak = 0.0
    for k in range(1, int(round(t1_s / 0.004)) + 1):
        y1, y2 = ntd.ntd_kernel(y1, y2, np.full(1, 1e-4), 0.004, 200.0, 0.01, 4, zeta)
        if k * 0.004 >= t0_s:
            peak = max(peak, abs(y1[0] - 1e-4))
    return peak


def test_paper_law_rings_on_inside_the_boundary_layer():
    """GIVEN the paper's law (zeta = 0) and a small step WHEN run 2 s THEN the ringing at
    sqrt(gamma/delta) has not decayed to half its amplitude (its only damping is quadratic
    in y2, vanishing for small signals): the defect the damping term removes."""
    assert _ringing_envelope(0.0, 1.8, 2.0) > 0.5e-4


@pytest.mark.parametrize("zeta", [0.1, 0.3])
def test_boundary_layer_damping_decays_at_zeta_omega(zeta):
    """GIVEN damping zeta WHEN a small step is run THEN inside the boundary layer the error
    is a damped oscillator y2' = -w^2 e - 2 zeta w y2, w = sqrt(gamma/delta): its envelope
    at t is A exp(-zeta w t) / sqrt(1 - zeta^2) (within 30 % at 0.2-0.25 s)."""
    w = math.sqrt(200.0 / 0.01)
    t0, t1 = 0.2, 0.25
    upper = 1e-4 * math.exp(-zeta * w * t0) / math.sqrt(1 - zeta**2)
    lower = 1e-4 * math.exp(-zeta * w * t1) / math.sqrt(1 - zeta**2)
    peak = _ringing_envelope(zeta, t0, t1)
    assert 0.7 * lower <= peak <= 1.3 * upper, (peak, lower, upper)
