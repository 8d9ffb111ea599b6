"""Synthetic flight series for the report tests: known steps and sinusoids, no SITL."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_tools.replay.flight_series import FlightSeries

DT_S = 0.004
N_STEPS = 5000


def synthetic_series(
    n: int = N_STEPS, dt_s: float = DT_S, phase: float = 0.0, e1_amp_rad: float = 0.0015
) -> FlightSeries:
    """The paper's step pattern with sinusoidal errors; every column distinct and known."""
    t = np.arange(n) * dt_s
    target = np.zeros((n, 3))
    target[:, 0] = np.where(t < 1.0, 0.0463, np.where(t < 10.0, np.radians(10.0), np.radians(-2.0)))
    target[:, 2] = np.where((t >= 1.0) & (t < 10.0), np.radians(50.0), 0.0)
    y_c = target + 0.01 * np.sin(np.outer(t, [1.0, 2.0, 3.0]))
    e1 = e1_amp_rad * np.cos(np.outer(t, [1.5, 2.5, 3.5]) + phase)
    truth = np.column_stack(
        [
            y_c + e1,
            0.05 * np.sin(t),
            0.1 * t / t[-1],
            0.1 * np.sin(0.5 * t),
            0.2 * np.cos(0.5 * t),
            0.05 * np.sin(3 * t),
            200.0 - t,
            4000.0 + 2.0 * t,
        ]
    )
    surfaces = np.radians(
        np.column_stack([20 * np.sin(t + phase), 10 * np.cos(t), 5 * np.sin(2 * t)])
    )
    status = {
        name: np.column_stack([np.sin(k + t), np.cos(k + t), np.sin(k + 2 * t)])
        for k, name in enumerate(("e1_rad", "s", "m1_hat", "m2_hat", "u1_rad", "u2_rad"))
    }
    return FlightSeries(
        time_s=t,
        truth=truth,
        estimate=truth[:, :8] + 1e-3,
        target_rad=target,
        y_c_rad=y_c,
        command_rad=surfaces * 1.01,
        surface_rad=surfaces,
        status=status,
        mode=np.zeros(n, dtype=int),
        reports=(),
    )


@pytest.fixture(scope="module")
def series_factory():
    return synthetic_series
