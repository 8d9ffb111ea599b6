"""Speed of this tree beside an older tree of the same project (the peer), in the same run.

Both trees are flown through their own ``f16-sitl`` (``PYTHON -m gcs_tools.sitl``), each
with its own interpreter, from a neutral working directory (a temporary one, so that each
interpreter imports its installed ``gcs_tools`` and not the sources of the current
directory; the script prints which package each imports and refuses, exit 2, if both
import the same one). On the 20-s paper scenario (TSMC, uncertainties on by default):

1. truth loop: ``f16-sitl offline --quiet --json OUT``, the loop's own wall time
   (``wall_s``, kernels loaded outside it); ratio peer / ours;
2. EKF loop: the same with ``--estimator ekf --seed 1``; ratio peer / ours;
3. lockstep pair: ``f16-sitl run --seed 1 --out DIR --quiet``, the plant's ``x_real_time``
   (simulated seconds per wall second of the flight); ratio ours / peer;
4. signed plant link: the same with ``--sign-plant-link``; for each side signed / unsigned
   (the goal is on ours; the peer's is printed for reference);
5. real time (``--realtime``, on by default; 20+ s of wall time per side and round):
   ``f16-sitl run --seed 1 --realtime``, the flight computer's ``step_us.p50``, over the
   same side's lockstep ``step_us.p50`` of (3); the goal is on ours.

Every ratio is written so that a figure above 1 means ours is better (for 1-4), and each
goal allows 5% of noise: ours is no slower than 0.95 of the peer. Before the timed rounds
each side flies one untimed offline (truth and EKF) and one run, so that its compiled
kernels are in its cache (the first call after a code change compiles for minutes). The
rounds are interleaved (ours, then the peer, measure by measure), each measure is the
median over the rounds and each ratio a ratio of medians: the machine is shared and noisy,
only the two sides measured side by side mean something. Run from anywhere::

    python benchmarks/peer_speed.py --peer-python /work/venv_before/bin/python
        [--ours-python PY] [--rounds 3] [--no-realtime] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

GOAL_PEER = 0.95  #: ours / peer speed, truth loop, EKF loop, lockstep pair
GOAL_SIGNED = 0.85  #: ours, signed / unsigned lockstep pair
GOAL_REALTIME = 1.2  #: ours, realtime / lockstep flight-computer step p50
TIMEOUT_S = 1800.0  #: per child (a warm-up may compile kernels for minutes)
SIDES = ("ours", "peer")


def child_env() -> dict[str, str]:
    """The environment of every child: this one, without telemetry."""
    return {**os.environ, "CI": "1", "RERUN_TELEMETRY_ENABLED": "0"}


def call(python: str, args: list[str], cwd: Path) -> str:
    """``python args`` in ``cwd``; its stdout (its stderr too in the error if it fails)."""
    done = subprocess.run(
        [python, *args],
        cwd=cwd,
        env=child_env(),
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
    )
    if done.returncode != 0:
        raise RuntimeError(
            f"{python} {' '.join(args)} exited {done.returncode}:\n{done.stderr[-2000:]}"
        )
    return done.stdout


def package_path(python: str, cwd: Path) -> Path:
    """The ``gcs_tools`` package directory that ``python`` imports from ``cwd``."""
    out = call(python, ["-c", "import gcs_tools; print(gcs_tools.__file__)"], cwd)
    return Path(out.strip()).resolve().parent


def offline(python: str, cwd: Path, out: Path, ekf: bool) -> float:
    """One ``f16-sitl offline`` flight; the loop's wall time, s."""
    extra = ["--estimator", "ekf", "--seed", "1"] if ekf else []
    call(python, ["-m", "gcs_tools.sitl", "offline", "--quiet", "--json", str(out), *extra], cwd)
    return float(json.loads(out.read_text())["wall_s"])


def pair(python: str, cwd: Path, out: Path, *flags: str) -> tuple[float, float]:
    """One ``f16-sitl run``; the plant's x real time and the flight computer's step p50, us."""
    call(
        python,
        ["-m", "gcs_tools.sitl", "run", "--seed", "1", "--out", str(out), "--quiet", *flags],
        cwd,
    )
    plant = json.loads((out / "plant.json").read_text())
    autopilot = json.loads((out / "autopilot.json").read_text())
    return float(plant["x_real_time"]), float(autopilot["step_us"]["p50"])


