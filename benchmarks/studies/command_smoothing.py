"""Trade-off study: surface activity against tracking for each command-smoothing candidate.

Flies the paper scenario (uncertainties on) in process, for both controllers with the same
``[control.smoothing]`` / NTD settings, on the EKF (seeds given) and on truth feedback, and
prints one row per candidate and controller: the worst seed's quiet-flight command-rate RMS
per surface (against 10 % of the servo rate: 6/8/12 deg/s), the worst share of command
samples beyond the rate limit, the integral of |du/dt| on the EKF against truth, and the
e1 RMS and final errors (worst seed). The figure plots rudder quiet-flight rate RMS
against beta RMS, one point per candidate and controller.

    python benchmarks/studies/command_smoothing.py --seeds 1 2 3 4 5 --out /tmp/study

Each run is one ``f16-sitl offline --uncertainty on [--estimator ekf --seed N] --set ...``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import fly, prepare, run_metrics
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.metrics import SURFACES
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config

S = "control.smoothing."
#: Candidate name -> the ``--set`` overrides it flies (both controllers).
CANDIDATES: dict[str, dict[str, object]] = {
    "paper law (off)": {},
    "rate limiter 1.0": {S + "command_rate_fraction": 1.0},
    "x2c' lp 20 ms": {S + "x2c_dot_tau_s": 0.02},
    "x2c' lp 50 ms": {S + "x2c_dot_tau_s": 0.05},
    "vc lp 20 ms + x2c' lp 20 ms": {S + "virtual_control_tau_s": 0.02, S + "x2c_dot_tau_s": 0.02},
    "x2c' lp 50 ms + limiter": {S + "x2c_dot_tau_s": 0.05, S + "command_rate_fraction": 1.0},
    "vc 20 + x2c' 50 ms + limiter": {
        S + "virtual_control_tau_s": 0.02,
        S + "x2c_dot_tau_s": 0.05,
        S + "command_rate_fraction": 1.0,
    },
}
CF = {S + "x2c_filter_damping": 0.7, S + "x2c_dot_source": "filter"}
LIM = {S + "command_rate_fraction": 1.0}
#: Command-filtered backstepping (Farrell et al. 2009): limited filter on the virtual control.
CANDIDATES.update(
    {
        "cmd filter 40 rad/s": {**CF, S + "x2c_filter_wn_rad_s": 40.0},
        "cmd filter 20 rad/s": {**CF, S + "x2c_filter_wn_rad_s": 20.0},
        "cmd filter 30 rad/s": {**CF, S + "x2c_filter_wn_rad_s": 30.0},
        "cmd filter 40 rad/s + limiter": {**CF, S + "x2c_filter_wn_rad_s": 40.0, **LIM},
        "cmd filter 40 + xi + limiter": {
            **CF,
            S + "x2c_filter_wn_rad_s": 40.0,
            S + "compensated_tracking": True,
            **LIM,
        },
        "cmd filter 25 + xi + limiter": {
            **CF,
            S + "x2c_filter_wn_rad_s": 25.0,
            S + "compensated_tracking": True,
            **LIM,
        },
        "cmd filter 60 + xi + limiter": {
            **CF,
            S + "x2c_filter_wn_rad_s": 60.0,
            S + "compensated_tracking": True,
            **LIM,
        },
    }
)
CF25 = {**CF, S + "x2c_filter_wn_rad_s": 25.0, **LIM}
CF40 = {**CF, S + "x2c_filter_wn_rad_s": 40.0, **LIM}
RUD12 = {S + "command_rate_rudder_deg_s": 12.0}  #: a fixed 12 deg/s rudder rate
#: On the inner loop's own feedback: the rates (and angles) into e2, the observer and f2;
#: M2_hat; and a rudder limiter rate of its own.
CANDIDATES.update(
    {
        "cmd filter 25 + limiter + fb 40 rad/s": {**CF25, S + "inner_feedback_wn_rad_s": 40.0},
        "cmd filter 25 + limiter + M2 20 ms": {**CF25, S + "m2_hat_tau_s": 0.02},
        "cmd filter 25 + limiter, rudder 12 deg/s": {**CF25, **RUD12},
        "cmd filter 40 + limiter, rudder 12 deg/s": {**CF40, **RUD12},
    }
)
#: Each controller at the gains the fair-tuning campaign found for it (docs/campaigns/
#: fair_tuning/summary.md), with the one remedy that meets the activity goals.
TUNED = {
    "control.tsmc.k1": [9.422, 9.422, 9.422],
    "control.tsmc.k2": [9.763, 9.763, 9.763],
    "control.baseline.k1": [7.638, 7.638, 7.638],
    "control.baseline.k2": [1.676, 1.676, 1.676],
}
TUNED_NAME = "cmd filter 40 + limiter, rudder 12 deg/s, fair-tuned gains"
CANDIDATES[TUNED_NAME] = {**CF40, **RUD12, **TUNED}
#: The fair-tuned gains' remaining elevator rate: fixed elevator limiter rates, and a low-pass
#: on the inner loop's feedback above the command filter (100-150 rad/s, not 25-40).
FB100 = {S + "inner_feedback_wn_rad_s": 100.0}
FB150 = {S + "inner_feedback_wn_rad_s": 150.0}
#: The remedy configs/autopilot_servo.toml ships (--write-servo-config).
SERVO_NAME = "cmd filter 40 + limiter, rudder 12 deg/s, fb 150 rad/s, fair-tuned gains"
CANDIDATES.update(
    {
        f"cmd filter 40 + limiter, rudder 12, elevator {e} deg/s, fair-tuned gains": {
            **CF40,
            **RUD12,
            S + "command_rate_elevator_deg_s": float(e),
            **TUNED,
        }
        for e in (6, 10, 15)
    }
)
CANDIDATES.update(
    {
        "cmd filter 40 + limiter, rudder 12 deg/s, fb 150 rad/s": {**CF40, **RUD12, **FB150},
        SERVO_NAME: {**CF40, **RUD12, **FB150, **TUNED},
        **{
            f"cmd filter 40 + limiter, rudder 12 deg/s, fb {w} rad/s, fair-tuned gains": {
                **CF40,
                **RUD12,
                S + "inner_feedback_wn_rad_s": float(w),
                **TUNED,
            }
            for w in (60, 100, 300)
        },
        **{
            f"cmd filter 40 + limiter, rudder {r} deg/s, fb 150 rad/s, fair-tuned gains": {
                **CF40,
                S + "command_rate_rudder_deg_s": float(r),
                **FB150,
                **TUNED,
            }
            for r in (15, 20)
        },
        "cmd filter 40 + limiter, fb 150 rad/s, fair-tuned gains": {**CF40, **FB150, **TUNED},
        "cmd filter 40, rudder 12 deg/s, fb 150 rad/s, fair-tuned gains": {
            **CF,
            S + "x2c_filter_wn_rad_s": 40.0,
            **RUD12,
            **FB150,
            **TUNED,
        },
        "cmd filter 25 + limiter, rudder 12 deg/s, fb 150 rad/s, fair-tuned gains": {
            **CF25,
            **RUD12,
            **FB150,
            **TUNED,
        },
        "cmd filter 60 + limiter, rudder 12 deg/s, fb 150 rad/s, fair-tuned gains": {
            **CF,
            S + "x2c_filter_wn_rad_s": 60.0,
            **LIM,
            **RUD12,
            **FB150,
            **TUNED,
        },
    }
)
RATE_GOAL = {"elevator": 6.0, "aileron": 8.0, "rudder": 12.0}  #: 10 % of the servo rate


def fly_one(controller: str, sets: dict[str, object], seed: int | None) -> dict[str, object]:
    """One run's metrics (seed None: truth feedback)."""
    scenario = load_scenario("paper").with_uncertainty(True)
    autopilot = load_autopilot_config(
        None, overrides={"onboard_model.loading": scenario.autopilot_loading, **sets}
    )
    setup = prepare(scenario, controller, load_plant_config(), autopilot)
    if seed is None:
        return run_metrics(fly(setup))
    sensors = load_sensor_config()
    return run_metrics(fly_estimated(setup, sensors.params, seed).loop)


