"""``f16-sitl run --rerun``: the telemetry the ground station receives reaches a Rerun sink.

The sink is Rerun's own gRPC server (the ``rerun`` binary that ships with rerun-sdk,
``--save FILE``: no window), on an ephemeral loopback port read from its ready line. A
short lockstep run streams to it; the stream saved is then read back and compared with
the run folder: the recording's entity paths, and one sample per telemetry message the
ground station logged in ``gcs.tlog``.
"""

from __future__ import annotations

import io
import json
import os
import re
import select
import signal
import socket
import subprocess
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from sitl_helpers import LINK_TIMEOUT_S, sigint_as_at_a_terminal
from sitl_runs import SHORT_SCENARIO, f16_sitl

from gcs_tools import gcs
from gcs_tools.link import is_from_vehicle, load_vehicle_dialect
from gcs_tools.replay.flight_series import load_flight_series
from gcs_tools.replay.log_reader import ReadReport, read_tlog
from gcs_tools.report.live_view import CLOSE_TIMEOUT_S, open_live_view
from gcs_tools.report.rerun_log import TIMELINE, write_rrd

TELEMETRY = ("ATTITUDE", "AOA_SSA", "F16_CONTROLLER_STATUS")
#: Recorded channels the ground-station link does not carry (truth, actual surfaces, the 3-D).
PLANT_LINK_ONLY = re.compile(r"^/(state|error/e1|surface/actual)/|^/aircraft$|^/trail$")
CLOSING = re.compile(
    r"live view: (\d+) of (\d+) telemetry messages sent to (\S+), (\d+) dropped$", re.M
)


def _rerun_binary() -> str:
    import rerun_cli

    return str(Path(rerun_cli.__file__).parent / "rerun")


def _read_rrd(path: Path) -> dict[str, list[tuple[float, float]]]:
    """(sim time s, value) rows of every temporal scalar entity; row count of the others."""
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    with warnings.catch_warnings():  # a streamed file has no footer
        warnings.simplefilter("ignore")
        for chunk in RrdReader(path).stream():
            if chunk.is_static:
                continue
            batch = chunk.to_record_batch()
            times = batch.column(TIMELINE).cast("int64").to_numpy() * 1e-9
            rows = out.setdefault(chunk.entity_path, [])
            if "Scalars:scalars" in batch.schema.names:
                values = np.array(batch.column("Scalars:scalars").to_pylist(), float)[:, 0]
                rows.extend(zip(times.tolist(), values.tolist(), strict=True))
            else:
                rows.extend((t, np.nan) for t in times.tolist())
    return out


def _recording_ids(path: Path) -> set[str]:
    """The recording ids an ``.rrd`` holds."""
    from rerun.chunk import RrdReader

    with warnings.catch_warnings():  # a streamed file has no footer
        warnings.simplefilter("ignore")
        return {entry.recording_id for entry in RrdReader(path).recordings()}


@pytest.fixture
def rerun_sink(tmp_path):
    """A headless Rerun gRPC server saving what it receives; yields (url, stop -> file)."""
    path = tmp_path / "live.rrd"
    sink = subprocess.Popen(
        [_rerun_binary(), "--save", str(path), "--port", "0", "--bind", "127.0.0.1"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**os.environ, "RERUN_TELEMETRY_ENABLED": "0"},
        preexec_fn=sigint_as_at_a_terminal,
    )
    try:
        deadline, text, port = time.monotonic() + LINK_TIMEOUT_S, "", None
        while port is None:  # its ready line names the port
            ready, _, _ = select.select([sink.stderr], [], [], deadline - time.monotonic())
            assert ready, f"the Rerun sink did not start: {text}"
            data = os.read(sink.stderr.fileno(), 65536)
            assert data, f"the Rerun sink exited with code {sink.wait()}: {text}"
            text += data.decode(errors="replace")
            found = re.search(r"Listening for gRPC connections on 127\.0\.0\.1:(\d+)", text)
            port = None if found is None else int(found.group(1))

        def stop() -> Path:
            sink.send_signal(signal.SIGINT)  # it closes the file and exits
            sink.wait(LINK_TIMEOUT_S)
            return path

        yield f"rerun+http://127.0.0.1:{port}/proxy", stop
    finally:
        if sink.poll() is None:
            sink.kill()
            sink.wait()
        sink.stderr.close()


def _telemetry_received(tlog: Path) -> Counter:
    """Telemetry messages of the vehicle a ground station received (its .tlog)."""
    report = ReadReport(tlog)
    return Counter(
        msg.get_type()
        for _, msg in read_tlog(report.path, load_vehicle_dialect(), report)
        if msg.get_type() in TELEMETRY and is_from_vehicle(msg)
    )


