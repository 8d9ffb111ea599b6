"""``f16-sitl``: fly a scenario; ``offline`` runs the plant and flight-computer cores in process."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from autopilot.config import ConfigError as AutopilotConfigError
from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import CONTROLLERS, LoopLog, fly, prepare
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.metrics import estimation_metrics, tracking_metrics
from gcs_tools.scenario import ScenarioError, load_scenario
from sitl_plant.config import ConfigError as PlantConfigError
from sitl_plant.config import load_plant_config, load_sensor_config
from sitl_plant.trim.solver import TrimError


def run_metrics(log: LoopLog) -> dict[str, object]:
    """The metrics JSON of a closed-loop log, with the wall time."""
    metrics = tracking_metrics(log.time_s, log.e1_rad, log.command_rad, log.surface_rad,
                               log.truth[:, 8], log.diverged)
    metrics["wall_s"] = log.wall_s
    return metrics


def _progress(duration_s: float):
    def show(t_s: float) -> None:
        print(f"\rflying: {t_s:5.1f} / {duration_s:.1f} s simulated", end="", file=sys.stderr,
              flush=True)
    return show


def _cmd_offline(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.uncertainty is not None:
        scenario = scenario.with_uncertainty(args.uncertainty == "on")
    autopilot = load_autopilot_config(args.autopilot_config, overrides={
        "onboard_model.loading": scenario.autopilot_loading})
    if not args.quiet:
        print("trimming and loading the compiled kernels (the first run after install compiles "
              "them, about 15 s) ...", file=sys.stderr, flush=True)
    setup = prepare(scenario, args.controller, load_plant_config(args.plant_config), autopilot,
                    rate_limits=not args.no_rate_limits)
    show = None if args.quiet else _progress(scenario.duration_s)
    extra: dict[str, object] = {}
    if args.estimator == "ekf":
        sensors = load_sensor_config(args.sensor_config)
        seed = sensors.seed if args.seed is None else args.seed
        est = fly_estimated(setup, sensors.params, seed, progress=show)
        log = est.loop
        extra = {"seed": seed, **estimation_metrics(log.time_s, log.truth, est.estimate),
                 "estimator_rejections": est.rejections}
    else:
        log = fly(setup, progress=show)
    if not args.quiet:
        print(file=sys.stderr)
    metrics = {"scenario": scenario.name, "controller": args.controller,
               "uncertainty": scenario.coefficient_scaling or scenario.moment_disturbance,
               "rate_limits": not args.no_rate_limits,
               "feedback": "ekf" if args.estimator == "ekf" else "truth",
               **run_metrics(log), **extra}
    text = json.dumps(metrics, indent=1)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n")
    print(text)
    return 1 if metrics["diverged"] else 0


def build_parser() -> argparse.ArgumentParser:
    """The ``f16-sitl`` argument parser."""
    parser = argparse.ArgumentParser(prog="f16-sitl", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    off = sub.add_parser("offline", help="fly a scenario in one process (no MAVLink)")
    off.add_argument("--scenario", default="paper",
                     help="scenario name in configs/scenarios/ or a .toml path (paper)")
    off.add_argument("--controller", choices=CONTROLLERS, default="tsmc")
    off.add_argument("--uncertainty", choices=("on", "off"),
                     help="the paper's uncertainties (default: as the scenario says)")
    off.add_argument("--no-rate-limits", action="store_true",
                     help="actuators without rate limits (ablation)")
    off.add_argument("--json", help="also write the metrics JSON here")
    off.add_argument("--plant-config", help="plant config (configs/plant.toml)")
    off.add_argument("--autopilot-config", help="autopilot config (configs/autopilot.toml)")
    off.add_argument("--estimator", choices=("truth", "ekf"), default="truth",
                     help="feedback: the true state, or sensors and the EKF (truth)")
    off.add_argument("--seed", type=int, help="sensor noise seed (default: the config's)")
    off.add_argument("--sensor-config", help="sensor config (configs/sensors.toml)")
    off.add_argument("--quiet", action="store_true", help="no progress line")
    off.set_defaults(func=_cmd_offline)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``f16-sitl``."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ScenarioError, PlantConfigError, AutopilotConfigError, TrimError, ValueError) as exc:
        print(f"f16-sitl: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