AXES = ("alpha", "beta", "phi")
RMS_GOAL = {"alpha": 0.65, "beta": 0.45, "phi": 2.0}  #: e1 RMS on the EKF, deg
FINAL_GOAL = {"alpha": 0.1, "beta": 0.1, "phi": 0.2}  #: final e1 on the EKF, deg
OVER_GOAL = 0.02  #: share of command samples beyond the servo rate limit
RATIO_GOAL = 2.0  #: integral of |du/dt| on the EKF against truth feedback


def decompose(name: str, controller: str, seed: int) -> str:
    """Quiet-flight (last 6 s) rate RMS of the command and of its parts u1, u2, deg/s."""
    from autopilot.control.layout import output_view

    scenario = load_scenario("paper").with_uncertainty(True)
    autopilot = load_autopilot_config(
        None,
        overrides={"onboard_model.loading": scenario.autopilot_loading, **CANDIDATES[name]},
    )
    setup = prepare(scenario, controller, load_plant_config(), autopilot)
    log = fly_estimated(setup, load_sensor_config().params, seed).loop
    d, t = output_view(log.diagnostics), log.time_s
    quiet = t >= t[-1] - 6.0
    dt = float(t[1] - t[0])

    def rate(x: np.ndarray) -> str:
        r = np.degrees(np.sqrt(np.mean((np.diff(x[quiet], axis=0) / dt) ** 2, axis=0)))
        return "/".join(f"{v:.1f}" for v in r)

    return (
        f"{name} ({controller}, EKF seed {seed}) quiet-flight rate RMS e/a/r deg/s: "
        f"command {rate(d.command)}, u1 {rate(d.u1)}, u2 {rate(d.u2)}"
    )


