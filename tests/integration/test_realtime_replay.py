"""A clean real-time run reports like lockstep does and replays bit for bit.

In real time the plant ticks on the wall clock and the flight computer flies each frame as
it arrives, so which frames it flew depends on the machine's load; whatever it flew, replay
of its logs must reproduce every command it sent, and the metrics must come from the frames
it tracked (the first frames before the controller engages are no divergence).
"""

from __future__ import annotations

import json

import pytest
from sitl_runs import SHORT_SCENARIO, sitl_run

from gcs_tools.gcs import main as gcs_main
from gcs_tools.replay.replay import replay_run

pytestmark = pytest.mark.integration


def test_a_clean_real_time_run_exits_0_with_metrics_and_replays_bit_for_bit(tmp_path):
    # GIVEN the short scenario flown by the two processes in real time
    # (6 s with the step at 3 s, no uncertainty, as the paper scenario's default: in real
    # time the plant's clock runs from its start and the flight computer is armed, and its
    # EKF started from steady frames, a second or two later)
    scenario = tmp_path / "short.toml"
    scenario.write_text(
        SHORT_SCENARIO.replace("duration_s = 3.0", "duration_s = 6.0")
        .replace("start_s = 1.0", "start_s = 3.0")
        .replace("= true", "= false")
    )
    run = tmp_path / "rt"
    metrics = sitl_run(run, scenario, 1, "--realtime")  # fails the test on a non-zero exit
    # THEN it did not diverge and every tracking metric is a number
    assert metrics["mode"] == "realtime" and metrics["diverged"] is False
    for key in ("e1_rms_deg", "e1_final_deg", "e1_peak_deg"):
        assert all(isinstance(v, float) for v in metrics[key].values()), (key, metrics[key])
    assert json.loads((run / "run.json").read_text())["mode"] == "realtime"
    # AND replaying its logs reproduces every command it sent, to the last bit
    result = replay_run(run)
    assert result.compared > 100, result.compared
    assert result.identical, result.divergence
    # AND f16-gcs replay says so with exit 0
    assert gcs_main(["replay", str(run)]) == 0
