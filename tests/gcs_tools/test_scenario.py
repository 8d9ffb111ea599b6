"""Scenario files: the shipped paper schedule; bad files named."""

import math
import tomllib

import pytest

from gcs_tools.scenario import load_scenario, parse_scenario
from simlink.config import ConfigError

from ..conftest import CONFIGS  # noqa: TID252

PAPER = CONFIGS / "scenarios" / "paper.toml"


def test_paper_schedule_is_the_papers():
    """GIVEN the shipped file THEN alpha trim -> 10 -> -2 deg, phi 0 -> 50 -> 0, beta 0."""
    s = load_scenario(str(PAPER))
    trim = (math.radians(2.65), 0.0, 0.0)
    cases = [
        (0.5, (2.65, 0, 0)),
        (1.0, (10, 0, 50)),
        (9.99, (10, 0, 50)),
        (10.0, (-2, 0, 0)),
        (19.9, (-2, 0, 0)),
    ]
    for t, expected in cases:
        assert s.targets_rad(t, trim) == pytest.approx([math.radians(v) for v in expected])
    assert s.duration_s == 20.0 and s.plant_loading == "paper"


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        # missing
        (lambda d: d.pop("duration_s"), "'duration_s' is missing"),
        (lambda d: d["segment"][2].pop("phi_deg"), "'segment[2].phi_deg' is missing"),
        # unknown
        (
            lambda d: d["trim"].update(speed=1),
            "'trim.speed' is not a known key (the table takes: airspeed_m_s, altitude_m, "
            "autopilot_loading, plant_loading)",
        ),
        (
            lambda d: d["segment"][0].update(theta_deg=1.0),
            "'segment[0].theta_deg' is not a known key (the table takes: alpha_deg, beta_deg, "
            "phi_deg, start_s)",
        ),
        # wrong type
        (
            lambda d: d["segment"][1].update(alpha_deg="up"),
            "'segment[1].alpha_deg' must be a finite angle in deg or \"trim\", got 'up'",
        ),
        (lambda d: d.update(name=3), "'name' must be a string, got 3"),
        (
            lambda d: d["uncertainty"].update(moment_disturbance="yes"),
            "'uncertainty.moment_disturbance' must be true or false, got 'yes'",
        ),
        (
            lambda d: d.update(segment=[]),
            "'segment' must be one or more [[segment]] tables, got []",
        ),
        # out of range
        (lambda d: d.update(duration_s=0), "'duration_s' must be > 0 s, got 0"),
        (
            lambda d: d["trim"].update(airspeed_m_s=20),
            "'trim.airspeed_m_s' must be in [50, 400] m/s, got 20",
        ),
        (
            lambda d: d["trim"].update(altitude_m=-5.0),
            "'trim.altitude_m' must be in [0, 15000] m, got -5",
        ),
        (
            lambda d: d["segment"][0].update(start_s=0.5),
            "'segment[0].start_s' must be 0 s (the schedule starts at 0), got 0.5",
        ),
        (
            lambda d: d["segment"][2].update(start_s=1.0),
            "'segment[2].start_s' must be > 1 s (the previous segment's start: starts "
            "increase), got 1",
        ),
    ],
)
def test_bad_scenarios_are_named(mutate, message):
    data = tomllib.loads(PAPER.read_text())
    mutate(data)
    with pytest.raises(ConfigError) as exc:
        parse_scenario(data, "paper.toml")
    assert str(exc.value) == f"paper.toml: {message}"


def test_an_absent_scenario_is_named(tmp_path):
    with pytest.raises(ConfigError) as exc:
        load_scenario(str(tmp_path / "none.toml"))
    assert str(exc.value) == f"{tmp_path / 'none.toml'}: no such config file"
