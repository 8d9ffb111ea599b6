"""Run metrics: definitions on hand-made series, and JSON that strict parsers accept."""

import json
import math

import numpy as np

from gcs_tools.metrics import estimation_metrics, tracking_metrics


def _strict(text: str) -> object:
    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_tracking_metrics_of_a_constant_error_and_a_ramp():
    """GIVEN e1 = 1 deg on alpha for 4 s and an elevator command ramping 0 -> 10 deg THEN
    RMS = peak = final = 1 deg on alpha, 0 elsewhere, and the integral of |du/dt| is 10 deg."""
    t = np.arange(0.0, 4.0, 0.004)
    e1 = np.zeros((t.size, 3))
    e1[:, 0] = math.radians(1.0)
    cmd = np.zeros((t.size, 3))
    cmd[:, 0] = np.radians(np.linspace(0.0, 10.0, t.size))
    m = tracking_metrics(t, e1, cmd, cmd, np.full(t.size, 200.0), False)
    for key in ("e1_rms_deg", "e1_peak_deg", "e1_final_deg"):
        assert math.isclose(m[key]["alpha"], 1.0, rel_tol=1e-12), key
        assert m[key]["beta"] == 0.0 and m[key]["phi"] == 0.0, key
    assert math.isclose(m["iadu_deg"]["elevator"], 10.0, rel_tol=1e-9)
    assert math.isclose(m["max_surface_deg"]["elevator"], 10.0, rel_tol=1e-12)


def test_a_run_shorter_than_the_estimator_convergence_writes_null_not_nan():
    """GIVEN a 2-s run (errors are taken after the EKF's first 5 s) THEN the estimation RMS
    values are None, and the metrics serialise to JSON without NaN."""
    t = np.arange(0.0, 2.0, 0.004)
    truth = np.zeros((t.size, 8))
    m = estimation_metrics(t, truth, truth + 0.01)
    assert all(v is None for v in m["estimation_rms_deg"].values())
    assert all(v is None for v in m["estimation_rms_rate_deg_s"].values())
    assert _strict(json.dumps(m)) == m


def test_estimation_rms_after_convergence_equals_the_constant_error():
    """GIVEN a constant 0.1 deg error on every angle over 10 s THEN the RMS is 0.1 deg."""
    t = np.arange(0.0, 10.0, 0.004)
    truth = np.zeros((t.size, 8))
    m = estimation_metrics(t, truth, truth + math.radians(0.1))
    for v in m["estimation_rms_deg"].values():
        assert math.isclose(v, 0.1, rel_tol=1e-9)
