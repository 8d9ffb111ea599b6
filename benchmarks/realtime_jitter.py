"""Loop timing of the SITL pair in real time, plant and flight computer on this machine.

Runs ``f16-plant run --realtime`` and ``f16-autopilot run --realtime`` for 60 s of wall
time at 250 Hz (the plant ticks on absolute deadlines; the flight computer runs on each
frame's arrival), then prints for both loops the p50/p99/max period error and the overruns,
and the sensor-to-actuator latency (plant: frame sent -> its command back).

Goals: p99 period error <= 0.2 ms, zero overruns, and at most 5 % of the periods flown
without a new command (the bound the integration test used to assert, which a loaded
machine can miss). Also prints the flight computer's frame age and link latency. Run from
the repository root::

    python benchmarks/realtime_jitter.py [--duration-s 60]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from gcs_tools.processes import start_child, stop_children

GOAL_P99_US = 200.0
GOAL_STALE_FRAC = 0.05  #: periods without a new command, share of the frames


def main() -> None:
    """Fly in real time and print both loops' timing."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=60.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        plant = start_child(
            "plant",
            [
                "-m",
                "sitl_plant",
                "run",
                "--port",
                "0",
                "--loading",
                "paper",
                "--realtime",
                "--duration-s",
                str(args.duration_s),
                "--report",
                str(out / "plant.json"),
            ],
            out,
        )
        host, port = plant.address
        ap = start_child(
            "autopilot",
            [
                "-m",
                "autopilot",
                "run",
                "--plant",
                f"{host}:{port}",
                "--gcs-port",
                "0",
                "--insecure",
                "--realtime",
                "--set",
                'onboard_model.loading="paper"',
                "--report",
                str(out / "autopilot.json"),
            ],
            out,
        )
        try:
            plant.process.wait(args.duration_s + 120)
        finally:
            stop_children([plant, ap])
        p = json.loads((out / "plant.json").read_text())
        a = json.loads((out / "autopilot.json").read_text())
    rows = [
        ("plant loop (absolute deadlines)", p["loop_timing"]),
        ("flight computer (frame arrivals)", a["loop_timing"]),
    ]
    print(
        f"{'loop':34s} {'ticks':>7s} {'p50 us':>8s} {'p99 us':>8s} {'max us':>9s} {'overruns':>8s}"
    )
    for name, t in rows:
        print(
            f"{name:34s} {t['ticks']:7d} {t['p50_us']:8.1f} {t['p99_us']:8.1f} "
            f"{t['max_us']:9.1f} {t['overruns']:8d}"
        )
    lat = p["latency_us"]
    print(
        f"sensor-to-actuator latency: p50 {lat['p50']:.0f} us, p99 {lat['p99']:.0f} us, "
        f"max {lat['max']:.0f} us; periods without a new command: {p['stale_commands']}"
    )
    for name, key in (("frame age", "frame_age_us"), ("link latency", "link_latency_us")):
        t = a[key]
        print(
            f"flight computer {name}: p50 {t['p50_us']:.0f} us, p99 {t['p99_us']:.0f} us, "
            f"max {t['max_us']:.0f} us ({t['count']} samples)"
        )
    worst = max(t["p99_us"] for _, t in rows)
    overruns = sum(t["overruns"] for _, t in rows)
    stale_frac = p["stale_commands"] / max(p["frames"], 1)
    met = worst <= GOAL_P99_US and overruns == 0 and stale_frac <= GOAL_STALE_FRAC
    print(
        f"goal p99 <= {GOAL_P99_US:.0f} us, zero overruns, stale <= {GOAL_STALE_FRAC:.0%} "
        f"(got {stale_frac:.1%}): {'MET' if met else 'NOT MET'}"
    )
    sys.exit(0)


if __name__ == "__main__":
    main()
