"""Rows: an error becomes a row, the store resumes from a partial folder, the adapter
flies what f16-sitl offline flies."""

import json
from pathlib import Path

from gcs_tools.campaign import runner
from gcs_tools.campaign.cli import parameters
from gcs_tools.campaign.flight import fly_sample
from gcs_tools.campaign.sampling import make_sample, plan_samples
from gcs_tools.campaign.spec import load_spec
from gcs_tools.campaign.store import ResultStore, read_rows
from gcs_tools.sitl import main as sitl_main


def _fake_row(spec, sample):
    raw = {"row": sample["row"], "metrics": None, "error": "X: y", "worker": "w", "task_s": 0}
    return runner.build_row(spec, sample, raw, "test")


def test_a_run_that_raises_becomes_an_error_row(spec_file):
    # GIVEN a sample whose plant override names no key
    spec = load_spec(spec_file)
    bad = make_sample(spec, "tsmc", {"plant.uncertainty.no_such_key": 1.0}, 0, 0, "sample")
    # WHEN a worker flies it with a good one THEN the bad one is an error row, the good one flies
    good = make_sample(spec, "tsmc", {}, 1, 1, "sample")
    raws = runner.fly_batch([bad, good])
    rows = [runner.build_row(spec, s, r, "test") for s, r in zip((bad, good), raws, strict=True)]
    assert rows[0]["status"] == "error" and "no_such_key" in rows[0]["error"]
    assert rows[0]["passed"] is False and rows[0]["e1_rms_deg.alpha"] is None
    assert rows[1]["status"] == "pass" and rows[1]["error"] is None


def test_the_store_resumes_from_a_partial_folder_without_duplicates(tmp_path, spec_file):
    # GIVEN a folder with two parts written, a duplicate row and a torn temporary file
    spec = load_spec(spec_file)
    samples = plan_samples(spec)
    store = ResultStore(tmp_path, parameters(spec), flush_every=1)
    store.add([_fake_row(spec, samples[0])])
    store.add([_fake_row(spec, samples[1]), _fake_row(spec, samples[0])])
    (tmp_path / "parts" / "part-000009.tmp").write_bytes(b"torn")
    # WHEN it is opened again (a resume)
    again = ResultStore(tmp_path, parameters(spec))
    # THEN rows 0 and 1 are finished once each and the rest are to fly
    assert sorted(again.rows) == [0, 1]
    assert [again.has(s["row"]) for s in samples] == [True, True, False, False]
    again.add([_fake_row(spec, s) for s in samples])
    final = again.finish()
    assert final.name == "results.parquet"
    assert sorted(read_rows(tmp_path)) == [0, 1, 2, 3]


def test_the_adapter_flies_what_offline_flies(tmp_path, spec_file):
    # GIVEN a 2 s copy of the paper scenario (its last step moved inside the 2 s)
    scenario = Path(__file__).resolve().parents[3] / "configs" / "scenarios" / "paper.toml"
    short = tmp_path / "short.toml"
    text = scenario.read_text().replace("duration_s = 20.0", "duration_s = 2.0")
    short.write_text(text.replace("start_s = 10.0", "start_s = 1.5"))
    out = tmp_path / "offline.json"
    # WHEN f16-sitl offline and the campaign adapter fly it
    rc = sitl_main(
        ["offline", "--scenario", str(short), "--uncertainty", "on", "--quiet", "--json", str(out)]
    )
    sample = make_sample(load_spec(spec_file), "tsmc", {}, 0, 0, "sample")
    sample.update(scenario=str(short), params={})
    mine = fly_sample(sample)
    # THEN every metric but the wall time is the same to the last digit
    theirs = json.loads(out.read_text())
    assert rc == 0
    mine.pop("wall_s"), theirs.pop("wall_s")
    assert json.loads(json.dumps(mine)) == theirs


def test_an_autopilot_gain_dimension_flies_what_offline_flies_with_set(tmp_path, spec_file):
    # GIVEN the 2 s paper copy and an autopilot gain as a sampled value (k2 of the TSMC)
    scenario = Path(__file__).resolve().parents[3] / "configs" / "scenarios" / "paper.toml"
    short = tmp_path / "short.toml"
    text = scenario.read_text().replace("duration_s = 20.0", "duration_s = 2.0")
    short.write_text(text.replace("start_s = 10.0", "start_s = 1.5"))
    out = tmp_path / "offline.json"
    # WHEN the adapter flies it and f16-sitl offline flies it with the same --set
    rc = sitl_main(
        [
            "offline",
            "--scenario",
            str(short),
            "--uncertainty",
            "on",
            "--quiet",
            "--json",
            str(out),
            "--set",
            "control.tsmc.k2=[6.0,6.0,6.0]",
        ]
    )
    sample = make_sample(
        load_spec(spec_file), "tsmc", {"autopilot.control.tsmc.k2": 6.0}, 0, 0, "sample"
    )
    sample.update(scenario=str(short))
    mine = fly_sample(sample)
    # THEN no error, and every metric but the wall time is the same to the last digit
    theirs = json.loads(out.read_text())
    assert rc == 0
    mine.pop("wall_s"), theirs.pop("wall_s")
    assert json.loads(json.dumps(mine)) == theirs
