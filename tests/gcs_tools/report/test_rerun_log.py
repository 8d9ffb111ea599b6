"""The Rerun recording reads back with every channel over the whole run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rerun.chunk import RrdReader

from gcs_tools.report.rerun_log import (
    TIMELINE,
    TRAIL_EVERY,
    quaternion_xyzw_from_euler,
    write_rrd,
)

AXES = ("alpha", "beta", "phi")
RATES = ("p", "q", "r")
SURFACES = ("elevator", "aileron", "rudder")
EXPECTED_SCALARS = (
    [f"/state/{n}" for n in (*AXES, "theta", "psi", *RATES, "airspeed", "altitude")]
    + [f"/command/target/{a}" for a in AXES]
    + [f"/command/y_c/{a}" for a in AXES]
    + [f"/error/e1/{a}" for a in AXES]
    + [f"/controller/s/{r}" for r in RATES]
    + [f"/controller/m1_hat/{a}" for a in AXES]
    + [f"/controller/m2_hat/{r}" for r in RATES]
    + [f"/surface/command/{s}" for s in SURFACES]
    + [f"/surface/actual/{s}" for s in SURFACES]
)


def _read(path):
    """Per entity: the timeline (s) and each data column of its temporal chunks."""
    out = {}
    for chunk in RrdReader(path).stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        entry = out.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if name == "rerun.controls.RowId":
                continue
            column = batch.column(name)
            if name == TIMELINE:
                values = column.cast("int64").to_numpy() * 1e-9
            else:  # one row per time: (rows, width), a scalar's width is 1
                values = np.array(column.to_pylist(), dtype=float).reshape(len(column), -1)
                values = values[:, 0] if values.shape[1] == 1 else values
            entry.setdefault(name, []).append(values)
    return {e: {k: np.concatenate(v) for k, v in cols.items()} for e, cols in out.items()}


@pytest.fixture(scope="module")
def recording(series_factory, tmp_path_factory):
    series = series_factory()
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    write_rrd(series, path, "synthetic run")
    return series, _read(path), path


def test_every_channel_covers_the_whole_run(recording):
    series, data, _ = recording
    n = len(series.time_s)
    for entity in [*EXPECTED_SCALARS, "/aircraft"]:
        assert entity in data, entity
        t = data[entity][TIMELINE]
        assert len(t) == n, entity
        assert t[0] == pytest.approx(series.time_s[0], abs=1e-9)
        assert t[-1] == pytest.approx(series.time_s[-1], abs=1e-9)


def test_scalars_hold_the_series_in_display_units(recording):
    series, data, _ = recording
    scalars = "Scalars:scalars"
    np.testing.assert_allclose(data["/state/alpha"][scalars], np.degrees(series.truth[:, 0]))
    np.testing.assert_allclose(data["/state/altitude"][scalars], series.truth[:, 9])
    np.testing.assert_allclose(data["/command/y_c/phi"][scalars], np.degrees(series.y_c_rad[:, 2]))
    np.testing.assert_allclose(data["/error/e1/beta"][scalars], np.degrees(series.e1_rad[:, 1]))
    np.testing.assert_allclose(
        data["/controller/s/p"][scalars], np.degrees(series.status["s"][:, 0])
    )
    np.testing.assert_allclose(
        data["/controller/m2_hat/p"][scalars], np.degrees(series.status["m2_hat"][:, 0])
    )
    np.testing.assert_allclose(
        data["/surface/command/elevator"][scalars], np.degrees(series.command_rad[:, 0])
    )
    np.testing.assert_allclose(
        data["/surface/actual/rudder"][scalars], np.degrees(series.surface_rad[:, 2])
    )


def test_aircraft_pose_is_the_placeholder_position_and_euler_quaternion(recording):
    series, data, _ = recording
    pose = data["/aircraft"]
    translation = pose["Transform3D:translation"]
    np.testing.assert_allclose(translation[:, 2], -series.truth[:, 9])
    np.testing.assert_allclose(translation[:, :2], 0.0)
    quat = pose["Transform3D:quaternion"]
    expected = quaternion_xyzw_from_euler(*series.truth[:, 2:5].T)
    np.testing.assert_allclose(quat, expected, atol=1e-6)  # stored as float32


def test_a_5000_step_run_is_one_recording_of_the_project(recording):
    # (its write time is measured by benchmarks/rerun_write.py, not here)
    series, _, path = recording
    assert len(series.time_s) == 5000
    (store,) = RrdReader(path).recordings()
    assert store.application_id == "f16_sitl"


def test_quaternion_of_known_rotations():
    zero = quaternion_xyzw_from_euler(np.zeros(1), np.zeros(1), np.zeros(1))
    np.testing.assert_allclose(zero, [[0, 0, 0, 1]])
    half = math.sqrt(0.5)
    yaw = quaternion_xyzw_from_euler(np.zeros(1), np.zeros(1), np.full(1, math.pi / 2))
    np.testing.assert_allclose(yaw, [[0, 0, half, half]], atol=1e-15)
    roll = quaternion_xyzw_from_euler(np.full(1, math.pi / 2), np.zeros(1), np.zeros(1))
    np.testing.assert_allclose(roll, [[half, 0, 0, half]], atol=1e-15)
    q = quaternion_xyzw_from_euler(np.array([0.3]), np.array([-0.2]), np.array([1.1]))
    assert np.linalg.norm(q) == pytest.approx(1.0)


def test_given_positions_are_logged(series_factory, tmp_path):
    series = series_factory(n=50)
    positions = np.column_stack([np.arange(50.0), 2 * np.arange(50.0), -np.full(50, 4e3)])
    path = write_rrd(series, tmp_path / "sub" / "p.rrd", "with positions", positions)
    translation = _read(path)["/aircraft"]["Transform3D:translation"]
    np.testing.assert_allclose(translation, positions)


def _blueprint_rows(path):
    """(entity, column, values) of the recording's blueprint store, read back from the file."""
    (bp,) = RrdReader(path).blueprints()
    rows = []
    for chunk in RrdReader(path).stream(store=bp):
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.endswith(("display_name", "ViewContents:query")):
                rows.append((chunk.entity_path, name, batch.column(name).to_pylist()))
    return rows


