"""A campaign on a real Dask cluster on loopback: a worker killed mid-campaign, the campaign
command killed with SIGKILL and resumed; every row once, each re-flown to the last digit."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from gcs_tools.campaign.flight import METRIC_COLUMNS, fly_sample
from gcs_tools.campaign.store import read_rows

pytestmark = [pytest.mark.integration, pytest.mark.slow]

SPEC = """
name = "cluster"
kind = "sample"

[base]
scenario = "paper"
controllers = ["tsmc", "baseline"]
feedback = "truth"
uncertainty = "on"

[fixed]
"scenario.duration_s" = 3.0

[sampling]
method = "sobol"
n = 8
seed = 2

[[dimension]]
name = "plant.uncertainty.coefficient_amplitude"
low = 0.0
high = 0.8
units = "-"

[[dimension]]
name = "plant.uncertainty.disturbance_amplitude_nm[1]"
low = 0.0
high = 24000.0
units = "N m"

[pass]
e1_rms_deg = [1.0, 1.0, 3.0]
"""
N_ROWS = 16
BIN = Path(sys.executable).parent


def _wait(what: str, ready: Callable[[], bool], timeout_s: float = 180.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not ready():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _start(args: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(
        args, stdout=log.open("wb"), stderr=subprocess.STDOUT, start_new_session=True
    )


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A ``dask scheduler`` and two ``dask worker`` processes (no nanny) on 127.0.0.1."""
    file = tmp_path / "scheduler.json"
    procs = [
        _start(
            [
                str(BIN / "dask"),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(file),
            ],
            tmp_path / "scheduler.log",
        )
    ]
    try:
        _wait("the scheduler file", lambda: file.is_file() and file.stat().st_size > 0)
        address = json.loads(file.read_text())["address"]
        for k in range(2):
            procs.append(
                _start(
                    [
                        str(BIN / "dask"),
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--no-nanny",
                        "--no-dashboard",
                        "--host",
                        "127.0.0.1",
                        "--name",
                        f"w{k}",
                    ],
                    tmp_path / f"worker{k}.log",
                )
            )
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        yield address, procs
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


def _campaign(spec: Path, out: Path, address: str, *extra: str) -> list[str]:
    return [
        str(BIN / "f16-sitl"),
        "campaign",
        str(spec),
        "--out",
        str(out),
        "--scheduler",
        address,
        "--batch",
        "1",
        "--quiet",
        *extra,
    ]


def _check_table(out: Path, n_rows: int = N_ROWS) -> list[dict]:
    table = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["row"] for r in table] == list(range(n_rows))  # every row, exactly once
    assert all(r["status"] in ("pass", "fail") for r in table), [r["error"] for r in table]
    parts = [
        r["row"]
        for p in sorted((out / "parts").glob("*.parquet"))
        for r in pq.read_table(p).to_pylist()
    ]
    assert sorted(parts) == list(range(n_rows))  # written once, none counted twice
    return table


def _same_as_reflight(row: dict) -> None:
    again = fly_sample(json.loads(row["sample_json"]))
    flat = {c: row[c] for c in METRIC_COLUMNS if row[c] is not None}
    for column, value in flat.items():
        group, _, axis = column.partition(".")
        mine = again[group][axis] if axis else again[group]
        assert mine == value, (row["row"], column)


def test_a_killed_worker_loses_no_row_and_counts_none_twice(cluster, tmp_path):
    # GIVEN a scheduler, two workers and a 16-run campaign submitted to them
    address, procs = cluster
    spec, out = tmp_path / "cluster.toml", tmp_path / "campaign"
    spec.write_text(SPEC)
    campaign = subprocess.Popen(
        _campaign(spec, out, address),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    # WHEN the first worker is killed while it flies a run
    from distributed import Client

    with Client(address, timeout=60) as client:
        victim = next(a for a, w in client.scheduler_info()["workers"].items() if w["name"] == "w0")
        _wait("a run on w0", lambda: bool(client.processing().get(victim)))
        procs[1].send_signal(signal.SIGKILL)
    _, err = campaign.communicate(timeout=600)
    # THEN the campaign completes on the other worker with every row exactly once
    assert campaign.returncode == 0, err.decode()
    table = _check_table(out)
    # AND each row's metrics are those of flying its sample again, to the last digit
    for row in table:
        _same_as_reflight(row)
    # AND f16-sitl offline --from-campaign prints the same metrics
    reflown = tmp_path / "row5.json"
    subprocess.run(
        [
            str(BIN / "f16-sitl"),
            "offline",
            "--from-campaign",
            str(out),
            "--row",
            "5",
            "--json",
            str(reflown),
        ],
        check=True,
        capture_output=True,
    )
    metrics = json.loads(reflown.read_text())
    assert metrics["e1_rms_deg"]["alpha"] == table[5]["e1_rms_deg.alpha"]
    assert metrics["iadu_deg"]["rudder"] == table[5]["iadu_deg.rudder"]


def test_resume_after_kill_9_completes_the_table(cluster, tmp_path):
    # GIVEN a campaign command killed with SIGKILL after its first rows were written
    address, _ = cluster
    spec, out = tmp_path / "cluster.toml", tmp_path / "campaign"
    spec.write_text(SPEC.replace("n = 8", "n = 16"))
    first = subprocess.Popen(
        _campaign(spec, out, address),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    _wait("the first part file", lambda: any((out / "parts").glob("part-*.parquet")))
    first.send_signal(signal.SIGKILL)
    first.wait(timeout=30)
    done_before = read_rows(out)
    assert 0 < len(done_before) < 2 * N_ROWS
    # WHEN it is resumed
    subprocess.run(_campaign(spec, out, address, "--resume"), check=True, capture_output=True)
    # THEN the table has every row once, and the rows finished before were kept, not reflown
    table = _check_table(out, 2 * N_ROWS)
    for row in table:
        if row["row"] in done_before:
            assert row["wall_s"] == done_before[row["row"]]["wall_s"]
