"""``configs/autopilot_servo.toml``: the shipped command smoothing a real servo could fly.

It is ``configs/autopilot.toml`` with the remedy's keys alone replaced, and under it both
controllers keep the activity goals on the EKF: quiet-flight command-rate RMS within 10 % of
the servo rate limits (60 / 80 / 120 deg/s in ``configs/plant.toml``: 6 / 8 / 12 deg/s),
at most 2 % of the command samples beyond those limits, the integral of |du/dt| at most
twice the same run's on truth feedback, nothing diverged. Seed 1 of the study's five
(``benchmarks/studies/command_smoothing.py`` flies all five).
"""

from __future__ import annotations

import functools
import tomllib

import pytest

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import fly, prepare, run_metrics
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config

from ..conftest import CONFIGS  # noqa: TID252

SERVO = CONFIGS / "autopilot_servo.toml"
S = "control.smoothing."
#: The remedy, written out: the command filter at 40 rad/s with x2c' from it, the software
#: rate limiter at the servo rates with the rudder at 12 deg/s, a 150 rad/s low-pass on the
#: inner loop's feedback, and each controller's fair-tuned gains.
REMEDY = {
    S + "x2c_filter_wn_rad_s": 40.0,
    S + "x2c_filter_damping": 0.7,
    S + "x2c_dot_source": "filter",
    S + "command_rate_fraction": 1.0,
    S + "command_rate_rudder_deg_s": 12.0,
    S + "inner_feedback_wn_rad_s": 150.0,
    "control.tsmc.k1": [9.422, 9.422, 9.422],
    "control.tsmc.k2": [9.763, 9.763, 9.763],
    "control.baseline.k1": [7.638, 7.638, 7.638],
    "control.baseline.k2": [1.676, 1.676, 1.676],
}
RATE_GOAL = {"elevator": 6.0, "aileron": 8.0, "rudder": 12.0}  #: deg/s, 10 % of the servo's
SEED = 1


def _flat(data: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def test_the_servo_config_is_the_default_with_the_remedy_keys_alone():
    """GIVEN both configs THEN every key of the servo config is the default's except the
    remedy's, which hold its values (regenerate with ``python
    benchmarks/studies/command_smoothing.py --write-servo-config
    configs/autopilot_servo.toml`` when the default changes)."""
    default = _flat(tomllib.loads((CONFIGS / "autopilot.toml").read_text()))
    servo = _flat(tomllib.loads(SERVO.read_text()))
    assert set(REMEDY) <= set(default)
    assert servo == {**default, **REMEDY}


@functools.cache
def _metrics(controller: str, seed: int | None) -> dict:
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(True)
    autopilot = load_autopilot_config(
        SERVO, overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    setup = prepare(scenario, controller, load_plant_config(CONFIGS / "plant.toml"), autopilot)
    if seed is None:
        return run_metrics(fly(setup))
    sensors = load_sensor_config(CONFIGS / "sensors.toml").params
    return run_metrics(fly_estimated(setup, sensors, seed).loop)


@pytest.mark.parametrize("controller", ["tsmc", "baseline"])
def test_both_controllers_keep_the_activity_goals_on_the_ekf(controller):
    """GIVEN the servo config, the paper scenario with its uncertainties WHEN flown on the
    EKF (seed 1) and on truth feedback THEN per surface the quiet-flight command-rate RMS is
    within 6 / 8 / 12 deg/s, at most 2 % of the command samples exceed the servo rate limit,
    the EKF run's integral of |du/dt| is at most twice the truth run's, and neither run
    diverged."""
    ekf, truth = _metrics(controller, SEED), _metrics(controller, None)
    assert not ekf["diverged"] and not truth["diverged"]
    for surface, goal in RATE_GOAL.items():
        assert ekf["command_rate_rms_quiet_deg_s"][surface] <= goal, surface
        assert ekf["command_over_rate_frac"][surface] <= 0.02, surface
        assert ekf["iadu_deg"][surface] <= 2.0 * truth["iadu_deg"][surface], surface