def per_seed(truth: dict, ekf: list[dict]) -> dict[str, list[float]]:
    """Each goal's measured value per EKF seed (None -> inf), keyed by goal name."""

    def value(r: dict, key: str, name: str) -> float:
        v = r[key][name]
        return math.inf if v is None else float(v)

    out: dict[str, list[float]] = {}
    for s in SURFACES:
        out[f"rate_rms_{s}"] = [value(r, "command_rate_rms_quiet_deg_s", s) for r in ekf]
        out[f"over_{s}"] = [value(r, "command_over_rate_frac", s) for r in ekf]
        out[f"iadu_ekf_{s}"] = [value(r, "iadu_deg", s) for r in ekf]
        out[f"iadu_ratio_{s}"] = [value(r, "iadu_deg", s) / truth["iadu_deg"][s] for r in ekf]
    for a in AXES:
        out[f"rms_{a}"] = [value(r, "e1_rms_deg", a) for r in ekf]
        out[f"final_{a}"] = [abs(value(r, "e1_final_deg", a)) for r in ekf]
    out["diverged"] = [float(r["diverged"]) for r in [truth, *ekf]]
    return out


def study(seeds: list[int], candidates: list[str], controllers: list[str]) -> list[dict]:
    """Every candidate and controller: per-seed activity and tracking, as rows."""
    rows = []
    for name in candidates:
        for controller in controllers:
            sets = CANDIDATES[name]
            truth = fly_one(controller, sets, None)
            ekf = [fly_one(controller, sets, seed) for seed in seeds]
            row: dict = {"candidate": name, "controller": controller, "seeds": seeds}
            row["per_seed"] = per_seed(truth, ekf)
            row["truth_rms"] = {a: truth["e1_rms_deg"][a] for a in AXES}
            summarise(row)
            rows.append(row)
            print(format_row(row), flush=True)
    return rows


def summarise(row: dict) -> None:
    """Add the worst and mean over seeds of each per-seed value to ``row``."""
    for key, values in row["per_seed"].items():
        row[key] = max(values)
        row[f"mean_{key}"] = float(np.mean(values))
    row["diverged"] = bool(row["diverged"])


def goals(row: dict, rows: list[dict]) -> list[tuple[str, float, float, float, bool]]:
    """(goal, bound, mean, worst, met) of one candidate and controller; met on the worst seed."""
    out = []
    for s, bound in RATE_GOAL.items():
        out.append((f"{s} rate RMS quiet, deg/s", bound, *_mw(row, f"rate_rms_{s}"), bound))
    for s in SURFACES:
        out.append((f"{s} beyond rate limit, %", 100 * OVER_GOAL, *_mw(row, f"over_{s}", 100), 0))
    for s in SURFACES:
        out.append((f"{s} iadu EKF/truth", RATIO_GOAL, *_mw(row, f"iadu_ratio_{s}"), 0))
    for a in AXES:
        out.append((f"{a} e1 RMS, deg", RMS_GOAL[a], *_mw(row, f"rms_{a}"), 0))
    for a in AXES:
        out.append((f"{a} final e1, deg", FINAL_GOAL[a], *_mw(row, f"final_{a}"), 0))
    table = [(g, b, m, w, w <= b) for g, b, m, w, _ in out]
    table.append(("nothing diverged", 0.0, 0.0, float(row["diverged"]), not row["diverged"]))
    if row["controller"] == "tsmc":
        base = [
            r for r in rows if r["candidate"] == row["candidate"] and r["controller"] == "baseline"
        ]
        if base:
            for s in SURFACES:
                ratio = [
                    t / b
                    for t, b in zip(
                        row["per_seed"][f"iadu_ekf_{s}"],
                        base[0]["per_seed"][f"iadu_ekf_{s}"],
                        strict=True,
                    )
                ]
                table.append(
                    (
                        f"{s} iadu TSMC/baseline",
                        1.0,
                        float(np.mean(ratio)),
                        max(ratio),
                        max(ratio) < 1.0,
                    )
                )
    return table


