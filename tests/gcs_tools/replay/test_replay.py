"""Replay of recorded SITL flights through the flight computer's cores.

The regression run in ``tests/data/regression_run`` was recorded by a lockstep
``f16-sitl run`` (2 s, uncertainties on, seed 7; regenerate it with the command in
``tests/data/README.md`` after an intended change to a core). A core change that alters a
surface command makes these tests fail and say at which step and on which channel.
"""

from __future__ import annotations

import json
import shutil
import struct

import numpy as np
import pytest

from gcs_tools.gcs import main as gcs_main
from gcs_tools.replay.log_reader import read_tlog
from gcs_tools.replay.replay import CHANNELS, replay_run

from ...conftest import REPO_ROOT

RUN = REPO_ROOT / "tests" / "data" / "regression_run"


def _describe(result):
    d = result.divergence
    return (
        "no divergence"
        if d is None
        else (
            f"first divergence at t = {d.time_us * 1e-6:.3f} s on {d.channel}: "
            f"recorded {d.recorded!r}, replayed {d.replayed!r}"
        )
    )


def test_recorded_flight_replays_bit_for_bit():
    # GIVEN the recorded lockstep flight WHEN its frames go through the cores again
    result = replay_run(RUN)
    # THEN every surface command equals the recorded one to the last bit
    assert result.compared == 500, result.compared
    assert result.identical, _describe(result)


def test_a_one_bit_change_of_a_gain_is_detected_and_located():
    # GIVEN the roll-axis k2 raised by one bit of its float32 value (the resolution at
    # which the parameter protocol exchanges gains)
    assert json.loads((RUN / "run.json").read_text())["controller"] == "tsmc"
    bumped = float(np.nextafter(np.float32(5.0), np.float32(6.0)))
    # WHEN the flight is replayed with it
    result = replay_run(RUN, {"control.tsmc.k2": [bumped, 5.0, 5.0]})
    # THEN the replay diverges, and says where
    assert result.divergence is not None
    assert result.divergence.channel in CHANNELS
    assert 0 <= result.divergence.time_us <= 2_000_000
    assert result.divergence.recorded != result.divergence.replayed


def test_a_log_cut_mid_frame_replays_up_to_the_break(tmp_path):
    # GIVEN a copy of the run whose plant log ends in the middle of a record (a crash)
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    log = run / "plant_link.tlog"
    data = log.read_bytes()
    cut = len(data) // 2 + 5
    log.write_bytes(data[:cut])
    # WHEN it is replayed
    result = replay_run(run)
    # THEN the frames before the break replay identically and the break is reported
    plant_report = result.reports[0]
    assert plant_report.truncated_at is not None and plant_report.truncated_at <= cut
    assert "truncated" in plant_report.summary()
    assert 100 < result.compared < 500
    assert result.divergence is None, _describe(result)


def test_replay_cli_exits_non_zero_and_names_the_divergence(tmp_path, capsys):
    # GIVEN a copy of the run whose recorded config has a different gain
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    cfg = run / "configs" / "autopilot.toml"
    text = cfg.read_text()
    assert "k2 = [5.0, 5.0, 5.0]" in text
    cfg.write_text(text.replace("k2 = [5.0, 5.0, 5.0]", "k2 = [5.0, 5.5, 5.0]", 1))
    # WHEN f16-gcs replay runs on it, and on the untouched run
    changed = gcs_main(["replay", str(run)])
    err = capsys.readouterr().err
    same = gcs_main(["replay", str(RUN)])
    # THEN the changed one fails with the time and channel of the first divergence
    assert changed == 1
    assert "diverges at t =" in err and "channel" in err
    assert same == 0


def test_a_run_recorded_before_a_new_config_key_names_it(tmp_path, capsys):
    # GIVEN a copy of the run whose recorded config lacks a key this version requires
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    cfg = run / "configs" / "autopilot.toml"
    lines = cfg.read_text().splitlines(keepends=True)
    kept = [ln for ln in lines if not ln.startswith("rate_anti_windup_margin")]
    assert len(kept) == len(lines) - 1
    cfg.write_text("".join(kept))
    # WHEN f16-gcs replay runs on it
    code = gcs_main(["replay", str(run)])
    # THEN it stops (exit 1, bad input) with the file and the dotted key named
    err = capsys.readouterr().err
    assert code == 1
    assert "autopilot.toml" in err and "control.tsmc.rate_anti_windup_margin" in err


def test_what_if_replay_is_marked_open_loop(tmp_path, capsys):
    # GIVEN the recorded run WHEN replayed with a different k2
    out = tmp_path / "diff.json"
    code = gcs_main(
        ["replay", str(RUN), "--set", "control.tsmc.k2=[6.0, 6.0, 6.0]", "--json", str(out)]
    )
    report = json.loads(out.read_text())
    # THEN the report says it is open loop and the commands changed
    assert code == 0
    assert "OPEN LOOP" in capsys.readouterr().out
    assert "OPEN LOOP" in report["open_loop"]
    assert report["elevator"]["max_abs_diff_deg"] > 0.0
    assert report["frames"] == 500


def test_the_logs_are_standard_tlogs():
    # GIVEN the plant-link log WHEN read as 8-byte stamp + MAVLink 2 frame records
    data = (RUN / "plant_link.tlog").read_bytes()
    (first_stamp,) = struct.unpack(">Q", data[:8])
    # THEN the first record is a MAVLink 2 frame stamped with simulated time
    assert data[8] == 0xFD
    assert first_stamp < 10_000_000
    from autopilot.mavlink import codec

    kinds = {m.get_type() for _, m in read_tlog(RUN / "plant_link.tlog", codec.load_dialect())}
    assert {"HIL_SENSOR", "HIL_STATE_QUATERNION", "HIL_ACTUATOR_CONTROLS"} <= kinds


@pytest.mark.parametrize("name", ["plant_link.tlog", "gcs_link.tlog", "flight.tlog"])
def test_recorded_logs_are_small(name):
    assert (RUN / name).stat().st_size < 400_000
