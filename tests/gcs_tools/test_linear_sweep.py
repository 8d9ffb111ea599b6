"""Margins and the plant from sweep transforms, on responses with known answers.

The loops are analytic: L(s) = 4 / (s + 1)^3 crosses -180 deg at w = sqrt(3) rad/s with
|L| = 1/2 (gain margin 20 log10 2 = 6.02 dB) and has |L| = 1 at w = sqrt(4^(2/3) - 1)
= 1.2328 rad/s, phase margin 180 - 3 atan(1.2328) = 27.88 deg; a conditionally stable
loop crosses -180 deg once above and once below |L| = 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from gcs_tools.linear.sweep import SweepData, identified_plant, margins
from sitl_plant.sweep import SURFACES, ActuatorSweep

W = np.logspace(-1, 1.5, 400)


def _data(loop: np.ndarray, surface: str = "elevator") -> SweepData:
    """A sweep's transforms whose broken loop is ``loop``: u_c = -L u_p."""
    i = SURFACES.index(surface)
    u_p = np.zeros((len(W), 3), complex)
    u_p[:, i] = 1.0 + 0.5j
    u_c = np.zeros_like(u_p)
    u_c[:, i] = -loop * u_p[:, i]
    return SweepData(ActuatorSweep(surface), W, u_c, u_p, np.zeros((len(W), 6), complex), 0.004)


def test_margins_of_a_third_order_loop_are_the_analytic_ones():
    s = 1j * W
    m = margins(_data(4.0 / (s + 1.0) ** 3))
    assert m.gain_margin_db == pytest.approx(20 * math.log10(2.0), abs=0.02)
    assert m.phase_crossover_rad_s == pytest.approx(math.sqrt(3.0), rel=2e-3)
    wgc = math.sqrt(4.0 ** (2 / 3) - 1.0)
    assert m.gain_crossover_rad_s == pytest.approx(wgc, rel=2e-3)
    pm = 180.0 - 3 * math.degrees(math.atan(wgc))
    assert m.phase_margin_deg == pytest.approx(pm, abs=0.1)
    assert m.delay_margin_ms == pytest.approx(math.radians(pm) / wgc * 1e3, rel=5e-3)
    assert math.isinf(m.gain_reduction_margin_db)


def test_a_conditionally_stable_loop_has_both_gain_margins():
    # GIVEN L(s) = 2 (s + 0.5)^2 / (s^3 (0.05 s + 1)^2): its phase starts near -270 deg,
    # rises above -180 deg (to -126 deg at 3.16 rad/s) and falls back, so it crosses
    # -180 deg twice: once with |L| > 1 (low w), once with |L| < 1 (high w)
    def loop_at(w):
        s = 1j * w
        return 2.0 * (s + 0.5) ** 2 / (s**3 * (0.05 * s + 1.0) ** 2)

    def phase_deg(w):  # analytic, unwrapped
        return -270.0 + 2 * math.degrees(math.atan(w / 0.5) - math.atan(0.05 * w))

    w_low = brentq(lambda w: phase_deg(w) + 180.0, 0.1, math.sqrt(10.0))
    w_high = brentq(lambda w: phase_deg(w) + 180.0, math.sqrt(10.0), 30.0)
    low, high = abs(loop_at(w_low)), abs(loop_at(w_high))
    assert low > 1.0 > high
    m = margins(_data(loop_at(W)))
    assert m.gain_margin_db == pytest.approx(-20 * math.log10(high), abs=0.05)
    assert m.phase_crossover_rad_s == pytest.approx(w_high, rel=5e-3)
    assert m.gain_reduction_margin_db == pytest.approx(20 * math.log10(low), abs=0.05)


def test_the_plant_is_recovered_from_three_closed_loop_sweeps():
    # GIVEN a known P (6 outputs x 3 inputs per frequency) and three runs whose servo
    # inputs mix all surfaces (the loops move the unswept ones too) THEN Y U^-1 is P
    rng = np.random.default_rng(7)
    m = 5
    plant = rng.normal(size=(m, 6, 3)) + 1j * rng.normal(size=(m, 6, 3))
    runs = {}
    for j, surface in enumerate(SURFACES):
        u_p = 0.2 * (rng.normal(size=(m, 3)) + 1j * rng.normal(size=(m, 3)))
        u_p[:, j] += 1.0
        y = np.einsum("mij,mj->mi", plant, u_p)
        runs[surface] = SweepData(ActuatorSweep(surface), W[:m], -u_p, u_p, y, 0.004)
    np.testing.assert_allclose(identified_plant(runs), plant, rtol=1e-10, atol=1e-12)
