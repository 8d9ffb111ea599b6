"""The GPS-delay history: what the prediction added since a fix, between IMU steps."""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.estimation.fusion import _shift_history, delayed_increments
from autopilot.estimation.layout import N_HIST_COLS


def history_of_constant_acceleration(steps: int, length: int = 16) -> np.ndarray:
    """History after `steps` IMU steps of 4 ms at v = 10 + 2 t m/s along north."""
    hist = np.full((length, N_HIST_COLS), np.nan)
    hist[0, :] = 0.0
    dt = 0.004
    for k in range(1, steps + 1):
        v0 = 10.0 + 2.0 * (k - 1) * dt
        dp = np.array([v0 * dt + 0.5 * 2.0 * dt * dt, 0.0, 0.0])
        dv = np.array([2.0 * dt, 0.0, 0.0])
        hist = _shift_history(hist, k * 4000.0, dp, dv)
    return hist


def test_increments_since_a_fix_between_two_imu_steps():
    """GIVEN 10 steps at 2 m/s^2 WHEN asked for the increments since a time half-way
    between two steps THEN they are the kinematic ones (linear between the rows)."""
    hist = history_of_constant_acceleration(10)
    now_s, fix_s = 0.040, 0.030 - 0.002
    dp, dv, ok = delayed_increments(hist, fix_s * 1e6)
    assert ok
    assert dv[0] == pytest.approx(2.0 * (now_s - fix_s), rel=1e-9)
    exact = (10 * now_s + now_s**2) - (10 * fix_s + fix_s**2)
    assert dp[0] == pytest.approx(exact, abs=1e-6)
    assert not dp[1:].any() and not dv[1:].any()


def test_fix_at_or_after_now_and_older_than_the_history():
    """GIVEN a history of 15 steps WHEN the fix is from now THEN nothing was added; WHEN it
    is older than the oldest row THEN it cannot be aligned (ok False)."""
    hist = history_of_constant_acceleration(40)
    dp, dv, ok = delayed_increments(hist, 40 * 4000.0)
    assert ok and not dp.any() and not dv.any()
    assert not delayed_increments(hist, (40 - 16) * 4000.0)[2]
    assert delayed_increments(hist, (40 - 15) * 4000.0)[2]
