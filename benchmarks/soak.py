"""Soak: memory and log growth of a long lockstep SITL run, per simulated minute.

    python benchmarks/soak.py [--minutes 60] [--out DIR]
    python benchmarks/soak.py --minutes 0.1 --every-s 1   # smoke: a sample per simulated s

Flies a long scenario (the paper's manoeuvre repeated every 20 s, uncertainties on) with
``f16-sitl run`` and, while it flies, samples the resident memory of the launcher, the
plant and the flight computer (``/proc/PID/status`` VmRSS) and the size of the run folder's
logs, at each simulated minute (read from the plant's log stamps; ``--every-s`` samples
more often, for a short check). It prints one row per sample and, at the end, the growth
per simulated minute of each process (least-squares slope after the first sample) beside
the goal: flat memory (growth below 0.05 MB per simulated minute, i.e. under 3 MB over an
hour) and the log rate.
"""

from __future__ import annotations

import argparse
import os
import select
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

GOAL_MB_PER_MIN = 0.05


def _scenario(minutes: float) -> str:
    lines = [
        f'name = "soak-{minutes:g}min"',
        f"duration_s = {minutes * 60.0}",
        "[trim]",
        "airspeed_m_s = 200.0",
        "altitude_m = 4000.0",
        'plant_loading = "paper"',
        'autopilot_loading = "paper"',
        "[uncertainty]",
        "coefficient_scaling = true",
        "moment_disturbance = true",
        "[[segment]]",
        "start_s = 0.0",
        'alpha_deg = "trim"',
        "beta_deg = 0.0",
        "phi_deg = 0.0",
    ]
    for k in range(int(minutes * 3)):  # the paper's steps, every 20 s, alternating roll
        t0 = 20.0 * k
        for start, alpha, phi in ((t0 + 1.0, 8.0, 40.0 * (-1) ** k), (t0 + 10.0, 0.0, 0.0)):
            lines += [
                "[[segment]]",
                f"start_s = {start}",
                f"alpha_deg = {alpha}",
                "beta_deg = 0.0",
                f"phi_deg = {phi}",
            ]
    return "\n".join(lines) + "\n"


def _rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _children(pid: int) -> list[int]:
    try:
        return [int(p) for p in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


class _LogClock:
    """Simulated time of a growing .tlog: walks its records (8-byte stamp + frame) as they land."""

    def __init__(self, path: Path) -> None:
        self.path, self.offset, self.sim_s = path, 0, 0.0

    def advance(self) -> float:
        try:
            with self.path.open("rb") as f:
                f.seek(self.offset)
                data = f.read()
        except OSError:
            return self.sim_s
        o = 0
        while o + 11 <= len(data):
            if data[o + 8] != 0xFD:
                break  # not MAVLink 2 at a record start: stop (the writer never does this)
            end = o + 8 + 12 + data[o + 9] + (13 if data[o + 10] & 1 else 0)
            if end > len(data):
                break
            self.sim_s = struct.unpack_from(">Q", data, o)[0] * 1e-6
            o = end
        self.offset += o
        return self.sim_s


def main() -> int:
    """Fly the soak and print memory and log growth per simulated minute."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=60.0, help="simulated minutes (60)")
    parser.add_argument("--out", help="run folder (default: a new temporary folder)")
    parser.add_argument(
        "--every-s", type=float, default=60.0, help="simulated seconds between samples (60)"
    )
    args = parser.parse_args()
    if args.every_s <= 0:
        parser.error("--every-s must be > 0")
    work = Path(tempfile.mkdtemp(prefix="soak-"))
    scenario = work / "soak.toml"
    scenario.write_text(_scenario(args.minutes))
    out = Path(args.out) if args.out else work / "run"
    env = {**os.environ, "CI": "1", "RERUN_TELEMETRY_ENABLED": "0"}
    cmd = [sys.executable, "-m", "gcs_tools.sitl", "run", "--scenario", str(scenario)]
    cmd += ["--out", str(out), "--quiet", "--seed", "1"]
    launcher = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, env=env)
    print(f"soak: {args.minutes:g} simulated minutes into {out}")
    header = ("sim_min", "wall_s", "launcher_MB", "plant_MB", "fc_MB", "logs_MB")
    print(" ".join(f"{h:>11}" for h in header))
    rows: list[tuple[float, float, float, float, float]] = []
    wall0, next_sample = time.monotonic(), 1
    clock = _LogClock(out / "plant_link.tlog")
    while launcher.poll() is None:
        select.select([], [], [], 0.5)
        sim_s = clock.advance()
        if sim_s < args.every_s * next_sample:
            continue
        kids = {
            ("plant" if "sitl_plant" in _cmdline(p) else "fc"): p for p in _children(launcher.pid)
        }
        logs = sum(p.stat().st_size for p in out.glob("*.tlog")) / 2**20
        row = (
            _rss_mb(launcher.pid),
            _rss_mb(kids.get("plant", -1)),
            _rss_mb(kids.get("fc", -1)),
            logs,
        )
        sim_min = args.every_s * next_sample / 60.0
        rows.append((sim_min, *row))
        cells = (sim_min, time.monotonic() - wall0, *row)
        print(" ".join(f"{c:11.2f}" for c in cells), flush=True)
        next_sample += 1
    if launcher.returncode != 0:
        print(f"soak: f16-sitl run exited {launcher.returncode}", file=sys.stderr)
    if len(rows) < 3:
        print("soak: too few samples to fit a slope")
        return 1
    data = np.array(rows)[1:]  # after the first sample (start-up, first compilation)
    names = ("launcher", "plant", "flight computer", "logs")
    for i, name in enumerate(names, start=1):
        slope = float(np.polyfit(data[:, 0], data[:, i], 1)[0])
        if name == "logs":
            print(f"{name:16s} {slope:7.3f} MB per simulated minute")
        else:
            verdict = "met" if slope < GOAL_MB_PER_MIN else "NOT met"
            goal = f"goal < {GOAL_MB_PER_MIN}: {verdict}"
            print(f"{name:16s} {slope:7.3f} MB per simulated minute ({goal})")
    return 0 if launcher.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
