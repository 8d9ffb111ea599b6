"""Checkpoints of an in-process flight: flown on from, the same flight bit for bit; forked.

The reference is the uninterrupted flight itself: a flight flown on from its checkpoint at
any frame must give every recorded row of the original (NaN where it has NaN), on truth
feedback and on the EKF with the plant's noise. A fork with other gains must agree with the
original up to the checkpoint's frame and part from it at that frame.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import fly, prepare
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.offline.checkpoint import CheckpointError
from gcs_tools.offline.run import Checkpoints
from gcs_tools.scenario import load_scenario
from gcs_tools.sitl import main as sitl_main
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config

from ..conftest import CONFIGS  # noqa: TID252

SECONDS = 6.0


def _setup(overrides: dict | None = None, plant_overrides: dict | None = None):
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(True)
    scenario = dataclasses.replace(scenario, duration_s=SECONDS)
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml",
        overrides={"onboard_model.loading": scenario.autopilot_loading, **(overrides or {})},
    )
    plant = load_plant_config(CONFIGS / "plant.toml", plant_overrides)
    return prepare(scenario, "tsmc", plant, autopilot)


def _rows(log):
    return [log.truth, log.command_rad, log.surface_rad, log.diagnostics, log.target_rad]


def _assert_same(a, b):
    for x, y in zip(_rows(a), _rows(b), strict=True):
        np.testing.assert_array_equal(x, y)


def test_a_truth_flight_flown_on_from_its_checkpoints_is_the_same_flight(tmp_path):
    setup = _setup()
    whole = fly(setup, checkpoints=Checkpoints(2.0, tmp_path))
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["checkpoint-0002.000s.npz", "checkpoint-0004.000s.npz"]
    for name in files:
        _assert_same(fly(setup, checkpoints=Checkpoints(resume=tmp_path / name)), whole)


def test_an_ekf_flight_flown_on_from_its_checkpoint_is_the_same_flight(tmp_path):
    setup = _setup()
    sensors = load_sensor_config(CONFIGS / "sensors.toml")
    whole = fly_estimated(setup, sensors.params, 7, checkpoints=Checkpoints(2.5, tmp_path))
    (first, second) = sorted(tmp_path.iterdir())
    resumed = fly_estimated(setup, sensors.params, 7, checkpoints=Checkpoints(resume=second))
    _assert_same(resumed.loop, whole.loop)
    np.testing.assert_array_equal(resumed.estimate, whole.estimate)
    assert resumed.rejections == whole.rejections


def test_a_fork_with_other_gains_parts_from_the_flight_at_its_checkpoint(tmp_path):
    setup = _setup()
    whole = fly(setup, checkpoints=Checkpoints(2.0, tmp_path))
    stiffer = _setup({"control.tsmc.k2": [12.0, 12.0, 12.0]})
    fork = fly(stiffer, checkpoints=Checkpoints(resume=tmp_path / "checkpoint-0002.000s.npz"))
    k = int(round(2.0 / (whole.time_s[1] - whole.time_s[0])))
    np.testing.assert_array_equal(fork.command_rad[:k], whole.command_rad[:k])
    parted = np.flatnonzero((fork.command_rad != whole.command_rad).any(axis=1))
    # (k2 acts through the high-order law's integrator: on the command a frame later)
    assert k <= parted[0] <= k + 2, parted[:3]
    assert not fork.diverged and np.isfinite(fork.command_rad).all()


def test_a_checkpoint_of_another_flight_is_refused_by_name(tmp_path):
    fly(_setup(), checkpoints=Checkpoints(2.0, tmp_path))
    path = tmp_path / "checkpoint-0002.000s.npz"
    with pytest.raises(CheckpointError, match="checkpoint-0002.000s.npz: taken of another"):
        # (servos of another bandwidth: another aircraft model)
        fly(_setup(plant_overrides={"actuators.bandwidth_rad_s": 30.0}),
            checkpoints=Checkpoints(resume=path))  # fmt: skip
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="junk.npz: not a checkpoint"):
        fly(_setup(), checkpoints=Checkpoints(resume=junk))


def test_the_offline_command_saves_checkpoints_and_flies_on_from_one(tmp_path, capsys):
    scenario = tmp_path / "short.toml"
    text = (CONFIGS / "scenarios" / "paper.toml").read_text()
    scenario.write_text(text.replace("duration_s = 20.0", "duration_s = 12.0", 1))
    base = ["offline", "--scenario", str(scenario), "--quiet"]
    folder = tmp_path / "cp"
    assert sitl_main([*base, "--checkpoint-every", "7", "--checkpoint-dir", str(folder),
                      "--json", str(tmp_path / "a.json")]) == 0  # fmt: skip
    (path,) = folder.iterdir()
    assert sitl_main([*base, "--from", str(path), "--json", str(tmp_path / "b.json")]) == 0
    a, b = (json.loads((tmp_path / f"{n}.json").read_text()) for n in "ab")
    for key in ("e1_rms_deg", "e1_final_deg", "iadu_deg", "max_surface_deg"):
        assert a[key] == b[key], key
    capsys.readouterr()
    assert sitl_main([*base, "--checkpoint-dir", str(folder)]) == 2
    assert "--checkpoint-dir needs --checkpoint-every" in capsys.readouterr().err
