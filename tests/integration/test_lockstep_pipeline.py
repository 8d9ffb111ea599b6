"""``f16-sitl run`` in lockstep: the same numbers as the in-process loop, the same run twice.

The launcher is run as its console command would run it (``python -m gcs_tools.sitl``),
each run into its own folder under ``tmp_path``.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sitl_helpers import RUN_TIMEOUT_S
from sitl_runs import FRAME_US, SHORT_S, SHORT_SCENARIO, actuator_payloads, f16_sitl, sitl_run

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import prepare
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.replay.flight_series import load_flight_series
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config

pytestmark = pytest.mark.integration

AXES = ("alpha", "beta", "phi")
RMS_TOLERANCE = 0.10  # relative agreement of e1 RMS per axis, SITL vs offline


def _first_difference(a: np.ndarray, b: np.ndarray) -> str:
    rows = np.flatnonzero((a.view(np.uint64) != b.view(np.uint64)).any(axis=1))
    if rows.size == 0:
        return "none"
    k = rows[0]
    return f"{rows.size} rows differ, first at step {k}: {a[k].tolist()} vs {b[k].tolist()}"


def test_lockstep_paper_run_matches_the_offline_loop(tmp_path):
    # GIVEN the paper scenario with its uncertainties, sensor seed 1
    # WHEN it is flown by the two processes in lockstep and by the offline loop on the EKF
    run = tmp_path / "sitl"
    sitl = sitl_run(run, "paper", 1, "--uncertainty", "on")
    f16_sitl(
        "offline",
        "--scenario",
        "paper",
        "--uncertainty",
        "on",
        "--estimator",
        "ekf",
        "--seed",
        "1",
        "--quiet",
        "--json",
        tmp_path / "offline.json",
    )
    offline = json.loads((tmp_path / "offline.json").read_text())
    # THEN they track equally well
    assert not sitl["diverged"] and not offline["diverged"]
    for axis in AXES:
        assert sitl["e1_rms_deg"][axis] == pytest.approx(
            offline["e1_rms_deg"][axis], rel=RMS_TOLERANCE
        ), axis
    # AND the surface commands the plant received are the offline loop's, bit for bit
    scenario = load_scenario("paper").with_uncertainty(True)
    autopilot = load_autopilot_config(None, {"onboard_model.loading": scenario.autopilot_loading})
    setup = prepare(scenario, "tsmc", load_plant_config(None), autopilot, rate_limits=True)
    loop = fly_estimated(setup, load_sensor_config(None).params, 1).loop
    wire = load_flight_series(run).command_rad
    assert wire.shape == loop.command_rad.shape == (int(scenario.duration_s * 250), 3)
    assert wire.dtype == loop.command_rad.dtype == np.float64
    assert wire.tobytes() == loop.command_rad.tobytes(), _first_difference(wire, loop.command_rad)


@pytest.fixture(scope="module")
def short_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The short scenario flown three times in lockstep: seed 1, seed 1 again, seed 2."""
    base = tmp_path_factory.mktemp("short-runs")
    scenario = base / "short-step.toml"
    scenario.write_text(SHORT_SCENARIO)
    runs = {"seed1": base / "seed1", "seed1-again": base / "seed1-again", "seed2": base / "seed2"}
    for name, out in runs.items():
        sitl_run(out, scenario, 2 if name == "seed2" else 1)
    return runs


def test_same_seed_gives_the_same_actuator_stream_bit_for_bit(short_runs):
    # GIVEN two lockstep runs of the same scenario with the same seed, and one with another
    first = actuator_payloads(short_runs["seed1"])
    again = actuator_payloads(short_runs["seed1-again"])
    other = actuator_payloads(short_runs["seed2"])
    # THEN every frame of the run was answered once
    expected = list(range(0, int(SHORT_S * 1e6), FRAME_US))
    assert sorted(first) == sorted(again) == sorted(other) == expected
    # AND the same seed gives the same payloads, another seed other payloads
    assert first == again
    differing = sum(first[t] != other[t] for t in expected)
    assert differing > len(expected) // 2, f"only {differing} frames differ with seed 2"


def _mavlogdump() -> list[str]:
    script = shutil.which("mavlogdump.py") or str(Path(sys.executable).parent / "mavlogdump.py")
    assert Path(script).exists(), "pymavlink's mavlogdump.py is not installed"
    return [sys.executable, script]


@pytest.mark.parametrize(
    ("log", "types"),
    [
        ("plant_link.tlog", ("HIL_SENSOR", "HIL_ACTUATOR_CONTROLS", "HEARTBEAT")),
        ("gcs_link.tlog", ("HEARTBEAT",)),
    ],
)
def test_mavlogdump_reads_the_logs(short_runs, log, types):
    # GIVEN a lockstep run's log
    path = short_runs["seed1"] / log
    # WHEN pymavlink's own mavlogdump.py dumps it
    proc = subprocess.run(
        [*_mavlogdump(), "--types", ",".join(types), str(path)],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
    )
    # THEN it reads it without an error and prints the messages asked for
    assert proc.returncode == 0, proc.stderr[-3000:]
    counts = {t: sum(f": {t} {{" in line for line in proc.stdout.splitlines()) for t in types}
    frames = int(SHORT_S * 250)
    for kind in types:
        least = frames if kind.startswith("HIL_") else 1
        assert counts[kind] >= least, counts
    if "HIL_ACTUATOR_CONTROLS" in types:
        assert "HIL_ACTUATOR_CONTROLS {time_usec : 4000," in proc.stdout
