"""write_report: roles from run.json, and every output for a set of run folders."""

from __future__ import annotations

import json

import pytest
from rerun.chunk import RrdReader

from gcs_tools.report import report as report_module
from gcs_tools.report.figures import FIGURE_KEYS, SPECTRUM_KEY
from gcs_tools.report.report import run_role, write_report


@pytest.mark.parametrize(
    "info, role",
    [
        (
            {
                "controller": "tsmc",
                "uncertainty": {"coefficient_scaling": False, "moment_disturbance": False},
            },
            "nominal",
        ),
        (
            {
                "controller": "tsmc",
                "uncertainty": {"coefficient_scaling": True, "moment_disturbance": False},
            },
            "tsmc",
        ),
        (
            {
                "controller": "baseline",
                "uncertainty": {"coefficient_scaling": True, "moment_disturbance": True},
            },
            "baseline",
        ),
        ({"controller": "backstepping", "uncertainty": True}, "baseline"),
        ({"controller": "baseline", "uncertainty": False}, "baseline_nominal"),
    ],
)
def test_role_from_run_json(info, role):
    assert run_role(info) == role


def test_unknown_controller_is_an_error():
    with pytest.raises(ValueError, match="unknown controller"):
        run_role({"controller": "pid", "uncertainty": False})


def _run_folder(root, name, controller, uncertain):
    folder = root / name
    folder.mkdir()
    (folder / "run.json").write_text(
        json.dumps(
            {
                "controller": controller,
                "scenario": "paper",
                "uncertainty": {"coefficient_scaling": uncertain, "moment_disturbance": uncertain},
            }
        )
    )
    return folder


@pytest.fixture()
def fake_series(series_factory, monkeypatch):
    phases = {"nom": 0.0, "tsmc": 0.4, "base": 0.8}
    made = {}

    def load(run_dir):
        made[run_dir.name] = series_factory(n=500, dt_s=0.04, phase=phases[run_dir.name])
        return made[run_dir.name]

    monkeypatch.setattr(report_module, "load_flight_series", load)
    return made


def _paper_folders(tmp_path):
    """The paper's three run folders: nominal TSMC, TSMC and the baseline with uncertainties."""
    return [
        _run_folder(tmp_path, "nom", "tsmc", False),
        _run_folder(tmp_path, "tsmc", "tsmc", True),
        _run_folder(tmp_path, "base", "baseline", True),
    ]


def test_write_report_writes_figures_tables_and_recordings(tmp_path, fake_series):
    # GIVEN the three run folders of the paper (logs replaced by synthetic series)
    dirs = _paper_folders(tmp_path)
    # WHEN the report is written
    result = write_report(dirs, tmp_path / "report")
    # THEN every figure, both tables and one recording per run exist
    assert [r.role for r in result.runs] == ["nominal", "tsmc", "baseline"]
    assert [r.label for r in result.runs] == ["TSMC", "TSMC (1)", "baseline (2)"]
    assert list(result.figures) == [*FIGURE_KEYS, SPECTRUM_KEY]
    assert all(p.exists() and p.suffix == ".png" for p in result.figures.values())
    assert result.skipped_figures == {} and result.notes == ()
    table = json.loads(result.table_json.read_text())
    assert [r["label"] for r in table["runs"]] == ["nom", "tsmc", "base"]
    assert "| tsmc | tsmc | alpha |" in result.table_md.read_text()
    assert sorted(result.recordings) == ["base", "compare", "nom", "tsmc"]
    assert all(p.stat().st_size > 0 for p in result.recordings.values())
    assert "10 figures, 0 skipped" in result.summary()


def test_several_runs_are_also_one_recording_overlaid_and_side_by_side(tmp_path, fake_series):
    # GIVEN the paper's three runs WHEN reported THEN compare.rrd is one recording holding
    # each run under its own prefix, every run's series there equal to its own recording's
    dirs = _paper_folders(tmp_path)
    result = write_report(dirs, tmp_path / "report")
    path = result.recordings["compare"]
    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    values = {}
    for chunk in reader.stream():
        if not chunk.is_static and chunk.entity_path.endswith("/state/beta"):
            values[chunk.entity_path] = chunk.to_record_batch().column("Scalars:scalars")
    assert set(values) == {"/nom/state/beta", "/tsmc/state/beta", "/base/state/beta"}
    for run in ("nom", "tsmc", "base"):
        own = [
            c.to_record_batch().column("Scalars:scalars")
            for c in RrdReader(result.recordings[run]).stream()
            if not c.is_static and c.entity_path == "/state/beta"
        ]
        assert values[f"/{run}/state/beta"].to_pylist() == own[0].to_pylist()
    # AND its layout overlays the three runs' beta with the first run's target
    (bp,) = reader.blueprints()
    queries = []
    for chunk in reader.stream(store=bp):
        batch = chunk.to_record_batch()
        for name in batch.schema.names:
            if name.endswith("ViewContents:query"):
                queries += [list(q) for q in batch.column(name).to_pylist() if q]
    overlay = [
        "/nom/command/target/beta",
        "/nom/state/beta",
        "/tsmc/state/beta",
        "/base/state/beta",
    ]
    assert overlay in queries, queries


def test_missing_roles_skip_their_figures_and_say_so(tmp_path, fake_series):
    result = write_report([_run_folder(tmp_path, "tsmc", "tsmc", True)], tmp_path / "out")
    assert list(result.figures) == [*FIGURE_KEYS[3:], SPECTRUM_KEY]
    assert set(result.skipped_figures) == set(FIGURE_KEYS[:3])
    assert result.notes == ("Figs. 4-9 drawn without a baseline run with uncertainties",)
    assert "skipped fig1_alpha" in result.summary()


def test_a_folder_without_run_json_is_named(tmp_path, fake_series):
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="run.json"):
        write_report([tmp_path / "empty"], tmp_path / "out")
