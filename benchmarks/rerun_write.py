"""Writing a run's Rerun recording: column batches against logging row by row, in one run.

``f16-gcs report`` writes each run's ``.rrd`` with :func:`gcs_tools.report.rerun_log.write_rrd`,
which sends every channel as one column batch (``send_columns``). The peer is what the
Rerun tutorials show: set the time and ``log`` one ``Scalars`` value per entity per row.
Both write the same scalar channels of the same series (the committed regression run, or
``--run`` a run folder) to a file, alternating, best of ``--repeats``; the ratio is the
figure to trust on a shared machine. Goal: a 5000-step run (20 s at 250 Hz) written in well
under a second. ::

    python benchmarks/rerun_write.py [--run RUN_DIR] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))
os.environ.setdefault("RERUN_TELEMETRY_ENABLED", "0")  # nothing leaves the machine

import numpy as np  # noqa: E402
import rerun as rr  # noqa: E402

from gcs_tools.replay.flight_series import load_flight_series  # noqa: E402
from gcs_tools.report.rerun_log import (  # noqa: E402
    APPLICATION_ID,
    TIMELINE,
    scalar_channels,
    write_rrd,
)

GOAL_S = 1.0  #: a 5000-step run's recording, s of wall time
DEFAULT_RUN = REPO_ROOT / "tests" / "data" / "regression_run"


def row_by_row(series: object, path: Path) -> None:
    """The peer: one ``set_time`` and one ``log`` per entity per row."""
    rec = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
    rec.save(path)
    channels = scalar_channels(series)  # type: ignore[arg-type]
    time_s = np.asarray(series.time_s, dtype=float)  # type: ignore[attr-defined]
    for k, t in enumerate(time_s):
        rec.set_time(TIMELINE, duration=float(t))
        for entity, values, _ in channels:
            rec.log(entity, rr.Scalars(float(values[k])))
    rec.flush()
    rec.disconnect()


def main() -> None:
    """Time both writers on one series and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=DEFAULT_RUN, help="run folder to record")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    series = load_flight_series(args.run)
    steps = len(series.time_s)
    ours, peer = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            t0 = time.perf_counter()
            write_rrd(series, Path(tmp) / f"ours{r}.rrd", f"bench {r}")
            ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            row_by_row(series, Path(tmp) / f"peer{r}.rrd")
            peer.append(time.perf_counter() - t0)
    o, p = min(ours), min(peer)
    per_5000 = o * 5000 / steps
    print(f"series: {steps} steps, {len(scalar_channels(series))} scalar channels ({args.run})")
    print(f"write_rrd (column batches, plus the aircraft's transforms): {o:.3f} s")
    print(f"row by row (set_time + log per entity, scalars only):        {p:.3f} s")
    print(f"ratio: {p / o:.1f}x faster; scaled to 5000 steps {per_5000:.3f} s")
    verdict = "MET" if per_5000 < GOAL_S else "NOT MET"
    print(f"goal: a 5000-step run in < {GOAL_S:.0f} s: {verdict}")


if __name__ == "__main__":
    main()