def verdict(ok: bool) -> str:
    return "met" if ok else "not met"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--peer-python",
        default="/work/venv_before/bin/python",
        help="the older tree's interpreter (default: %(default)s)",
    )
    parser.add_argument(
        "--ours-python", default=sys.executable, help="this tree's interpreter (default: this one)"
    )
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--realtime",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="also the real-time runs (20+ s of wall per side and round)",
    )
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args(argv)
    # Absolute (not resolved: a venv's python is a symlink), as the children run elsewhere.
    pythons = {
        side: os.path.abspath(shutil.which(py) or py)
        for side, py in (("ours", args.ours_python), ("peer", args.peer_python))
    }
    with tempfile.TemporaryDirectory(prefix="peer-speed-") as tmp_name:
        tmp = Path(tmp_name)
        cwd = tmp / "cwd"  # neutral: no gcs_tools here
        cwd.mkdir()
        packages = {side: package_path(py, cwd) for side, py in pythons.items()}
        for side in SIDES:
            print(f"{side}: {pythons[side]} imports {packages[side]}")
        if packages["ours"] == packages["peer"]:
            print(
                f"peer_speed: both interpreters import the same gcs_tools ({packages['ours']}); "
                "give --peer-python the older tree's interpreter",
                file=sys.stderr,
            )
            return 2
        for side, py in pythons.items():
            print(f"warm-up {side} (kernels into its cache) ...", file=sys.stderr, flush=True)
            offline(py, cwd, tmp / f"warm-{side}-truth.json", ekf=False)
            offline(py, cwd, tmp / f"warm-{side}-ekf.json", ekf=True)
            pair(py, cwd, tmp / f"warm-{side}-run")
        names = ["truth_wall_s", "ekf_wall_s", "lockstep_x", "lockstep_step_p50_us", "signed_x"]
        if args.realtime:
            names.append("realtime_step_p50_us")
        rounds = {side: {name: [] for name in names} for side in SIDES}

        def record(r: int, side: str, name: str, value: float, unit: str) -> None:
            rounds[side][name].append(value)
            print(
                f"round {r + 1}/{args.rounds} {side} {name}: {value:.4g} {unit}",
                file=sys.stderr,
                flush=True,
            )

        for r in range(args.rounds):
            for ekf, name in ((False, "truth_wall_s"), (True, "ekf_wall_s")):
                for side in SIDES:
                    out = tmp / f"r{r}-{side}-{name}.json"
                    record(r, side, name, offline(pythons[side], cwd, out, ekf), "s")
            for side in SIDES:
                x, p50 = pair(pythons[side], cwd, tmp / f"r{r}-{side}-run")
                record(r, side, "lockstep_x", x, "x real time")
                record(r, side, "lockstep_step_p50_us", p50, "us")
            for side in SIDES:
                x, _ = pair(pythons[side], cwd, tmp / f"r{r}-{side}-signed", "--sign-plant-link")
                record(r, side, "signed_x", x, "x real time")
            if args.realtime:
                for side in SIDES:
                    _, p50 = pair(pythons[side], cwd, tmp / f"r{r}-{side}-rt", "--realtime")
                    record(r, side, "realtime_step_p50_us", p50, "us")
    med = {side: {n: statistics.median(v) for n, v in rounds[side].items()} for side in SIDES}
    o, p = med["ours"], med["peer"]
    goals: dict[str, dict[str, object]] = {}

    def goal(key: str, text: str, ratio: float, target: float, above: bool = True) -> None:
        ok = ratio >= target if above else ratio <= target
        goals[key] = {"ratio": ratio, "goal": target, "met": ok}
        sign = ">=" if above else "<="
        print(f"{text:<62} {ratio:5.2f}  goal {sign} {target:g}: {verdict(ok)}")

    print(f"\nmedians of {args.rounds} round(s), 20-s paper scenario (tsmc, uncertainties on):")
    print(f"  truth loop wall   ours {o['truth_wall_s']:7.3f} s   peer {p['truth_wall_s']:7.3f} s")
    print(f"  EKF loop wall     ours {o['ekf_wall_s']:7.3f} s   peer {p['ekf_wall_s']:7.3f} s")
    for side, m in med.items():
        print(
            f"  {side} pair: lockstep {m['lockstep_x']:5.1f}x, signed plant link "
            f"{m['signed_x']:5.1f}x real time; flight-computer step p50 lockstep "
            f"{m['lockstep_step_p50_us']:.0f} us"
            + (f", realtime {m['realtime_step_p50_us']:.0f} us" if args.realtime else "")
        )
    print("ratios (of medians):")
    goal(
        "truth",
        "truth loop, peer wall / ours (>1: ours faster)",
        p["truth_wall_s"] / o["truth_wall_s"],
        GOAL_PEER,
    )
    goal(
        "ekf",
        "EKF loop, peer wall / ours (>1: ours faster)",
        p["ekf_wall_s"] / o["ekf_wall_s"],
        GOAL_PEER,
    )
    goal(
        "lockstep",
        "lockstep pair, ours x real time / peer (>1: ours faster)",
        o["lockstep_x"] / p["lockstep_x"],
        GOAL_PEER,
    )
    goal(
        "signed",
        "ours, signed plant link / unsigned (x real time)",
        o["signed_x"] / o["lockstep_x"],
        GOAL_SIGNED,
    )
    peer_signed = p["signed_x"] / p["lockstep_x"]
    print(f"{'  peer, the same (reference)':<62} {peer_signed:5.2f}")
    if args.realtime:
        goal(
            "realtime",
            "ours, realtime / lockstep flight-computer step p50",
            o["realtime_step_p50_us"] / o["lockstep_step_p50_us"],
            GOAL_REALTIME,
            above=False,
        )
        peer_rt = p["realtime_step_p50_us"] / p["lockstep_step_p50_us"]
        print(f"{'  peer, the same (reference)':<62} {peer_rt:5.2f}")
    print("load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    if args.json:
        figures = {
            "pythons": pythons,
            "packages": {side: str(path) for side, path in packages.items()},
            "rounds": rounds,
            "medians": med,
            "goals": goals,
            "load_average": os.getloadavg(),
        }
        Path(args.json).write_text(json.dumps(figures, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
