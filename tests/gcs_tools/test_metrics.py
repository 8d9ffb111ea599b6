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


def test_rate_activity_of_a_sine_and_a_ramp_by_hand():
    """GIVEN 10 s at 250 Hz: the elevator command a 1 deg, 2 Hz sine (rate amplitude
    4 pi deg/s, RMS 4 pi / sqrt 2 = 8.886 deg/s), the aileron a 100 deg/s ramp during the
    first 2 s then constant, the rudder still; limits 60/80/120 deg/s THEN the quiet-flight
    (last 6 s) rate RMS is 8.886 / 0 / 0 deg/s, the aileron's 500 of 2499 rate samples are
    beyond 80 deg/s (20.008 %), the others none; the actual surfaces (the command delayed
    by one sample) give the same, and their integral of |du/dt| is the command's."""
    dt = 0.004
    t = np.arange(2500) * dt
    cmd = np.zeros((t.size, 3))
    cmd[:, 0] = np.radians(np.sin(2.0 * np.pi * 2.0 * t))
    cmd[:, 1] = np.radians(np.minimum(t, 2.0) * 100.0)
    surface = np.vstack([cmd[:1], cmd[:-1]])
    limits = np.radians([60.0, 80.0, 120.0])
    m = tracking_metrics(
        t, np.zeros((t.size, 3)), cmd, surface, np.full(t.size, 200.0), False, limits
    )
    rms = m["command_rate_rms_quiet_deg_s"]
    # the backward difference of a sampled sine: amplitude 2 sin(pi f dt) / dt
    expected = 2.0 * math.sin(math.pi * 2.0 * dt) / dt / math.sqrt(2.0)
    assert math.isclose(rms["elevator"], expected, rel_tol=2e-3)
    assert math.isclose(expected, 4.0 * math.pi / math.sqrt(2.0), rel_tol=1e-3)
    assert rms["aileron"] == 0.0 and rms["rudder"] == 0.0
    assert m["command_over_rate_frac"] == {"elevator": 0.0, "aileron": 500 / 2499, "rudder": 0.0}
    assert math.isclose(m["surface_rate_rms_quiet_deg_s"]["elevator"], expected, rel_tol=2e-3)
    assert m["surface_over_rate_frac"]["aileron"] == 500 / 2499
    assert math.isclose(m["surface_iadu_deg"]["aileron"], 200.0, rel_tol=1e-9)
    assert m["quiet_window_s"] == 6.0


def test_the_quiet_window_is_a_parameter():
    """GIVEN a rudder command ramping at 10 deg/s until t = 5 s of a 10-s run at 250 Hz THEN
    its quiet RMS is 0 over the last 4 s, and over the last 8 s (rate samples k = 500..2499,
    of which k = 500..1250 on the ramp: 751 of 2000) it is 10 sqrt(751/2000) deg/s."""
    dt = 0.004
    t = np.arange(2500) * dt
    cmd = np.zeros((t.size, 3))
    cmd[:, 2] = np.radians(np.minimum(t, 5.0) * 10.0)
    z = np.zeros((t.size, 3))
    air = np.full(t.size, 200.0)
    last4 = tracking_metrics(t, z, cmd, cmd, air, False, quiet_window_s=4.0)
    last8 = tracking_metrics(t, z, cmd, cmd, air, False, quiet_window_s=8.0)
    assert last4["command_rate_rms_quiet_deg_s"]["rudder"] < 1e-9
    got = last8["command_rate_rms_quiet_deg_s"]["rudder"]
    assert math.isclose(got, 10.0 * math.sqrt(751 / 2000), rel_tol=1e-6)
