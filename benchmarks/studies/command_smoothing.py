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


def worst(runs: list[dict], key: str, name: str) -> float:
    """The worst (largest) value of ``runs[*][key][name]`` (inf if any is missing)."""
    values = [r[key][name] for r in runs]
    return math.inf if any(v is None for v in values) else max(values)


def study(seeds: list[int], candidates: list[str], controllers: list[str]) -> list[dict]:
    """Every candidate and controller: worst-seed activity and tracking, as table rows."""
    rows = []
    for name in candidates:
        for controller in controllers:
            sets = CANDIDATES[name]
            truth = fly_one(controller, sets, None)
            ekf = [fly_one(controller, sets, seed) for seed in seeds]
            row = {
                "candidate": name,
                "controller": controller,
                "diverged": any(r["diverged"] for r in [truth, *ekf]),
            }
            for s in SURFACES:
                row[f"rate_rms_{s}"] = worst(ekf, "command_rate_rms_quiet_deg_s", s)
                row[f"over_{s}"] = worst(ekf, "command_over_rate_frac", s)
                row[f"iadu_ratio_{s}"] = worst(ekf, "iadu_deg", s) / truth["iadu_deg"][s]
                row[f"iadu_ekf_{s}"] = worst(ekf, "iadu_deg", s)
            for a in ("alpha", "beta", "phi"):
                row[f"rms_{a}"] = worst(ekf, "e1_rms_deg", a)
                row[f"final_{a}"] = worst(ekf, "e1_final_deg", a)
                row[f"truth_rms_{a}"] = truth["e1_rms_deg"][a]
            rows.append(row)
            print(format_row(row), flush=True)
    return rows


HEADER = (
    "| candidate | ctrl | rate RMS e/a/r deg/s | beyond limit e/a/r % | iadu EKF/truth e/a/r "
    "| e1 RMS a/b/p deg | final a/b/p deg | diverged |\n|---|---|---|---|---|---|---|---|"
)


def format_row(r: dict) -> str:
    """One Markdown table row."""
    rate = "/".join(f"{r[f'rate_rms_{s}']:.1f}" for s in SURFACES)
    over = "/".join(f"{100 * r[f'over_{s}']:.1f}" for s in SURFACES)
    ratio = "/".join(f"{r[f'iadu_ratio_{s}']:.1f}" for s in SURFACES)
    rms = "/".join(f"{r[f'rms_{a}']:.2f}" for a in ("alpha", "beta", "phi"))
    fin = "/".join(f"{r[f'final_{a}']:.3f}" for a in ("alpha", "beta", "phi"))
    return (
        f"| {r['candidate']} | {r['controller']} | {rate} | {over} | {ratio} | {rms} | {fin} "
        f"| {'yes' if r['diverged'] else 'no'} |"
    )


def figure(rows: list[dict], path: Path) -> None:
    """Rudder quiet-flight command-rate RMS against beta RMS, one point per row."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.5), dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for r in rows:
        marker = "o" if r["controller"] == "tsmc" else "s"
        ax.scatter(r["rms_beta"], r["rate_rms_rudder"], marker=marker)
        ax.annotate(
            f"{r['candidate']} ({r['controller']})",
            (r["rms_beta"], r["rate_rms_rudder"]),
            fontsize=6,
        )
    ax.axhline(RATE_GOAL["rudder"], color="k", ls="--", lw=0.8, label="goal 12 deg/s")
    ax.axvline(0.45, color="gray", ls=":", lw=0.8, label="goal beta RMS 0.45 deg")
    ax.set_yscale("log")
    ax.set_xlabel("worst-seed e1 RMS of beta on the EKF (deg)")
    ax.set_ylabel("worst-seed rudder command-rate RMS, 14-20 s (deg/s)")
    ax.legend(loc="best", fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.savefig(path)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    p.add_argument("--candidates", nargs="+", default=list(CANDIDATES), choices=list(CANDIDATES))
    p.add_argument("--controllers", nargs="+", default=["tsmc", "baseline"])
    p.add_argument("--out", type=Path, default=Path("smoothing_study"))
    args = p.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print(HEADER, flush=True)
    rows = study(args.seeds, args.candidates, args.controllers)
    (args.out / "smoothing_study.json").write_text(json.dumps(rows, indent=1) + "\n")
    figure(rows, args.out / "smoothing_tradeoff.png")
    print(f"wrote {args.out / 'smoothing_study.json'} and {args.out / 'smoothing_tradeoff.png'}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