def test_a_lockstep_run_streams_its_ground_station_telemetry_live(tmp_path, rerun_sink):
    # GIVEN a Rerun sink listening on loopback
    url, stop = rerun_sink
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_SCENARIO)
    out = tmp_path / "run"
    # WHEN a short lockstep run streams to it
    proc = f16_sitl("run", "--scenario", scenario, "--seed", "1", "--out", out, "--rerun", url)
    stop_path = stop()
    live = _read_rrd(stop_path)
    # THEN every telemetry message the ground station received was sent, none dropped
    (closing,) = CLOSING.findall(proc.stderr)
    sent, queued, where, dropped = int(closing[0]), int(closing[1]), closing[2], int(closing[3])
    received = _telemetry_received(out / "gcs.tlog")
    assert where == url
    assert (sent, dropped) == (queued, 0)
    assert queued == sum(received.values()) > 0
    # AND the stream holds one sample per message, under the recording's entity paths
    assert len(live["/status/mode"]) == received["F16_CONTROLLER_STATUS"] > 10
    assert len(live["/estimate/phi"]) == received["ATTITUDE"]
    assert len(live["/estimate/alpha"]) == received["AOA_SSA"]
    recorded_path = write_rrd(load_flight_series(out), tmp_path / "recorded.rrd", "recorded")
    recorded = _read_rrd(recorded_path)
    assert set(live) == {e for e in recorded if not PLANT_LINK_ONLY.match(e)}
    # AND a sample equals the recording's at the same simulated time (the same status)
    for entity in ("/controller/s/p", "/command/y_c/alpha", "/estimate/theta"):
        recorded_at = dict(recorded[entity])
        shared = [(t, v) for t, v in live[entity] if t in recorded_at]
        assert len(shared) > 10, entity
        for t, v in shared:
            assert v == recorded_at[t], (entity, t)
    assert json.loads((out / "metrics.json").read_text())["sim_s"] > 2.9
    # AND the live stream is the recording `f16-gcs report` writes of the run: the same id
    assert gcs.main(["report", str(out), "--out", str(tmp_path / "report")]) == 0
    (reported,) = (tmp_path / "report" / "recordings").glob("*.rrd")
    assert _recording_ids(stop_path) == _recording_ids(reported), (stop_path, reported)


def test_with_no_viewer_listening_the_run_says_so_once_and_flies(tmp_path):
    # GIVEN a loopback port where nothing listens (bound, so nothing else takes it)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        url = f"rerun+http://127.0.0.1:{sock.getsockname()[1]}/proxy"
        scenario = tmp_path / "short.toml"
        scenario.write_text(SHORT_SCENARIO)
        out = tmp_path / "run"
        # WHEN a short run is asked to stream there
        proc = f16_sitl(
            "run", "--scenario", scenario, "--seed", "1", "--out", out, "--quiet", "--rerun", url
        )
    # THEN it exits 0 (f16_sitl fails otherwise) with its run folder, after one line
    lines = [line for line in proc.stderr.splitlines() if "live view" in line]
    assert lines == [
        f"live view: no Rerun viewer at {url} (Connection refused); flying on without it"
    ]
    assert json.loads((out / "metrics.json").read_text())["sim_s"] > 2.9
    assert (out / "gcs.tlog").stat().st_size > 0


def test_the_monitor_streams_what_it_receives(tmp_path, rerun_sink, sitl_pair, capsys):
    # GIVEN a lockstep pair flying, and a Rerun sink
    url, stop = rerun_sink
    pair = sitl_pair(link=False)
    tlog = tmp_path / "monitor.tlog"
    # WHEN f16-gcs monitor watches it until the first controller status, streaming live
    code = gcs.main(
        [
            "monitor",
            "--port",
            str(pair.gcs_address[1]),
            "--signing-key",
            str(pair.key_file),
            "--timeout-s",
            str(LINK_TIMEOUT_S),
            "--tlog",
            str(tlog),
            "--once",
            "--rerun",
            url,
        ]
    )
    live = _read_rrd(stop())
    # THEN every telemetry message it received reached the sink, under the recording's paths
    assert code == 0
    (closing,) = CLOSING.findall(capsys.readouterr().err)
    received = _telemetry_received(tlog)
    assert (int(closing[0]), int(closing[1]), int(closing[3])) == (sum(received.values()),) * 2 + (
        0,
    )
    assert len(live["/status/mode"]) == received["F16_CONTROLLER_STATUS"] >= 1
    assert len(live["/estimate/phi"]) == received["ATTITUDE"]


def _attitudes(steps: range) -> list:
    """ATTITUDE of each 4-ms step, as a ground station receives it from the vehicle."""
    d = load_vehicle_dialect()
    tx, rx = d.MAVLink(None, srcSystem=1, srcComponent=1), d.MAVLink(None)
    msgs = (d.MAVLink_attitude_message(4 * k, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0) for k in steps)
    return [rx.parse_buffer(m.pack(tx))[0] for m in msgs]


def test_a_viewer_lost_mid_stream_is_said_at_the_end_and_nothing_waits(rerun_sink):
    # GIVEN a live view streaming to a sink
    url, stop = rerun_sink
    out = io.StringIO()
    view = open_live_view(url, "lost viewer", out=out)
    assert view is not None
    for msg in _attitudes(range(100)):
        view.on_message(msg)
    # WHEN the sink goes away and telemetry keeps coming
    stop()
    for msg in _attitudes(range(100, 1100)):
        view.on_message(msg)
    started = time.monotonic()
    counts = view.close()
    # THEN closing is bounded, every message was handed on, and the last line says it was lost
    assert time.monotonic() - started <= CLOSE_TIMEOUT_S + 1.0
    assert (counts.queued, counts.dropped) == (1100, 0)
    last = out.getvalue().splitlines()[-1]
    assert "telemetry messages sent to" in last and "the viewer was lost" in last
