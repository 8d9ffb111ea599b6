"""``f16-sitl``: fly a scenario; ``offline`` runs the plant and flight-computer cores in process."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from autopilot.config import ConfigError as AutopilotConfigError
from autopilot.config import default_config_path as ap_default_config_path
from autopilot.config import load_autopilot_config, parse_overrides
from gcs_tools.closed_loop import CONTROLLERS, LoopLog, fly, prepare
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.link import LinkTimeout
from gcs_tools.metrics import estimation_metrics, tracking_metrics
from gcs_tools.processes import ChildError
from gcs_tools.replay.flight_series import load_flight_series
from gcs_tools.report import write_report
from gcs_tools.scenario import Scenario, ScenarioError, load_scenario
from gcs_tools.sitl_run import SitlOptions, run_sitl
from sitl_plant.config import ConfigError as PlantConfigError
from sitl_plant.config import build_model, load_plant_config, load_sensor_config
from sitl_plant.trim.solver import TrimError, TrimRequest, trim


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
        "onboard_model.loading": scenario.autopilot_loading, **parse_overrides(args.set)})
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


def _resolve_scenario(args: argparse.Namespace) -> Scenario:
    scenario = load_scenario(args.scenario)
    if args.uncertainty is not None:
        scenario = scenario.with_uncertainty(args.uncertainty == "on")
    return scenario


def sitl_metrics(run_dir: Path, wall_s: float) -> dict[str, object]:
    """The metrics JSON of a SITL run folder, from its logs (same keys as offline)."""
    series = load_flight_series(run_dir)
    plant_report = json.loads((run_dir / "plant.json").read_text())
    metrics = tracking_metrics(series.time_s, series.e1_rad, series.command_rad,
                               series.surface_rad, series.truth[:, 8],
                               bool(plant_report.get("envelope_exceeded", False)))
    metrics["wall_s"] = wall_s
    metrics.update(estimation_metrics(series.time_s, series.truth, series.estimate))
    return metrics


#: The three runs the paper shows: (folder, controller, uncertainty).
COMPARE_RUNS = (("tsmc-nominal", "tsmc", False), ("tsmc-uncertain", "tsmc", True),
                ("baseline-uncertain", "baseline", True))


def _fly_one(args: argparse.Namespace, scenario: Scenario, controller: str,
             out: Path) -> dict[str, object]:
    """One SITL run into ``out``; its metrics (also written to ``out/metrics.json``)."""
    plant_config = load_plant_config(args.plant_config, {"loading": scenario.plant_loading})
    trimmed = trim(TrimRequest(scenario.airspeed_m_s, scenario.altitude_m),
                   build_model(plant_config))
    unc = scenario.coefficient_scaling or scenario.moment_disturbance
    opt = SitlOptions(scenario=scenario, controller=controller, realtime=args.realtime,
                      seed=args.seed, out_dir=out,
                      trim_alpha_rad=trimmed.condition.alpha_rad,
                      plant_config=Path(plant_config.source),
                      sensor_config=Path(load_sensor_config(args.sensor_config).source),
                      autopilot_config=Path(args.autopilot_config or
                                            ap_default_config_path("autopilot.toml")),
                      autopilot_sets=tuple(args.set))
    if not args.quiet:
        print(f"run folder: {out} ({controller}, uncertainty {'on' if unc else 'off'})",
              file=sys.stderr)
    wall_s = run_sitl(opt, progress=None if args.quiet else sys.stderr)
    metrics = {"scenario": scenario.name, "controller": controller, "uncertainty": unc,
               "rate_limits": True, "feedback": "ekf",
               "mode": "realtime" if args.realtime else "lockstep", "seed": args.seed,
               **sitl_metrics(out, wall_s)}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=1) + "\n")
    return metrics


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = _resolve_scenario(args)
    controller = "baseline" if args.controller == "backstepping" else args.controller
    stamp = time.strftime("%Y%m%d-%H%M%S")
    if args.compare:
        out = Path(args.out) if args.out else Path("runs") / f"{scenario.name}-compare-{stamp}"
        plan = [(out / name, ctl, scenario.with_uncertainty(u)) for name, ctl, u in COMPARE_RUNS]
    else:
        unc = "on" if scenario.coefficient_scaling or scenario.moment_disturbance else "off"
        name = f"{scenario.name}-{controller}-unc-{unc}-{stamp}"
        out = Path(args.out) if args.out else Path("runs") / name
        plan = [(out, controller, scenario)]
    results = {}
    try:
        for run_dir, ctl, sc in plan:
            results[run_dir.name] = _fly_one(args, sc, ctl, run_dir)
    except (ChildError, LinkTimeout) as exc:
        print(f"f16-sitl run: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"f16-sitl run: interrupted; children stopped, logs kept in {out}",
              file=sys.stderr)
        return 130
    summary: dict[str, object] = results[out.name] if not args.compare else results
    if args.compare:
        report = write_report([d for d, _, _ in plan], out)
        (out / "metrics.json").write_text(json.dumps(results, indent=1) + "\n")
        if not args.quiet:
            print(report.summary(), file=sys.stderr)
    text = json.dumps(summary, indent=1)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n")
    print(text)
    diverged = any(bool(m["diverged"]) for m in results.values())
    return 1 if diverged else 0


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
    off.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override an autopilot config key")
    off.add_argument("--quiet", action="store_true", help="no progress line")
    off.set_defaults(func=_cmd_offline)
    run = sub.add_parser("run", help="fly a scenario with the plant and the flight computer "
                                     "as two processes over UDP MAVLink")
    run.add_argument("--scenario", default="paper",
                     help="scenario name in configs/scenarios/ or a .toml path (paper)")
    run.add_argument("--controller", choices=("tsmc", "backstepping", "baseline"),
                     default="tsmc")
    run.add_argument("--uncertainty", choices=("on", "off"),
                     help="the paper's uncertainties (default: as the scenario says)")
    run.add_argument("--realtime", action="store_true", help="real time instead of lockstep")
    run.add_argument("--seed", type=int, help="sensor noise seed (default: the config's)")
    run.add_argument("--compare", action="store_true",
                     help="fly the paper's three runs (TSMC without uncertainties, TSMC and "
                          "the baseline with) into one folder, with figures and a table")
    run.add_argument("--out", help="run folder (default: runs/<scenario>-<controller>-...)")
    run.add_argument("--json", help="also write the metrics JSON here")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override an autopilot config key")
    run.add_argument("--plant-config", help="plant config (configs/plant.toml)")
    run.add_argument("--sensor-config", help="sensor config (configs/sensors.toml)")
    run.add_argument("--autopilot-config", help="autopilot config (configs/autopilot.toml)")
    run.add_argument("--quiet", action="store_true", help="no progress line")
    run.set_defaults(func=_cmd_run)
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
