"""A flight that reaches the ground ends there, in one line, and the run says it failed.

The paper's scenario flown on past its 20 s: alpha -2 deg held wings level is negative lift,
so the aircraft pushes over and dives from 4 km into the terrain (sea level) after about
40 s. Before the plant knew the ground, it flew on below it until the sensors left their
bounds and the lockstep pair deadlocked for its 120-s watchdog.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from sitl_helpers import RUN_TIMEOUT_S

pytestmark = pytest.mark.integration

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
IMPACT = re.compile(r"ground impact at t = ([0-9.]+) s simulated \(altitude (-?[0-9.]+) m")


def test_a_sitl_flight_into_the_ground_ends_at_the_impact_and_fails(tmp_path: Path):
    """GIVEN the paper scenario lengthened to 60 s WHEN the SITL pair flies it THEN the
    plant ends the flight on the period that reaches the ground (at most one period's
    sink below it), the launcher's line names the impact, the run exits 3 with metrics of
    what was flown, and no watchdog was needed (no resend)."""
    scenario = (CONFIGS / "scenarios" / "paper.toml").read_text()
    long = tmp_path / "paper-60s.toml"
    long.write_text(scenario.replace("duration_s = 20.0", "duration_s = 60.0", 1))
    out = tmp_path / "run"
    argv = [sys.executable, "-m", "gcs_tools.sitl", "run", "--scenario", str(long)]
    argv += ["--seed", "1", "--out", str(out), "--quiet"]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    assert proc.returncode == 3, proc.stderr[-3000:]
    assert "plant exited with code 5" in proc.stderr, proc.stderr[-3000:]
    impact = IMPACT.search(proc.stderr)
    assert impact is not None, proc.stderr[-3000:]
    t_s, altitude_m = float(impact[1]), float(impact[2])
    assert 20.0 < t_s < 59.0
    plant = json.loads((out / "plant.json").read_text())
    assert plant["ground_contact"] and plant["resends"] == 0
    assert plant["end_time_us"] == round(t_s * 1e6)
    # one 4-ms period at the dive's speed (under 400 m/s) sinks less than 1.6 m
    assert -1.6 < altitude_m <= 0.0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["failed"] and metrics["sim_s"] < t_s + 1e-9