def _mw(row: dict, key: str, scale: float = 1.0) -> tuple[float, float]:
    return scale * row[f"mean_{key}"], scale * row[key]


def goals_table(row: dict, rows: list[dict]) -> str:
    """The Markdown goals table of one candidate and controller."""
    table = goals(row, rows)
    met = sum(t[4] for t in table)
    lines = [
        f"\n{row['candidate']} ({row['controller']}), seeds {row['seeds']}: "
        f"{met}/{len(table)} goals met",
        "| goal | bound | mean | worst | met |",
        "|---|---|---|---|---|",
    ]
    for g, b, m, w, ok in table:
        lines.append(f"| {g} | {b:g} | {m:.3g} | {w:.3g} | {'yes' if ok else 'no'} |")
    return "\n".join(lines)


def activity_met(row: dict) -> bool:
    """Whether the worst seed meets every activity goal (rate RMS, share, ratio)."""
    return all(
        row[f"rate_rms_{s}"] <= RATE_GOAL[s]
        and row[f"over_{s}"] <= OVER_GOAL
        and row[f"iadu_ratio_{s}"] <= RATIO_GOAL
        for s in SURFACES
    )


HEADER = (
    "| candidate | ctrl | rate RMS e/a/r deg/s | beyond limit e/a/r % | iadu EKF/truth e/a/r "
    "| e1 RMS a/b/p deg | final a/b/p deg | diverged |\n|---|---|---|---|---|---|---|---|"
)


def slashed(r: dict, key: str, names: tuple[str, ...], spec: str, scale: float = 1.0) -> str:
    """``scale * r[f"{key}_{name}"]`` for each name, formatted by ``spec``, joined by "/"."""
    return "/".join(format(scale * r[f"{key}_{n}"], spec) for n in names)


def format_row(r: dict) -> str:
    """One Markdown table row: the worst seed of each value."""
    rate = slashed(r, "rate_rms", SURFACES, ".1f")
    over = slashed(r, "over", SURFACES, ".1f", 100.0)
    ratio = slashed(r, "iadu_ratio", SURFACES, ".1f")
    rms, fin = slashed(r, "rms", AXES, ".2f"), slashed(r, "final", AXES, ".3f")
    return (
        f"| {r['candidate']} | {r['controller']} | {rate} | {over} | {ratio} | {rms} | {fin} "
        f"| {'yes' if r['diverged'] else 'no'} |"
    )


def both_met(rows: list[dict]) -> list[str]:
    """Candidates whose TSMC and baseline rows both meet every activity goal, none diverged."""
    out = []
    for name in dict.fromkeys(r["candidate"] for r in rows):
        mine = {r["controller"]: r for r in rows if r["candidate"] == name}
        if {"tsmc", "baseline"} <= set(mine) and all(
            activity_met(r) and not r["diverged"] for r in mine.values()
        ):
            out.append(name)
    return out


def both_summary(name: str, rows: list[dict]) -> str:
    """Tracking of each controller and the TSMC's activity against the baseline's, one candidate."""
    mine = {r["controller"]: r for r in rows if r["candidate"] == name}
    lines = [f"activity goals met by both controllers (worst seed), nothing diverged: {name}"]
    for c in ("tsmc", "baseline"):
        r = mine[c]
        lines.append(
            f"  {c}: e1 RMS {slashed(r, 'rms', AXES, '.2f')} deg, final "
            f"{slashed(r, 'final', AXES, '.3f')} deg (worst seed; mean RMS "
            f"{slashed(r, 'mean_rms', AXES, '.2f')})"
        )
    ratio = [t for t in goals(mine["tsmc"], rows) if "TSMC/baseline" in t[0]]
    lines.append(
        "  iadu TSMC/baseline e/a/r: worst "
        + "/".join(f"{t[3]:.2f}" for t in ratio)
        + ", mean "
        + "/".join(f"{t[2]:.2f}" for t in ratio)
        + " (below the baseline: "
        + ", ".join(f"{t[0].split()[0]} {'yes' if t[4] else 'no'}" for t in ratio)
        + ")"
    )
    return "\n".join(lines)


