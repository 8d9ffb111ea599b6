"""Speed of the SITL pair in lockstep, beside a bare pymavlink lockstep round trip.

1. The full pipeline: ``f16-plant run`` and ``f16-autopilot run`` as two processes over UDP
   MAVLink 2 (sensors, EKF, TSMC at 250 Hz, logs) flying the 20-s paper scenario; the
   plant's report gives the flight's simulated seconds per wall second. By default each
   process flies its steady frames in its compiled frame lane.
2. The same pipeline with ``--no-frame-lane``: every frame through both processes' Python
   paths (the same bytes on the wire and in the logs), the peer the lanes are measured
   against.
3. The ceiling, in the same run: a child process that answers every ``HIL_SENSOR`` with a
   ``HIL_ACTUATOR_CONTROLS`` and does nothing else, driven in lockstep from here with the
   same pymavlink packing and parsing, for the same number of frames.

Goal: the pipeline at >= 20x real time. Run from the repository root::

    python benchmarks/sitl_lockstep.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import select
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mav

GOAL_X = 20.0
FRAME_S = 0.004

_ECHO = r"""
import socket, sys
from pymavlink.dialects.v20 import ardupilotmega as mav
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.bind(("127.0.0.1", 0))
print(sock.getsockname()[1], flush=True)
tx, rx = mav.MAVLink(None, 1, 1), mav.MAVLink(None, 1, 1)
while True:
    data, peer = sock.recvfrom(65535)
    for m in rx.parse_buffer(data) or []:
        if m.get_type() == "HIL_SENSOR":
            reply = mav.MAVLink_hil_actuator_controls_message(
                m.time_usec, [0.0] * 16, 0, 0)
            sock.sendto(reply.pack(tx), peer)
        elif m.get_type() == "HEARTBEAT" and m.system_status == 8:
            sys.exit(0)
"""


def bare_round_trip(frames: int) -> float:
    """Lockstep HIL_SENSOR -> HIL_ACTUATOR_CONTROLS with no work: x real time at 250 Hz."""
    child = subprocess.Popen([sys.executable, "-c", _ECHO], stdout=subprocess.PIPE)
    port = int(child.stdout.readline())
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    tx, rx = mav.MAVLink(None, 1, 51), mav.MAVLink(None, 1, 51)
    wall0 = time.perf_counter()
    for k in range(frames):
        msg = mav.MAVLink_hil_sensor_message(k * 4000, *([0.0] * 12), 0.0, 0, 0)
        sock.sendto(msg.pack(tx), ("127.0.0.1", port))
        while True:
            select.select([sock], [], [], 1.0)
            got = rx.parse_buffer(sock.recv(65535)) or []
            if any(
                m.get_type() == "HIL_ACTUATOR_CONTROLS" and m.time_usec == k * 4000 for m in got
            ):
                break
    wall = time.perf_counter() - wall0
    sock.sendto(mav.MAVLink_heartbeat_message(0, 0, 0, 0, 8, 3).pack(tx), ("127.0.0.1", port))
    child.wait(5)
    return frames * FRAME_S / wall


def pipeline(out: Path, lanes: bool = True) -> dict:
    """One lockstep paper run through f16-sitl; the plant's and autopilot's reports."""
    cmd = [
        sys.executable,
        "-m",
        "gcs_tools.sitl",
        "run",
        "--seed",
        "1",
        "--uncertainty",
        "on",
        "--out",
        str(out),
        "--quiet",
        *([] if lanes else ["--no-frame-lane"]),
    ]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return {
        "plant": json.loads((out / "plant.json").read_text()),
        "autopilot": json.loads((out / "autopilot.json").read_text()),
    }


def main() -> None:
    """Run both, interleaved, and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    full, python, bare, step_us = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            rep = pipeline(Path(tmp) / f"run{r}")
            full.append(rep["plant"]["x_real_time"])
            step_us.append(rep["autopilot"]["step_us"]["p50"])
            python.append(pipeline(Path(tmp) / f"py{r}", lanes=False)["plant"]["x_real_time"])
            bare.append(bare_round_trip(rep["plant"]["frames"]))
            print(
                f"round {r + 1}: pipeline {full[-1]:.1f}x, Python paths {python[-1]:.1f}x, "
                f"bare round trip {bare[-1]:.1f}x real time",
                flush=True,
            )
    f, b = statistics.median(full), statistics.median(bare)
    p = statistics.median(python)
    print(f"\nfull pipeline (2 processes, sensors, EKF, TSMC, logs): {f:6.1f}x real time")
    print(f"the same, every frame in Python (--no-frame-lane):      {p:6.1f}x real time")
    print(f"bare pymavlink lockstep round trip (no work):          {b:6.1f}x real time")
    print(f"frame lanes / Python paths: {f / p:.2f}x")
    print(
        f"pipeline / ceiling: {f / b:.2f}; flight-computer step (decode, EKF, TSMC, "
        f"encode) p50 {statistics.median(step_us):.0f} us"
    )
    print(
        f"goal >= {GOAL_X:.0f}x: {'MET' if f >= GOAL_X else 'NOT MET'} "
        f"(pipeline {f:.1f}x, bare round-trip floor {b:.1f}x, same run); per-frame "
        f"breakdown: benchmarks/sitl_frame_profile.py"
    )


if __name__ == "__main__":
    main()