def test_the_recording_carries_its_layout_and_names_each_line_by_role(recording):
    _, _, path = recording
    rows = _blueprint_rows(path)
    names = {v[0][0] for _, c, v in rows if c.endswith("display_name") and v and v[0]}
    # one plot per axis, one per surface, the errors, the mode, the aircraft
    for title in ("alpha (deg)", "beta (deg)", "phi (deg)", "rudder (deg)", "e1 (deg)", "aircraft"):
        assert title in names, names
    # the beta plot overlays the target, y_c, truth and EKF
    contents = [v[0] for _, c, v in rows if c.endswith("ViewContents:query") and v and v[0]]
    beta = ["/command/target/beta", "/command/y_c/beta", "/state/beta", "/estimate/beta"]
    assert beta in [list(q) for q in contents], contents
    # each line is named by its role and unit, with its role's colour
    styles = {}
    for chunk in RrdReader(path).stream():
        if chunk.is_static and chunk.entity_path.startswith(("/state/", "/estimate/", "/command/")):
            batch = chunk.to_record_batch()
            if "SeriesLines:names" in batch.schema.names:
                styles[chunk.entity_path] = batch.column("SeriesLines:names").to_pylist()[0][0]
    assert styles["/state/beta"] == "truth beta (deg)"
    assert styles["/estimate/beta"] == "EKF beta (deg)"
    assert styles["/command/y_c/beta"] == "y_c beta (deg)"
    assert styles["/command/target/beta"] == "target beta (deg)"


def test_the_trail_grows_with_time_and_the_camera_follows_a_recognisable_aircraft(
    series_factory, tmp_path
):
    # GIVEN a run's positions WHEN recorded THEN the trail has a point every TRAIL_EVERY
    # steps at that step's time (the 3-D view shows those up to the cursor), where it was
    series = series_factory(n=50)
    positions = np.column_stack([np.arange(50.0), np.zeros(50), -np.full(50, 4e3)])
    path = write_rrd(series, tmp_path / "t.rrd", "trail", positions)
    trail = _read(path)["/trail"]
    np.testing.assert_allclose(trail[TIMELINE], series.time_s[::TRAIL_EVERY], atol=1e-9)
    np.testing.assert_allclose(trail["Points3D:positions"], positions[::TRAIL_EVERY])
    # AND the aircraft is five boxes, the red nose ahead of everything else, the fin above
    boxes = {}
    for chunk in RrdReader(path).stream():
        if chunk.is_static and chunk.entity_path == "/aircraft/body":
            batch = chunk.to_record_batch()
            boxes = {n: batch.column(n).to_pylist()[0] for n in batch.schema.names}
    centres = np.array(boxes["Boxes3D:centers"])
    assert len(centres) == 5
    nose = int(np.argmax(centres[:, 0]))
    assert boxes["Boxes3D:colors"][nose] == 0xDC2828FF  # (220, 40, 40), opaque
    assert centres[:, 2].min() < 0.0  # the fin (up is -z in body FRD)
    # AND the 3-D view's camera tracks the aircraft, over a visible grid
    tracked, grid = [], []
    (bp,) = RrdReader(path).blueprints()
    for chunk in RrdReader(path).stream(store=bp):
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.endswith("tracking_entity"):
                tracked += batch.column(name).to_pylist()
            elif name.startswith("LineGrid3D") and name.endswith("visible"):
                grid += batch.column(name).to_pylist()
    assert tracked == [["/aircraft"]] and grid == [[True]], (tracked, grid)
