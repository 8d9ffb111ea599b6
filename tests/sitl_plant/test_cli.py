"""The ``f16-plant`` command line."""

import json
import math
import subprocess
import sys

import pytest

from sitl_plant.__main__ import main

from ..conftest import REPO_ROOT  # noqa: TID252

KEYS = {
    "alpha_deg",
    "beta_deg",
    "theta_deg",
    "phi_deg",
    "elevator_deg",
    "aileron_deg",
    "rudder_deg",
    "throttle",
    "thrust_n",
    "residual",
}


def run_json(capsys, *args):
    assert main(["trim", *args, "--json", "--config", str(REPO_ROOT / "configs/plant.toml")]) == 0
    return json.loads(capsys.readouterr().out)


def test_trim_json_defaults_to_the_standard_loading(capsys):
    out = run_json(capsys, "--airspeed-m-s", "200", "--altitude-m", "4000")
    assert KEYS <= out.keys()
    assert out["alpha_deg"] == pytest.approx(1.665, abs=0.01)
    assert out["mass_kg"] == pytest.approx(9295.48, abs=0.01)


def test_trim_with_mass_and_xcg_overrides_reaches_the_paper_trim(capsys):
    out = run_json(capsys, "--mass-kg", "11339.809", "--xcg", "0.25")
    assert out["alpha_deg"] == pytest.approx(2.650, abs=0.01)


def test_turn_trim_from_the_command_line(capsys):
    out = run_json(capsys, "--turn-rate-rad-s", str(math.radians(5.0)))
    assert out["phi_deg"] > 30.0 and out["r_deg_s"] > 0.0


def test_no_trim_exits_non_zero_and_says_how_close(capsys):
    rc = main(
        [
            "trim",
            "--airspeed-m-s",
            "40",
            "--altitude-m",
            "4000",
            "--config",
            str(REPO_ROOT / "configs/plant.toml"),
        ]
    )
    err = capsys.readouterr().err
    assert rc != 0
    assert "no trim" in err and "best residual" in err


def test_unknown_loading_is_named(capsys):
    rc = main(["trim", "--loading", "heavy", "--config", str(REPO_ROOT / "configs/plant.toml")])
    assert rc != 0 and "heavy" in capsys.readouterr().err


def test_fly_writes_a_run_folder(tmp_path):
    """GIVEN the installed console entry WHEN flying 2 s open loop THEN the run folder holds a
    trajectory, the config used and a summary showing the trim held."""
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "sitl_plant", "fly", "--duration-s", "2", "--out", str(out)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["altitude_m"][1] == pytest.approx(4000.0, abs=0.01)
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) == 1 + 101  # header + 50 Hz for 2 s inclusive
    assert (out / "plant.toml").read_text().startswith("# The F-16 plant")
