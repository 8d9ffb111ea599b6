"""Command-line errors of f16-sitl, f16-plant and f16-gcs: exit code and a one-line message.

Each test calls a CLI's ``main(argv)`` in process. ``f16-sitl run`` never starts its
processes here: ``run_sitl`` is replaced by a stand-in that fails the test (the config
errors must stop the run before it) or that writes only what the real one writes before
its processes start.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs_tools import sitl, sitl_run
from gcs_tools.gcs import main as gcs_main
from gcs_tools.replay.flight_series import FlightSeries
from gcs_tools.sitl import main as sitl_main
from sitl_plant.__main__ import main as plant_main
from sitl_plant.sensor_config import load_sensor_config

from ..conftest import REPO_ROOT

SENSORS = REPO_ROOT / "configs" / "sensors.toml"


def _one_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one line, got: {text!r}"
    return lines[0]


@pytest.fixture
def no_processes(monkeypatch):
    """``f16-sitl run`` with every way to start a child or fly failing the test."""

    def refuse(*_args, **_kwargs):
        raise AssertionError("a run was started")

    monkeypatch.setattr(sitl, "run_sitl", refuse)
    monkeypatch.setattr(sitl_run, "start_child", refuse)


# --------------------------------------------------------------- 1: configs checked first
@pytest.mark.parametrize("compare", [False, True], ids=["single", "compare"])
def test_run_with_a_missing_autopilot_config_stops_before_any_folder(
    tmp_path, capsys, no_processes, compare
):
    # GIVEN an autopilot config that does not exist
    missing, out = tmp_path / "nope" / "a.toml", tmp_path / "out"
    argv = ["run", "--autopilot-config", str(missing), "--out", str(out), "--quiet"]
    # WHEN f16-sitl run is asked to fly with it
    code = sitl_main(argv + (["--compare"] if compare else []))
    # THEN it exits 2 with one line naming the file, and made no run folder
    line = _one_line(capsys.readouterr().err)
    assert code == 2
    assert line.startswith("f16-sitl: ") and str(missing) in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("item", "key"),
    [
        ("control.tsmc.k2=abc", "control.tsmc.k2"),
        ("control.backstepping.k2=[6,6,6]", "control.backstepping.k2"),
    ],
    ids=["bad-value", "unknown-key"],
)
def test_run_with_a_bad_set_stops_before_any_folder(tmp_path, capsys, no_processes, item, key):
    # GIVEN an override the autopilot config refuses
    out = tmp_path / "out"
    # WHEN f16-sitl run is asked to fly with it
    code = sitl_main(["run", "--set", item, "--out", str(out), "--quiet"])
    # THEN it exits 2 with one line naming the config file and the key; nothing was made
    line = _one_line(capsys.readouterr().err)
    assert code == 2
    assert line.startswith("f16-sitl: ") and "autopilot.toml" in line and key in line
    assert not out.exists()


# --------------------------------------------------------------------- 2: --seed checked
@pytest.mark.parametrize(
    ("main", "argv"),
    [
        (plant_main, ["run", "--port", "0", "--duration-s", "1"]),
        (sitl_main, ["run", "--quiet"]),
        (sitl_main, ["offline", "--estimator", "ekf", "--quiet"]),
    ],
    ids=["f16-plant-run", "f16-sitl-run", "f16-sitl-offline"],
)
@pytest.mark.parametrize("seed", ["-1", "abc", "1.5"])
def test_a_seed_that_is_not_a_non_negative_integer_is_an_argument_error(capsys, main, argv, seed):
    # WHEN a CLI is given a seed the noise generator cannot take
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--seed", seed])
    # THEN argparse refuses it (exit 2), naming --seed
    assert exc.value.code == 2
    assert (
        capsys.readouterr()
        .err.splitlines()[-1]
        .endswith("error: argument --seed: must be an integer >= 0")
    )


def test_seed_type_accepts_zero_and_up():
    from sitl_plant.sensor_config import seed_argument

    parse = seed_argument
    assert parse("0") == 0 and parse("7") == 7 and parse(str(2**63 - 1)) == 2**63 - 1


# -------------------------------------------------------------- 3: the seed actually used
def _fake_sitl(monkeypatch, metrics: dict[str, object]) -> list[sitl_run.SitlOptions]:
    """``run_sitl`` writing only the provenance (as the real one does before its children)."""
    flown = []

    def fake_run_sitl(opt, progress=None):
        sitl_run._write_provenance(opt)
        flown.append(opt)
        return 0.0

    monkeypatch.setattr(sitl, "run_sitl", fake_run_sitl)
    monkeypatch.setattr(sitl, "sitl_metrics", lambda run_dir, wall_s: dict(metrics))
    monkeypatch.setattr(sitl_run, "start_child", lambda *a, **k: pytest.fail("started"))
    return flown


def test_run_without_seed_records_the_sensor_configs_seed(tmp_path, capsys, monkeypatch):
    # GIVEN a sensor config with seed 42 and no --seed
    sensors = tmp_path / "sensors.toml"
    sensors.write_text(SENSORS.read_text().replace("\nseed = 1 ", "\nseed = 42 ", 1))
    assert load_sensor_config(sensors).seed == 42
    flown = _fake_sitl(monkeypatch, {"diverged": False, "sim_s": 20.0})
    out = tmp_path / "run"
    # WHEN f16-sitl run flies
    code = sitl_main(["run", "--sensor-config", str(sensors), "--out", str(out), "--quiet"])
    # THEN run.json and metrics.json say seed 42, and the plant is started with it
    assert code == 0, capsys.readouterr().err
    assert json.loads((out / "run.json").read_text())["seed"] == 42
    assert json.loads((out / "metrics.json").read_text())["seed"] == 42
    plant_args = sitl_run._plant_args(flown[0])
    assert plant_args[plant_args.index("--seed") + 1] == "42"


# ---------------------------------------------------------- 4: offline takes "baseline"
def test_offline_accepts_baseline_and_names_it_so(capsys):
    # WHEN offline is asked for the baseline by the name run and f16-autopilot use
    code = sitl_main(
        [
            "offline",
            "--controller",
            "baseline",
            "--quiet",
            "--scenario",
            str(REPO_ROOT / "tests" / "data" / "regression_scenario.toml"),
        ]
    )
    # THEN it flies the baseline, under that name
    out = capsys.readouterr()
    assert code == 0, out.err
    assert json.loads(out.out)["controller"] == "baseline"


# ------------------------------------------------------ 5: a diverged run says so and when
def test_offline_diverged_run_names_the_run_and_the_time(capsys):
    # GIVEN the baseline with k2 = 10 under the paper's uncertainties (leaves the envelope)
    code = sitl_main(
        [
            "offline",
            "--controller",
            "baseline",
            "--uncertainty",
            "on",
            "--set",
            "control.baseline.k2=[10,10,10]",
            "--quiet",
        ]
    )
    # THEN it exits 1 with one line naming the run and the simulated time it left
    out = capsys.readouterr()
    metrics = json.loads(out.out)
    assert code == 1 and metrics["diverged"]
    assert metrics["sim_s"] < 20.0  # the loop stopped where it left the envelope
    line = _one_line(out.err)
    assert line == (
        f"f16-sitl: offline paper (baseline, uncertainty on) left the flight "
        f"envelope at t = {metrics['sim_s']:.1f} s (diverged)"
    )


def _series(time_s: np.ndarray, alpha_rad: np.ndarray) -> FlightSeries:
    n = len(time_s)
    truth = np.zeros((n, 10))
    truth[:, 0] = alpha_rad
    z3 = np.zeros((n, 3))
    return FlightSeries(time_s, truth, np.zeros((n, 8)), z3, z3, z3, z3, {}, np.zeros(n), ())


def test_run_diverged_names_the_run_folder_and_when_it_left(tmp_path, capsys, monkeypatch):
    # GIVEN a SITL run whose plant reports the envelope exceeded, its truth leaving alpha
    # 45 deg at t = 12.3 s while the plant flew on to 20 s
    _fake_sitl(monkeypatch, {"diverged": True, "sim_s": 20.0})
    time_s = np.arange(0.0, 20.0, 0.1)
    series = _series(time_s, np.where(time_s >= 12.25, np.radians(50.0), 0.05))
    monkeypatch.setattr(sitl, "load_flight_series", lambda run_dir: series)
    out = tmp_path / "run"
    # WHEN f16-sitl run finishes
    code = sitl_main(["run", "--out", str(out), "--quiet"])
    # THEN it exits 1 with one line naming the folder and the time it left the envelope
    assert code == 1
    assert _one_line(capsys.readouterr().err) == (
        f"f16-sitl: {out} left the flight envelope at t = 12.3 s (diverged)"
    )


def test_envelope_exit_is_none_inside_the_envelope():
    time_s = np.arange(0.0, 2.0, 0.1)
    assert sitl.envelope_exit_s(_series(time_s, np.full(len(time_s), 0.05))) is None


# ------------------------------------------------------------- 6: not a run folder
@pytest.fixture
def compare_folder(tmp_path) -> Path:
    """A folder laid out as ``f16-sitl run --compare`` leaves it (three runs, no run.json)."""
    folder = tmp_path / "paper-compare"
    for name, _, _ in sitl.COMPARE_RUNS:
        (folder / name).mkdir(parents=True)
        (folder / name / "run.json").write_text("{}\n")
    (folder / "metrics.json").write_text("{}\n")
    return folder


@pytest.mark.parametrize("command", ["replay", "report"])
def test_replay_and_report_of_a_comparison_folder_list_its_runs(compare_folder, capsys, command):
    # WHEN replay or report is given the comparison folder itself
    code = gcs_main([command, str(compare_folder)])
    # THEN it exits 1 with one line saying what the folder is and listing its run folders
    line = _one_line(capsys.readouterr().err)
    assert code == 1
    assert line.startswith(f"f16-gcs: {compare_folder} is a comparison folder")
    for name, _, _ in sitl.COMPARE_RUNS:
        assert str(compare_folder / name) in line
    assert not (compare_folder / "report").exists()


@pytest.mark.parametrize("command", ["replay", "report"])
def test_replay_and_report_of_a_folder_without_run_json(tmp_path, capsys, command):
    # WHEN replay or report is given a folder that holds no run
    code = gcs_main([command, str(tmp_path)])
    # THEN it exits 1 and says so in one line
    assert code == 1
    assert _one_line(capsys.readouterr().err) == (
        f"f16-gcs: {tmp_path}: no run.json (not a run folder)"
    )


# ---------------------------------------------------------- 7: scenario values refused
PAPER = REPO_ROOT / "configs" / "scenarios" / "paper.toml"

BAD_SCENARIOS = {
    # id: (text replaced, replacement, the key named)
    "start-nan": ("start_s = 10.0", "start_s = nan", "segment[2].start_s"),
    "start-after-end": ("start_s = 10.0", "start_s = 25.0", "segment[2].start_s"),
    "start-at-end": ("start_s = 10.0", "start_s = 20.0", "segment[2].start_s"),
    "altitude-below-ground": ("altitude_m = 4000.0", "altitude_m = -50000.0", "trim.altitude_m"),
    "alpha-30": ("alpha_deg = 10.0", "alpha_deg = 30.0", "segment[1].alpha_deg"),
    "alpha-1e300": ("alpha_deg = 10.0", "alpha_deg = 1e300", "segment[1].alpha_deg"),
    "beta-11": ("beta_deg = 0.0\nphi_deg = 50.0", "beta_deg = 11.0\nphi_deg = 50.0", "beta_deg"),
    "phi-81": ("phi_deg = 50.0", "phi_deg = 81.0", "segment[1].phi_deg"),
    "duration-inf": ("duration_s = 20.0", "duration_s = inf", "duration_s"),
}


@pytest.mark.parametrize("mode", ["run", "offline"])
@pytest.mark.parametrize(("old", "new", "key"), BAD_SCENARIOS.values(), ids=BAD_SCENARIOS.keys())
def test_a_scenario_value_out_of_range_is_one_line_naming_the_key(
    tmp_path, capsys, no_processes, mode, old, new, key
):
    # GIVEN the paper scenario with one value the flight cannot take
    text = PAPER.read_text()
    assert old in text
    scenario, out = tmp_path / "bad.toml", tmp_path / "out"
    scenario.write_text(text.replace(old, new, 1))
    # WHEN f16-sitl flies it
    argv = [mode, "--scenario", str(scenario), "--quiet"]
    code = sitl_main(argv + (["--out", str(out)] if mode == "run" else []))
    # THEN exit 2 and one line naming the file and the key; no run folder
    line = _one_line(capsys.readouterr().err)
    assert code == 2
    assert line.startswith(f"f16-sitl: {scenario}: '") and key in line, line
    assert not out.exists()


def test_a_target_outside_the_envelope_says_the_envelope():
    from gcs_tools.scenario import ENVELOPE_DEG
    from simlink.config import ConfigError

    data = PAPER.read_text().replace("phi_deg = 50.0", "phi_deg = -80.5", 1)
    path = REPO_ROOT / "x.toml"
    import tomllib

    from gcs_tools.scenario import parse_scenario

    with pytest.raises(ConfigError) as exc:
        parse_scenario(tomllib.loads(data), str(path))
    assert str(exc.value) == (
        f"{path}: 'segment[1].phi_deg' must be in [-80, 80] deg (the flight computer's "
        "envelope, [envelope] of configs/autopilot.toml), got -80.5"
    )
    assert ENVELOPE_DEG == (25.0, 10.0, 80.0)


def test_the_scenario_envelope_is_the_shipped_autopilots():
    import math

    from autopilot.config import load_autopilot_config
    from gcs_tools.scenario import ENVELOPE_DEG

    shipped = load_autopilot_config(None).envelope_rad
    assert tuple(round(math.degrees(v), 9) for v in shipped) == ENVELOPE_DEG


def test_a_narrower_envelope_by_set_is_checked_before_anything_starts(
    tmp_path, capsys, no_processes
):
    # GIVEN the paper scenario (alpha 10 deg at 1 s) and an envelope of 8 deg by --set
    out = tmp_path / "out"
    code = sitl_main(["run", "--set", "envelope.alpha_max_deg=8.0", "--out", str(out), "--quiet"])
    # THEN exit 2, one line naming the target's key and where the envelope came from
    line = _one_line(capsys.readouterr().err)
    assert code == 2 and "'segment[1].alpha_deg' must be in [-8, 8] deg" in line
    assert "with --set" in line and line.endswith("got 10")
    assert not out.exists()


# ------------------------------------------------------------- 8: arguments and files
@pytest.fixture
def a_file(tmp_path) -> Path:
    path = tmp_path / "a-file"
    path.write_text("x")
    return path


@pytest.mark.parametrize("where", ["under-a-file", "in-proc"])
def test_an_out_that_cannot_be_made_is_one_line_naming_out(
    tmp_path, capsys, no_processes, a_file, where
):
    # GIVEN an --out below a regular file, or in /proc
    out = a_file / "run" if where == "under-a-file" else Path("/proc/f16-sitl-test/run")
    # WHEN f16-sitl run is asked to fly into it
    code = sitl_main(["run", "--out", str(out), "--quiet"])
    # THEN exit 2, one line naming --out; nothing was made
    line = _one_line(capsys.readouterr().err)
    assert code == 2 and line.startswith(f"f16-sitl: --out {out}: cannot make the run folder")
    assert not out.exists() and a_file.read_text() == "x"


def test_json_on_a_full_device_is_one_line_naming_json_offline(capsys):
    # WHEN offline's metrics are written with --json onto a full device
    scenario = REPO_ROOT / "tests" / "data" / "regression_scenario.toml"
    code = sitl_main(["offline", "--scenario", str(scenario), "--quiet", "--json", "/dev/full"])
    # THEN exit 2 and one line naming --json and the reason
    assert code == 2
    assert _one_line(capsys.readouterr().err) == (
        "f16-sitl: --json /dev/full: cannot write: No space left on device"
    )


def test_json_on_a_full_device_after_a_run_keeps_the_run_folder(tmp_path, capsys, monkeypatch):
    # GIVEN a run that flies (its processes replaced) and --json onto a full device
    _fake_sitl(monkeypatch, {"diverged": False, "sim_s": 20.0})
    out = tmp_path / "run"
    code = sitl_main(["run", "--out", str(out), "--quiet", "--json", "/dev/full"])
    # THEN exit 2, one line naming --json; the run folder keeps its metrics (nothing lost)
    assert code == 2
    assert _one_line(capsys.readouterr().err).startswith("f16-sitl: --json /dev/full: ")
    assert json.loads((out / "metrics.json").read_text())["sim_s"] == 20.0


@pytest.fixture
def busy_port():
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        yield sock.getsockname()[1]


def test_plant_on_a_port_in_use_is_one_line_naming_port(capsys, busy_port):
    # WHEN f16-plant run is asked to bind a UDP port another socket holds
    code = plant_main(["run", "--port", str(busy_port), "--duration-s", "1"])
    # THEN exit 2 and one line naming --port and the reason
    assert code == 2
    line = _one_line(capsys.readouterr().err)
    assert line == (
        f"f16-plant run: --port {busy_port}: cannot bind udp:127.0.0.1:{busy_port}: "
        "Address already in use"
    )


@pytest.mark.parametrize("flag", ["--gcs-port", "--plant-local-port"])
def test_autopilot_on_a_port_in_use_is_one_line_naming_it(capsys, busy_port, flag, monkeypatch):
    import autopilot.__main__ as fc_main

    # GIVEN the kernels' warm-up skipped (it has its own tests); a port in use
    monkeypatch.setattr(fc_main, "warm_up_kernels", lambda *a: None)
    other = "--plant-local-port" if flag == "--gcs-port" else "--gcs-port"
    # WHEN f16-autopilot run is asked to bind it
    code = fc_main.main(["run", "--insecure", flag, str(busy_port), other, "0"])
    # THEN exit 2 and one line naming the argument
    assert code == 2
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "WARNING: --insecure" not in ln]
    assert _one_line("\n".join(lines)) == (
        f"f16-autopilot: {flag} {busy_port}: cannot bind udp:127.0.0.1:{busy_port}: "
        "Address already in use"
    )


@pytest.mark.parametrize(
    ("main", "argv", "flag"),
    [
        (gcs_main, ["monitor", "--once", "--port", "70000"], "--port"),
        (gcs_main, ["param", "list", "--port", "-1"], "--port"),
        (plant_main, ["run", "--port", "65536"], "--port"),
        (plant_main, ["run", "--autopilot", "127.0.0.1:99999"], "--autopilot"),
    ],
    ids=["gcs-70000", "gcs-negative", "plant-65536", "plant-autopilot-99999"],
)
def test_a_port_out_of_range_is_an_argument_error(capsys, main, argv, flag):
    # WHEN a CLI is given a port no socket can have
    with pytest.raises(SystemExit) as exc:
        main(argv)
    # THEN argparse refuses it (exit 2) in a line naming the argument
    assert exc.value.code == 2
    assert f"error: argument {flag}: " in capsys.readouterr().err.splitlines()[-1]


def test_autopilot_ports_out_of_range_are_argument_errors(capsys):
    import autopilot.__main__ as fc_main

    for argv in (["--gcs-port", "70000"], ["--plant", "127.0.0.1:70000"]):
        with pytest.raises(SystemExit) as exc:
            fc_main.main(["run", "--insecure", *argv])
        assert exc.value.code == 2
        assert f"error: argument {argv[0]}: " in capsys.readouterr().err.splitlines()[-1]


# ----------------------------------------------------- 9: replay/report of a bad run folder
REGRESSION_RUN = REPO_ROOT / "tests" / "data" / "regression_run"


@pytest.fixture
def run_copy(tmp_path) -> Path:
    import shutil

    folder = tmp_path / "run"
    shutil.copytree(REGRESSION_RUN, folder)
    return folder


@pytest.mark.parametrize("command", ["replay", "report"])
@pytest.mark.parametrize(
    ("content", "why"),
    [
        ("{}", "'controller'"),
        ('{"controller": 3}', "'controller'"),
        ("[1, 2]", "must be a JSON object"),
        ("{not json", "not valid JSON"),
    ],
    ids=["empty", "controller-a-number", "a-list", "not-json"],
)
def test_a_bad_run_json_is_one_line_naming_it(run_copy, capsys, command, content, why):
    # GIVEN a run folder whose run.json lacks what replay and report need
    (run_copy / "run.json").write_text(content)
    # WHEN it is replayed or reported
    code = gcs_main([command, str(run_copy)])
    # THEN one line naming the file and what is wrong (exit 1: f16-gcs's bad input)
    line = _one_line(capsys.readouterr().err)
    assert code == 1
    assert line.startswith(f"f16-gcs: {run_copy / 'run.json'}: ") and why in line, line
    assert not (run_copy / "report").exists()


@pytest.mark.parametrize("command", ["replay", "report"])
def test_an_unreadable_log_is_one_line_naming_it(run_copy, capsys, command):
    # GIVEN a run folder whose plant_link.tlog is a folder (any OSError while reading)
    log = run_copy / "plant_link.tlog"
    log.unlink()
    log.mkdir()
    # WHEN it is replayed or reported
    code = gcs_main([command, str(run_copy)])
    # THEN one line naming the log (exit 1), no traceback
    line = _one_line(capsys.readouterr().err)
    assert code == 1 and line.startswith("f16-gcs: ") and str(log) in line, line


def test_a_report_onto_a_full_device_is_one_line(run_copy, capsys, a_file):
    # WHEN a report is written below a regular file
    code = gcs_main(["report", str(run_copy), "--out", str(a_file / "report")])
    # THEN one line naming the folder it could not make (exit 1)
    line = _one_line(capsys.readouterr().err)
    assert code == 1 and line.startswith("f16-gcs: ") and str(a_file) in line, line
