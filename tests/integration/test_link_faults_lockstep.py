"""Lockstep survives a faulty plant link bit for bit: ``f16-sitl run --link-faults``.

The plant resends a frame whose answer was lost, and the flight computer answers a repeated
frame from its cache, so loss, duplication and reordering change nothing but wall time.
"""

from __future__ import annotations

import json

import pytest
from sitl_runs import SHORT_SCENARIO, actuator_payloads, sitl_run

pytestmark = pytest.mark.integration

FAULTS = "drop=0.03,dup=0.03,reorder=0.03,seed=5"


def test_loss_duplication_and_reordering_leave_the_actuator_stream_identical(tmp_path):
    # GIVEN the short scenario flown cleanly and with faults on the plant link, same seed
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_SCENARIO)
    clean = tmp_path / "clean"
    faulty = tmp_path / "faulty"
    sitl_run(clean, scenario, 1)
    # WHEN the faulty run goes through the fault proxy
    sitl_run(faulty, scenario, 1, "--link-faults", FAULTS)
    # THEN the flight computer's answers are the same, frame for frame, bit for bit
    assert actuator_payloads(faulty) == actuator_payloads(clean)
    # AND the proxy really did drop, duplicate and reorder, and run.json records the spec
    counts = json.loads((faulty / "plant_link_faults.json").read_text())
    both = [counts["to_server"], counts["to_client"]]
    assert sum(c["dropped"] for c in both) > 0
    assert sum(c["duplicated"] for c in both) > 0
    assert sum(c["reordered"] for c in both) > 0
    run = json.loads((faulty / "run.json").read_text())
    assert run["link_faults"].startswith("drop=0.03,dup=0.03,reorder=0.03")
    assert json.loads((clean / "run.json").read_text())["link_faults"] is None
