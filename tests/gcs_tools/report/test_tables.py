"""The metrics table: settling and saturation on hand-computed cases, Markdown == JSON."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from gcs_tools.metrics import tracking_metrics
from gcs_tools.report.tables import (
    AXIS_COLUMNS,
    MD_DECIMALS,
    SURFACE_COLUMNS,
    metrics_table,
    saturation_times,
    settling_times,
    step_indices,
    write_table,
)

DT = 0.01


def _step_case():
    """10 s at 100 Hz; alpha steps 0 -> 10 deg at 1 s and back to 0 at 6 s."""
    t = np.arange(1000) * DT
    target = np.zeros((1000, 3))
    target[100:600, 0] = math.radians(10.0)
    e1 = np.zeros((1000, 3))
    e1[100:250, 0] = math.radians(1.0)  # outside the 0.2 deg band (2 % of 10 deg)
    e1[250:300, 0] = math.radians(0.15)  # inside
    e1[300, 0] = math.radians(0.3)  # the last time alpha leaves the band
    e1[600:, 0] = math.radians(0.19)  # step 2: inside its 0.2 deg band throughout
    e1[100:120, 1] = math.radians(0.05)  # beta (no step): floor band 0.1 deg, inside
    e1[999, 1] = math.radians(0.15)  # ... but outside at the run's last sample
    e1[100:400, 2] = math.radians(0.5)  # phi (no step): leaves 0.1 deg up to t = 3.99
    return t, target, e1


def test_steps_are_found_where_the_target_changes():
    _, target, _ = _step_case()
    np.testing.assert_array_equal(step_indices(target), [100, 600])


def test_settling_time_is_the_last_exit_from_the_band_after_each_step():
    # GIVEN the hand-built errors WHEN settling times are computed
    t, target, e1 = _step_case()
    by = {(s.step_time_s, s.axis): s for s in settling_times(t, target, e1)}
    # THEN alpha settles at the sample after t = 3.00 s: 3.01 - 1.00 s
    assert by[(1.0, "alpha")].settling_time_s == pytest.approx(2.01, abs=1e-9)
    assert by[(1.0, "alpha")].band_rad == pytest.approx(math.radians(0.2))
    assert by[(1.0, "alpha")].step_size_rad == pytest.approx(math.radians(10.0))
    # AND it never leaves the band after the second step
    assert by[(6.0, "alpha")].settling_time_s == 0.0
    assert by[(6.0, "alpha")].step_size_rad == pytest.approx(math.radians(-10.0))
    # AND beta uses the 0.1 deg floor: inside after step 1, outside at the end of step 2
    assert by[(1.0, "beta")].settling_time_s == 0.0
    assert by[(1.0, "beta")].band_rad == pytest.approx(math.radians(0.1))
    assert by[(6.0, "beta")].settling_time_s is None
    # AND phi leaves its band until t = 3.99 s: settled at 4.00 - 1.00 s
    assert by[(1.0, "phi")].settling_time_s == pytest.approx(3.0, abs=1e-9)
    assert by[(6.0, "phi")].settling_time_s == 0.0


def test_saturation_time_counts_samples_at_99_percent_of_the_limit():
    # GIVEN surfaces at, just above and just below 99 % of their limits
    t = np.arange(1000) * DT
    surf = np.zeros((1000, 3))
    surf[100:150, 0] = math.radians(25.0)  # 50 samples at the limit
    surf[200:230, 0] = math.radians(24.8)  # 99.2 %: counts
    surf[300:400, 0] = math.radians(24.7)  # 98.8 %: does not
    surf[500:510, 1] = math.radians(-21.5)  # the negative limit counts too
    surf[990:, 1] = math.radians(21.4)  # 99.5 %, to the last sample
    surf[:, 2] = math.radians(29.6)  # 98.7 %: never
    # WHEN THEN: (50 + 30) * 10 ms, (10 + 10) * 10 ms, 0
    sat = saturation_times(t, surf)
    assert sat["elevator"] == pytest.approx(0.8, abs=1e-9)
    assert sat["aileron"] == pytest.approx(0.2, abs=1e-9)
    assert sat["rudder"] == 0.0


def _parse_markdown(text):
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 4 or cells[0] in ("run", "") or set(cells[0]) <= {"-"}:
            continue
        rows[(cells[0], cells[2])] = cells[3:]
    return rows


def test_markdown_numbers_are_the_json_numbers(series_factory, tmp_path):
    # GIVEN two synthetic runs WHEN the table is written
    table = metrics_table(
        [
            (series_factory(), "run-a", "tsmc"),
            (series_factory(phase=0.5, e1_amp_rad=0.01), "run-b", "baseline"),
        ]
    )
    json_path, md_path = write_table(table, tmp_path)
    data = json.loads(json_path.read_text())
    rows = _parse_markdown(md_path.read_text())
    # THEN every number in the Markdown is the JSON's at MD_DECIMALS decimals
    number = re.compile(rf"^-?\d+\.\d{{{MD_DECIMALS}}}$")
    checked, missing = 0, 0
    for run in data["runs"]:
        for group, columns in (("axes", AXIS_COLUMNS), ("surfaces", SURFACE_COLUMNS)):
            for name, values in run[group].items():
                cells = rows[(run["label"], name)]
                assert len(cells) == len(columns)
                for col, cell in zip(columns, cells, strict=True):
                    if values[col] is None:
                        assert cell == "n/a"
                        missing += 1
                    else:
                        assert number.match(cell), cell
                        assert float(cell) == float(f"{values[col]:.{MD_DECIMALS}f}")
                    checked += 1
    assert checked == 2 * (3 * len(AXIS_COLUMNS) + 3 * len(SURFACE_COLUMNS))
    assert missing > 0  # run-b's large e1 never settles: null in JSON, n/a in Markdown


def test_table_reuses_the_run_metrics(series_factory):
    s = series_factory()
    base = tracking_metrics(
        s.time_s, s.e1_rad, s.command_rad, s.surface_rad, s.truth[:, 8], diverged=False
    )
    (run,) = metrics_table([(s, "run-a", "tsmc")])["runs"]
    for axis in ("alpha", "beta", "phi"):
        assert run["axes"][axis]["e1_rms_deg"] == base["e1_rms_deg"][axis]
        assert run["axes"][axis]["e1_peak_deg"] == base["e1_peak_deg"][axis]
        assert run["axes"][axis]["e1_ss_deg"] == base["e1_final_deg"][axis]
    assert run["surfaces"]["rudder"]["iadu_deg"] == base["iadu_deg"]["rudder"]
    # the synthetic e1 peaks at 0.0015 rad (0.086 deg): inside every band, settled at once
    assert [a["settling_time_s"] for a in run["axes"].values()] == [0.0, 0.0, 0.0]
    assert len(run["steps"]) == 2 * 3
