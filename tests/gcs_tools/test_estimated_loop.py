"""The paper scenario flown on the plant's sensors and the flight computer's EKF.

Everything goes the way it goes between the two processes (what the MAVLink link
delivers, both ways: the values' round trip, or the bytes themselves), without sockets.
Bounds are the project's estimation and tracking goals for this manoeuvre (alpha to
10 deg, 50 deg bank, the paper's uncertainties).
"""

import dataclasses
import functools

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import fly, prepare, run_metrics
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.metrics import AXES, estimation_metrics
from gcs_tools.scenario import load_scenario
from gcs_tools.sitl import main as sitl_main
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config

from ..conftest import CONFIGS  # noqa: TID252

SEED = 1


@functools.cache
def setup_for(controller: str):
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(True)
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml", overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    return prepare(scenario, controller, load_plant_config(CONFIGS / "plant.toml"), autopilot)


@functools.cache
def on_ekf(controller: str = "tsmc"):
    return fly_estimated(
        setup_for(controller), load_sensor_config(CONFIGS / "sensors.toml").params, SEED
    )


def test_estimation_errors_meet_the_goals_after_convergence():
    # GIVEN the paper manoeuvre on default sensor noise WHEN flown on the EKF
    est = on_ekf()
    m = estimation_metrics(est.loop.time_s, est.loop.truth, est.estimate)
    angles, rates = m["estimation_rms_deg"], m["estimation_rms_rate_deg_s"]
    # THEN (after 5 s) attitude, flow angles and rates are within their goals
    assert angles["phi"] <= 0.2 and angles["theta"] <= 0.2, angles
    assert angles["psi"] <= 1.0, angles
    assert angles["alpha"] <= 0.2 and angles["beta"] <= 0.2, angles
    assert max(rates.values()) <= 0.5, rates


def test_tracking_on_the_ekf_is_within_1_5x_of_truth_feedback():
    # GIVEN the same run on truth feedback and on the EKF
    truth = run_metrics(fly(setup_for("tsmc")))
    est = run_metrics(on_ekf().loop)
    # THEN nothing diverged and every axis tracks within 1.5x of the truth run
    assert not est["diverged"]
    for axis in AXES:
        assert est["e1_rms_deg"][axis] <= 1.5 * truth["e1_rms_deg"][axis], axis
        assert est["e1_final_deg"][axis] <= 0.25, axis


def test_the_estimator_rejects_almost_nothing_from_healthy_sensors():
    # GIVEN healthy sensors (no faults injected) WHEN flown on the EKF
    est = on_ekf()
    n_frames = len(est.loop.time_s)
    # THEN under 1 % of any 50 Hz source's samples fail their gate (20 s = 1000 samples)
    assert all(count <= 0.01 * n_frames / 5 for count in est.rejections.values()), est.rejections


def test_the_estimate_is_healthy_from_the_first_seconds():
    est = on_ekf()
    healthy = np.isfinite(est.estimate).all(axis=1)
    first = int(np.argmax(healthy))
    assert est.loop.time_s[first] < 1.0
    assert healthy[first:].all()


def test_offline_cli_writes_the_estimation_metrics(tmp_path, capsys):
    out = tmp_path / "m.json"
    code = sitl_main(
        [
            "offline",
            "--estimator",
            "ekf",
            "--seed",
            str(SEED),
            "--quiet",
            "--uncertainty",
            "on",
            "--json",
            str(out),
        ]
    )
    import json

    m = json.loads(out.read_text())
    assert code == 0
    assert m["feedback"] == "ekf" and m["seed"] == SEED
    assert set(m["estimation_rms_deg"]) == {"alpha", "beta", "phi", "theta", "psi"}
    assert set(m["estimation_rms_rate_deg_s"]) == {"p", "q", "r"}
    assert m["e1_rms_deg"]["alpha"] == pytest.approx(
        run_metrics(on_ekf().loop)["e1_rms_deg"]["alpha"], rel=1e-12
    )


def test_the_values_round_trip_flies_the_numbers_of_the_bytes():
    # GIVEN the paper scenario (uncertainties on) cut to 3 s, on the EKF
    full = setup_for("tsmc")
    setup = dataclasses.replace(full, scenario=dataclasses.replace(full.scenario, duration_s=3.0))
    sensors = load_sensor_config(CONFIGS / "sensors.toml")
    # WHEN it is flown with the frames' values carried as the wire carries them, and with
    # every message packed into MAVLink 2 bytes and parsed back
    values = fly_estimated(setup, sensors.params, 1, wire="equivalent")
    packed = fly_estimated(setup, sensors.params, 1, wire="bytes")
    # THEN every record is the same to the last bit
    for name in ("truth", "target_rad", "command_rad", "surface_rad", "diagnostics"):
        np.testing.assert_array_equal(getattr(values.loop, name), getattr(packed.loop, name))
    np.testing.assert_array_equal(values.estimate, packed.estimate)
    assert values.rejections == packed.rejections
