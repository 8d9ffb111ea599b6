"""Speed of the SITL pair in lockstep, unsigned and signed, beside a bare pymavlink round trip.

1. The full pipeline: ``f16-plant run`` and ``f16-autopilot run`` as two processes over UDP
   MAVLink 2 (sensors, EKF, TSMC at 250 Hz, logs) flying the 20-s paper scenario through
   ``f16-sitl run``; the plant's report gives the flight's simulated seconds per wall
   second. The plant link is unsigned (the ground-station link is signed, as by default).
2. The same pipeline with ``--sign-plant-link``: every frame signed by its sender and
   verified by its receiver, both ways (the same numbers otherwise).
3. The ceiling, in the same run: a child process that answers every ``HIL_SENSOR`` with a
   ``HIL_ACTUATOR_CONTROLS`` and does nothing else, driven in lockstep from here with the
   same pymavlink packing and parsing, for the same number of frames.

Both processes fly every frame through their one compiled frame path; the Python
per-frame paths (``--no-frame-lane``) they were once compared with are gone, so the peer
in the pipeline is now the signed link, and the floor the bare round trip. The rounds
interleave the three so that a shared machine's noise falls on all; the ratios are taken
between the medians of the same run.

Goal: the pipeline at >= 20x real time. Run from the repository root::

    python benchmarks/sitl_lockstep.py [--rounds 3]
    python benchmarks/sitl_lockstep.py --rounds 1 --duration-s 0.5   # smoke: a short flight
"""

from __future__ import annotations

import argparse
import json
import re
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
REPO_ROOT = Path(__file__).resolve().parents[1]
PAPER = REPO_ROOT / "configs" / "scenarios" / "paper.toml"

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


def scenario_file(tmp: Path, duration_s: float | None) -> str:
    """The paper scenario, or a copy of it cut to ``duration_s`` (the segments before it)."""
    if duration_s is None:
        return "paper"
    head, *segments = PAPER.read_text().split("[[segment]]")
    head, n = re.subn(r"^duration_s = .*$", f"duration_s = {duration_s!r}", head, flags=re.M)
    if n != 1:
        raise SystemExit(f"{PAPER}: no duration_s line to change")
    starts = [float(re.search(r"^start_s = ([0-9.]+)", b, flags=re.M)[1]) for b in segments]
    kept = [b for b, start in zip(segments, starts, strict=True) if start < duration_s]
    path = tmp / "paper-short.toml"
    path.write_text("[[segment]]".join([head, *kept]))
    return str(path)


def pipeline(out: Path, scenario: str, signed: bool = False) -> dict:
    """One lockstep paper run through f16-sitl; the plant's and autopilot's reports."""
    cmd = [
        sys.executable,
        "-m",
        "gcs_tools.sitl",
        "run",
        "--scenario",
        scenario,
        "--seed",
        "1",
        "--uncertainty",
        "on",
        "--out",
        str(out),
        "--quiet",
        *(["--sign-plant-link"] if signed else []),
    ]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return {
        "plant": json.loads((out / "plant.json").read_text()),
        "autopilot": json.loads((out / "autopilot.json").read_text()),
    }


def main() -> None:
    """Run the three, interleaved, and print the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--duration-s", type=float, help="simulated seconds per flight (the scenario's: 20)"
    )
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds must be >= 1")
    full, signed, bare, step_us, signed_step_us = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        scenario = scenario_file(Path(tmp), args.duration_s)
        for r in range(args.rounds):
            rep = pipeline(Path(tmp) / f"run{r}", scenario)
            full.append(rep["plant"]["x_real_time"])
            step_us.append(rep["autopilot"]["step_us"]["p50"])
            sig = pipeline(Path(tmp) / f"signed{r}", scenario, signed=True)
            signed.append(sig["plant"]["x_real_time"])
            signed_step_us.append(sig["autopilot"]["step_us"]["p50"])
            bare.append(bare_round_trip(rep["plant"]["frames"]))
            print(
                f"round {r + 1}: pipeline {full[-1]:.1f}x, signed plant link {signed[-1]:.1f}x, "
                f"bare round trip {bare[-1]:.1f}x real time",
                flush=True,
            )
    f, b = statistics.median(full), statistics.median(bare)
    s = statistics.median(signed)
    print(f"\nfull pipeline (2 processes, sensors, EKF, TSMC, logs): {f:6.1f}x real time")
    print(f"the same, plant link signed (--sign-plant-link):       {s:6.1f}x real time")
    print(f"bare pymavlink lockstep round trip (no work):          {b:6.1f}x real time")
    print(
        f"unsigned / signed plant link: {f / s:.2f}x; signing costs "
        f"{1e6 * FRAME_S * (1 / s - 1 / f):.0f} us of wall time a frame"
    )
    print(
        f"pipeline / ceiling: {f / b:.2f}; flight-computer step (decode, EKF, TSMC, "
        f"encode) p50 {statistics.median(step_us):.0f} us unsigned, "
        f"{statistics.median(signed_step_us):.0f} us signed"
    )
    print(
        f"goal >= {GOAL_X:.0f}x: {'MET' if f >= GOAL_X else 'NOT MET'} "
        f"(pipeline {f:.1f}x, signed {s:.1f}x, bare round-trip floor {b:.1f}x, same run)"
    )


if __name__ == "__main__":
    main()
