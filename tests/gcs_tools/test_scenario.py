"""Scenario files: the shipped paper schedule; bad files named."""

import math
import tomllib

import pytest

from gcs_tools.scenario import ScenarioError, load_scenario, parse_scenario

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
        (lambda d: d.pop("duration_s"), "missing key 'duration_s'"),
        (lambda d: d["trim"].update(speed=1), r"\[trim\]: unknown key 'speed'"),
        (lambda d: d["segment"][1].update(alpha_deg="up"), r"#2: key 'alpha_deg'"),
        (lambda d: d["segment"][0].update(start_s=0.5), "must start at start_s = 0"),
    ],
)
def test_bad_scenarios_are_named(mutate, message):
    data = tomllib.loads(PAPER.read_text())
    mutate(data)
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(data, "paper.toml")
