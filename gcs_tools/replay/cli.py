"""``f16-gcs replay`` and ``f16-gcs report``: what a recorded flight did, and would have done."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from gcs_tools.replay.replay import CHANNELS, ReplayResult, replay_run
from simlink.config import parse_overrides

OPEN_LOOP_NOTE = (
    "OPEN LOOP: the aircraft is the recorded one and cannot respond to the "
    "changed commands; tracking metrics are the flight's own."
)


def command_diff(result: ReplayResult) -> dict[str, object]:
    """Per surface: activity of the recorded and the replayed commands and their difference.

    Parameters
    ----------
    result : ReplayResult
        A replay (normally with changed gains) of a recorded flight.

    Returns
    -------
    dict
        ``open_loop`` note, and per channel ``iadu_recorded_deg``/``iadu_replayed_deg``
        (integral of |du/dt|), ``max_abs_diff_deg`` and ``rms_diff_deg``; throttle in
        fractions instead of degrees.
    """
    rec, rep = np.array(result.recorded), np.array(result.replayed)
    # The wire carries commands normalised by the surface limits; throttle is a fraction.
    limits_deg = np.array([*np.degrees(result.limits_rad), 1.0])
    rec, rep = rec * limits_deg, rep * limits_deg
    ok = np.isfinite(rec).all(axis=1)
    rec, rep = rec[ok], rep[ok]
    diff = rep - rec
    out: dict[str, object] = {"open_loop": OPEN_LOOP_NOTE, "frames": int(ok.sum())}
    for i, name in enumerate(CHANNELS):
        unit = "frac" if name == "throttle" else "deg"
        out[name] = {
            f"iadu_recorded_{unit}": float(np.abs(np.diff(rec[:, i])).sum()),
            f"iadu_replayed_{unit}": float(np.abs(np.diff(rep[:, i])).sum()),
            f"max_abs_diff_{unit}": float(np.abs(diff[:, i]).max()) if len(diff) else 0.0,
            f"rms_diff_{unit}": float(math.sqrt(np.mean(diff[:, i] ** 2))) if len(diff) else 0.0,
        }
    return out


class NotARunFolderError(FileNotFoundError):
    """A folder given as a run folder has no ``run.json``."""


def check_run_folder(run_dir: Path, hint: str) -> None:
    """Raise unless ``run_dir`` holds a run (its ``run.json``); say what it is instead.

    Parameters
    ----------
    run_dir : Path
        The folder named on the command line.
    hint : str
        What to do with a comparison folder's run folders ("replay one of its run
        folders"); the folders follow it.

    Raises
    ------
    NotARunFolderError
        One line: no such folder; a comparison folder of ``f16-sitl run --compare`` (no
        run.json of its own) with the run folders inside it; or no run.json at all.
    """
    if (run_dir / "run.json").is_file():
        return
    if not run_dir.is_dir():
        raise NotARunFolderError(f"{run_dir}: no such folder")
    runs = sorted(d for d in run_dir.iterdir() if (d / "run.json").is_file())
    if runs:
        raise NotARunFolderError(
            f"{run_dir} is a comparison folder (f16-sitl run --compare, no run.json of its "
            f"own); {hint}: {' '.join(str(d) for d in runs)}"
        )
    raise NotARunFolderError(f"{run_dir}: no run.json (not a run folder)")


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a run folder; exit 0 if identical (or, with --set, after the diff report)."""
    run_dir = Path(args.run_dir)
    check_run_folder(run_dir, "replay one of its run folders")
    overrides = parse_overrides(args.set)
    result = replay_run(run_dir, overrides or None)
    for rep in result.reports:
        print(rep.summary(), file=sys.stderr)
        for note in rep.notes:
            print(f"  {note}", file=sys.stderr)
    damaged = [rep for rep in result.reports if rep.damaged]
    if damaged and not args.allow_damage:
        names = ", ".join(str(rep.path) for rep in damaged)
        print(
            f"replay refused: damaged log records in {names} (skipped and counted above); "
            "--allow-damage compares what could be read",
            file=sys.stderr,
        )
        return 1
    if overrides:
        report = {"run": str(run_dir), "overrides": overrides, **command_diff(result)}
        text = json.dumps(report, indent=1)
        if args.json:
            Path(args.json).write_text(text + "\n")
        print(OPEN_LOOP_NOTE)
        print(text)
        return 0
    if result.identical:
        print(f"replay identical: {result.compared} control steps match the record bit for bit")
        return 0
    if result.divergence is None:
        print(f"replay compared no control step ({result.frames} frames flown)", file=sys.stderr)
        return 1
    d = result.divergence
    print(
        f"replay diverges at t = {d.time_us * 1e-6:.3f} s (time_usec {d.time_us}), "
        f"channel {d.channel}: recorded {d.recorded!r}, replayed {d.replayed!r}",
        file=sys.stderr,
    )
    return 1


def cmd_report(args: argparse.Namespace) -> int:
    """Figures, metrics table and recordings of one or more run folders."""
    from gcs_tools.report import write_report

    for run_dir in args.run_dirs:
        check_run_folder(Path(run_dir), "report its run folders")
    out = Path(args.out) if args.out else Path(args.run_dirs[0]) / "report"
    result = write_report([Path(p) for p in args.run_dirs], out, allow_damage=args.allow_damage)
    print(result.summary())
    return 0


def add_subcommands(sub: argparse._SubParsersAction) -> None:
    """Register ``replay`` and ``report`` on the ``f16-gcs`` parser."""
    rep = sub.add_parser(
        "replay",
        help="replay a run folder through the flight computer's "
        "cores and compare the commands bit for bit",
    )
    rep.add_argument("run_dir", help="run folder of f16-sitl run")
    rep.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change an autopilot config key (open-loop what-if)",
    )
    rep.add_argument("--json", help="with --set: also write the diff report here")
    rep.add_argument(
        "--allow-damage",
        action="store_true",
        help="go on past damaged log records (skipped and counted) instead of exit 1",
    )
    rep.set_defaults(run=cmd_replay)
    rpt = sub.add_parser(
        "report", help="paper-style figures, metrics table and Rerun recordings of run folders"
    )
    rpt.add_argument("run_dirs", nargs="+", help="run folders")
    rpt.add_argument("--out", help="output folder (default: RUN_DIR/report)")
    rpt.add_argument(
        "--allow-damage",
        action="store_true",
        help="report from damaged logs (records skipped and counted) instead of refusing",
    )
    rpt.set_defaults(run=cmd_report)