def figure(rows: list[dict], path: Path) -> None:
    """Quiet-flight command-rate RMS against e1 RMS per surface and its axis, a point per row.

    The candidates under which both controllers meet every activity goal are ringed, the
    shipped one (``SERVO_NAME``) in red.
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    fig = Figure(figsize=(17.0, 6.0), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    names = list(dict.fromkeys(r["candidate"] for r in rows))
    palette = [*colormaps["tab20"].colors, *colormaps["tab20b"].colors]
    colours = {n: palette[k % len(palette)] for k, n in enumerate(names)}
    ringed = set(both_met(rows))
    pairs = (("elevator", "alpha"), ("rudder", "beta"), ("aileron", "phi"))
    for k, (surface, axis) in enumerate(pairs):
        ax = fig.add_subplot(1, 3, k + 1)
        for r in rows:
            marker = "o" if r["controller"] == "tsmc" else "s"
            x, y = r[f"rms_{axis}"], r[f"rate_rms_{surface}"]
            ax.scatter(
                x,
                y,
                marker=marker,
                color=colours[r["candidate"]],
                label=r["candidate"] if r["controller"] == "tsmc" else None,
            )
            if r["candidate"] in ringed:
                shipped = r["candidate"] == SERVO_NAME
                ax.scatter(
                    x,
                    y,
                    s=300 if shipped else 200,
                    facecolors="none",
                    edgecolors="red" if shipped else "0.4",
                    linewidths=2.0 if shipped else 0.8,
                )
        ax.axhline(RATE_GOAL[surface], color="k", ls="--", lw=0.8)
        ax.axvline(RMS_GOAL[axis], color="gray", ls=":", lw=0.8)
        ax.set_yscale("log")
        ax.set_xscale("log")
        ax.set_xlabel(f"worst-seed e1 RMS of {axis} on the EKF (deg); goal dotted")
        ax.set_ylabel(f"worst-seed {surface} command-rate RMS, quiet (deg/s); goal dashed")
        ax.grid(True, which="both", alpha=0.3)
        ax.xaxis.set_minor_formatter(NullFormatter())
    if ringed:
        fig.suptitle(
            "ringed: every activity goal met by both controllers, worst seed; red: "
            f"configs/autopilot_servo.toml ({SERVO_NAME})",
            fontsize=9,
        )
    fig.legend(
        *fig.axes[0].get_legend_handles_labels(),
        loc="outside right center",
        fontsize=5.5,
        title="o TSMC, s baseline",
        title_fontsize=6,
    )
    fig.savefig(path)


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v))  # type: ignore[arg-type]


SERVO_HEADER = """\
# The autopilot config with the command smoothing under which both controllers keep their
# surfaces within what a servo flies on the EKF (paper scenario, uncertainties, seeds 1-5):
# configs/autopilot.toml with the keys of the candidate
# "{name}"
# of benchmarks/studies/command_smoothing.py replaced, each controller at its fair-tuned
# gains (docs/campaigns/fair_tuning/summary.md). Written by
#   python benchmarks/studies/command_smoothing.py --write-servo-config PATH
# (do not edit by hand; tests/gcs_tools/test_servo_config.py checks it is up to date and
# flies it). Fly it with
#   f16-sitl offline --autopilot-config configs/autopilot_servo.toml --estimator ekf \\
#       --uncertainty on --seed 1 --controller tsmc   (or baseline)
{keys}
"""


def servo_config(base: str, sets: dict[str, object], name: str) -> str:
    """``base`` (TOML text) with each dotted key of ``sets`` given its value, comments kept.

    The trailing comment of a replaced key stays in its column; a gain's keeps its
    annotation (up to the first ``;``) and says "fair-tuned" instead of the paper's value.
    """
    import re
    import textwrap

    lines, section, done = base.splitlines(keepends=True), "", set()
    for i, line in enumerate(lines):
        head = re.match(r"\s*\[([\w.]+)\]", line)
        if head:
            section = head.group(1)
            continue
        m = re.match(r"(\s*\w+\s*=\s*)(\[[^\]]*\]|\"[^\"]*\"|[^\s#]+)(\s*)(#[^\n]*)?", line)
        key = f"{section}.{line.split('=')[0].strip()}" if m else ""
        if key not in sets:
            continue
        lead, value = m.group(1), _toml_value(sets[key])
        comment = m.group(4) or ""
        if key.endswith((".k1", ".k2")):
            comment = comment.split(";")[0].rstrip() + "; fair-tuned"
        pad = max(1, len(m.group(1) + m.group(2) + m.group(3)) - len(lead + value))
        lines[i] = (lead + value + " " * pad + comment).rstrip() + "\n"
        done.add(key)
    missing = set(sets) - done
    if missing:
        raise KeyError(f"keys not in the base config: {sorted(missing)}")
    keys = textwrap.fill(
        "Replaced: " + ", ".join(k.removeprefix("control.") for k in sets) + ".",
        width=92,
        initial_indent="# ",
        subsequent_indent="# ",
    )
    return SERVO_HEADER.format(name=name, keys=keys) + "".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    p.add_argument("--candidates", nargs="+", default=list(CANDIDATES), choices=list(CANDIDATES))
    p.add_argument("--controllers", nargs="+", default=["tsmc", "baseline"])
    p.add_argument("--out", type=Path, default=Path("smoothing_study"))
    p.add_argument(
        "--from-json", type=Path, nargs="+", help="re-render the tables of saved studies, no runs"
    )
    p.add_argument(
        "--merge",
        type=Path,
        help="a saved study whose rows are kept, the rows flown now replacing theirs",
    )
    p.add_argument(
        "--decompose",
        choices=list(CANDIDATES),
        help="only print the rate RMS of the command, u1 and u2 of this candidate (first seed)",
    )
    p.add_argument(
        "--write-servo-config",
        type=Path,
        metavar="PATH",
        help=f"only write configs/autopilot.toml with the keys of {SERVO_NAME!r} to PATH",
    )
    args = p.parse_args()
    if args.write_servo_config:
        from simlink.config import default_config_path

        base = default_config_path("autopilot.toml").read_text()
        args.write_servo_config.write_text(servo_config(base, CANDIDATES[SERVO_NAME], SERVO_NAME))
        print(f"wrote {args.write_servo_config}")
        return
    if args.decompose:
        for c in args.controllers:
            print(decompose(args.decompose, c, args.seeds[0]))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    print(HEADER, flush=True)
    if args.from_json:
        rows = [r for f in args.from_json for r in json.loads(f.read_text())]
        for r in rows:
            print(format_row(r))
    else:
        rows = study(args.seeds, args.candidates, args.controllers)
    if args.merge:
        new = {(r["candidate"], r["controller"]): r for r in rows}
        old = json.loads(args.merge.read_text())
        keys = [(r["candidate"], r["controller"]) for r in old]
        rows = [new.pop(k, r) for k, r in zip(keys, old, strict=True)] + list(new.values())
    (args.out / "smoothing_study.json").write_text(json.dumps(rows, indent=1) + "\n")
    for r in rows:
        print(goals_table(r, rows))
    meeting = [r for r in rows if activity_met(r) and not r["diverged"]]
    print(
        "\nactivity goals met (worst seed) by:",
        [f"{r['candidate']} ({r['controller']})" for r in meeting] or "none",
    )
    for c in ("tsmc", "baseline"):
        best = [r for r in meeting if r["controller"] == c]
        if best:
            b = min(best, key=lambda r: max(r[f"rms_{a}"] / RMS_GOAL[a] for a in AXES))
            print(
                f"best tracking under the activity goals, {c}: {b['candidate']}: e1 RMS "
                f"{slashed(b, 'rms', AXES, '.2f')} deg, final "
                f"{slashed(b, 'final', AXES, '.3f')} deg (worst seed)"
            )
    for name in both_met(rows):
        print(both_summary(name, rows))
    figure(rows, args.out / "smoothing_tradeoff.png")
    print(f"wrote {args.out / 'smoothing_study.json'} and {args.out / 'smoothing_tradeoff.png'}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
