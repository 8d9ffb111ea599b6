"""``f16-plant``: the F-16 plant's command line (trim, open-loop flight, the SITL plant)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from simlink.config import ConfigError, parse_overrides
from simlink.endpoint import address_argument, port_argument
from simlink.files import FileWriteError, fatal, write_text_whole
from simlink.shutdown import StopSignal
from simlink.signing import KeyFileError, read_key
from sitl_plant.config import Loading, PlantConfig, build_model, load_plant_config, trim_model
from sitl_plant.runtime.open_loop import fly_open_loop
from sitl_plant.runtime.server import (
    GroundImpactError,
    ServerSettings,
    StallError,
    build_server,
)
from sitl_plant.sensor_config import load_sensor_config, seed_argument
from sitl_plant.sweep import ActuatorSweep, SweepSpecError, parse_sweep
from sitl_plant.trim.solver import TrimError, TrimRequest, TrimResult, trim


def _config_with_overrides(args: argparse.Namespace) -> PlantConfig:
    config = load_plant_config(args.config)
    if args.loading is not None:
        if args.loading not in config.loadings:
            raise ConfigError(
                f"--loading {args.loading!r}: not among {sorted(config.loadings)}"
                f" in {config.source}"
            )
        config = dataclasses.replace(config, loading_name=args.loading)
    if args.mass_kg is not None or args.xcg is not None:
        loading = Loading(
            args.mass_kg if args.mass_kg is not None else config.loading.mass_kg,
            args.xcg if args.xcg is not None else config.loading.xcg_frac_cbar,
        )
        config = dataclasses.replace(
            config,
            loadings={**config.loadings, "command-line": loading},
            loading_name="command-line",
        )
    return config


def trim_summary(result: TrimResult) -> dict[str, float]:
    """The trim as a flat dict in the units people read (degrees, newtons)."""
    c, u = result.condition, result.command
    return {
        "airspeed_m_s": c.airspeed_m_s,
        "altitude_m": -c.position_ned_m[2],
        "alpha_deg": math.degrees(c.alpha_rad),
        "beta_deg": math.degrees(c.beta_rad),
        "theta_deg": math.degrees(c.theta_rad),
        "phi_deg": math.degrees(c.phi_rad),
        "p_deg_s": math.degrees(c.omega_b_rad_s[0]),
        "q_deg_s": math.degrees(c.omega_b_rad_s[1]),
        "r_deg_s": math.degrees(c.omega_b_rad_s[2]),
        "elevator_deg": math.degrees(u.elevator_rad),
        "aileron_deg": math.degrees(u.aileron_rad),
        "rudder_deg": math.degrees(u.rudder_rad),
        "throttle": u.throttle_frac,
        "power_pct": c.power_pct,
        "thrust_n": result.thrust_n,
        "residual": result.residual,
    }


def _cmd_trim(args: argparse.Namespace) -> int:
    config = _config_with_overrides(args)
    model = build_model(config)
    req = TrimRequest(
        args.airspeed_m_s,
        args.altitude_m,
        turn_rate_rad_s=args.turn_rate_rad_s,
        pull_up_rate_rad_s=args.pull_up_rate_rad_s,
    )
    try:
        result = trim(req, model)
    except TrimError as exc:
        print(f"f16-plant trim: {exc}", file=sys.stderr)
        return 2
    summary = {
        "loading": config.loading_name,
        "mass_kg": config.loading.mass_kg,
        "xcg_frac_cbar": config.loading.xcg_frac_cbar,
        **trim_summary(result),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        width = max(len(k) for k in summary)
        for key, value in summary.items():
            text = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {text}")
    return 0


def _cmd_fly(args: argparse.Namespace) -> int:
    config = _config_with_overrides(args)
    model = build_model(config)
    try:
        result = trim(TrimRequest(args.airspeed_m_s, args.altitude_m), model)
    except TrimError as exc:
        print(f"f16-plant fly: {exc}", file=sys.stderr)
        return 2
    try:
        summary = fly_open_loop(
            result,
            model,
            args.duration_s,
            Path(args.out),
            elevator_step_rad=math.radians(args.elevator_step_deg),
            config_text=Path(config.source).read_text(),
            progress=sys.stderr,
        )
    except OSError as exc:
        where = exc.filename or args.out
        raise OSError(f"cannot write {where}: {exc.strerror or exc}") from exc
    print(json.dumps(summary, indent=1))
    return 0


def _write_report(path: Path, report: dict[str, object]) -> None:
    """Write the report whole; a full disk raises ``FileWriteError`` naming the file."""
    write_text_whole(path, json.dumps(report, indent=1), "write the report")


def _cmd_run(args: argparse.Namespace) -> int:
    stop = StopSignal()  # before the warm-up: a signal during it ends the process cleanly
    plant_sets, sensor_sets = {}, {}
    for key, value in parse_overrides(args.set).items():
        if key.startswith("sensors."):
            sensor_sets[key.removeprefix("sensors.")] = value
        else:
            plant_sets[key] = value
    if args.loading is not None:
        plant_sets["loading"] = args.loading
    config = load_plant_config(args.config, plant_sets)
    sensors = load_sensor_config(args.sensors, sensor_sets)
    model = build_model(config)
    try:
        trimmed = trim(TrimRequest(args.airspeed_m_s, args.altitude_m), trim_model(config))
    except TrimError as exc:
        print(f"f16-plant run: {exc}", file=sys.stderr)
        return 2
    seed = sensors.seed if args.seed is None else args.seed
    settings = ServerSettings(
        bind=(args.host, args.port),
        realtime=args.realtime,
        duration_s=args.duration_s,
        watchdog_s=args.watchdog_s,
        connect_timeout_s=args.connect_timeout_s,
        autopilot_address=args.autopilot,
        signing_key=None if args.signing_key is None else read_key(args.signing_key),
        actuator_sweep=args.actuator_sweep,
    )
    try:
        server = build_server(
            model, trimmed, sensors.params, seed, settings, frame_period_us=sensors.frame_period_us
        )
    except OSError as exc:
        print(
            f"f16-plant run: --port {args.port}: cannot bind udp:{args.host}:{args.port}: "
            f"{exc.strerror or exc}",
            file=sys.stderr,
        )
        return 2
    if stop.requested():
        server.close()
        print(f"f16-plant run: {stop.name} before the flight started", file=sys.stderr)
        return 0
    host, port = server.address
    print(f"F16-PLANT READY udp:{host}:{port}", flush=True)
    progress = sys.stderr if args.progress else None
    timing, code = None, 0
    try:
        if args.realtime:
            timing = server.run_realtime(progress, stop.requested)
        else:
            server.run_lockstep(progress, stop.requested)
    except StallError as exc:
        print(f"f16-plant run: {exc}", file=sys.stderr)
        code = 3
    except GroundImpactError as exc:
        print(f"f16-plant run: {exc}", file=sys.stderr)
        code = 5
    finally:
        report = server.report()
        server.close()
    if timing is not None:
        report["loop_timing"] = timing
    if args.report:
        _write_report(Path(args.report), report)
    if stop.requested() and code == 0:
        print(
            f"f16-plant run: {stop.name}: stopped at t = {report['end_time_us'] * 1e-6:.3f} s "
            f"simulated, {report['frames']} frames sent; report written",
            file=sys.stderr,
        )
    return code


def _sweep_argument(text: str) -> ActuatorSweep:
    try:
        return parse_sweep(text)
    except SweepSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", help="plant config (default: configs/plant.toml)")
    p.add_argument("--loading", help="named loading from the config (default: its 'loading')")
    p.add_argument("--mass-kg", type=float, help="override the loading's mass, kg")
    p.add_argument("--xcg", type=float, help="override the loading's c.g., fraction of cbar")
    p.add_argument("--airspeed-m-s", type=float, default=200.0, help="true airspeed (200)")
    p.add_argument("--altitude-m", type=float, default=4000.0, help="altitude (4000)")


def build_parser() -> argparse.ArgumentParser:
    """The ``f16-plant`` argument parser."""
    parser = argparse.ArgumentParser(prog="f16-plant", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p_trim = sub.add_parser("trim", help="trim for level flight, a coordinated turn or a pull-up")
    _add_common(p_trim)
    p_trim.add_argument("--turn-rate-rad-s", type=float, default=0.0)
    p_trim.add_argument("--pull-up-rate-rad-s", type=float, default=0.0)
    p_trim.add_argument("--json", action="store_true", help="print one JSON object")
    p_trim.set_defaults(func=_cmd_trim)
    p_fly = sub.add_parser("fly", help="fly open loop from a level trim and write a run folder")
    _add_common(p_fly)
    p_fly.add_argument("--duration-s", type=float, default=10.0)
    p_fly.add_argument(
        "--elevator-step-deg",
        type=float,
        default=0.0,
        help="elevator step added to the trim at t = 1 s (deg)",
    )
    p_fly.add_argument("--out", default="runs/open-loop", help="run folder")
    p_fly.set_defaults(func=_cmd_fly)
    p_run = sub.add_parser("run", help="serve the plant to a flight computer over UDP MAVLink 2")
    _add_common(p_run)
    p_run.add_argument("--sensors", help="sensor config (default: configs/sensors.toml)")
    p_run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a plant config key (sensors.KEY for the sensor config)",
    )
    p_run.add_argument("--host", default="127.0.0.1", help="address to bind (loopback)")
    p_run.add_argument(
        "--port", type=port_argument, default=4560, help="UDP port (4560; 0 = any free)"
    )
    p_run.add_argument(
        "--autopilot",
        type=address_argument,
        default=None,
        metavar="HOST:PORT",
        help="the flight computer's plant-link address (default: the first flight "
        "computer, system 1 component 1, to speak; everyone else is dropped)",
    )
    p_run.add_argument(
        "--signing-key",
        metavar="FILE",
        help="sign the plant link with this key file (the flight computer's --plant-signing-key)",
    )
    p_run.add_argument("--realtime", action="store_true", help="real time instead of lockstep")
    p_run.add_argument(
        "--duration-s",
        type=float,
        default=None,
        help="stop at this simulated time (default: run until stopped)",
    )
    p_run.add_argument(
        "--seed", type=seed_argument, default=None, help="sensor noise seed (config's)"
    )
    p_run.add_argument(
        "--watchdog-s",
        type=float,
        default=120.0,
        help="lockstep: give up on a silent autopilot whose port is open after this long "
        "(a closed port ends the run within about a second)",
    )
    p_run.add_argument(
        "--connect-timeout-s",
        type=float,
        default=300.0,
        help="how long to wait for the flight computer to appear (300; its "
        "first start after an install compiles its kernels)",
    )
    p_run.add_argument(
        "--actuator-sweep",
        type=_sweep_argument,
        metavar="SPEC",
        help="add a multisine to one surface's command before its servo: "
        "SURFACE[,amplitude_deg=A][,start_s=S] (sitl_plant/sweep.py)",
    )
    p_run.add_argument("--report", help="write counters and timing to this JSON file")
    p_run.add_argument("--progress", action="store_true", help="show simulated time")
    p_run.set_defaults(func=_cmd_run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``f16-plant``."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ConfigError, KeyFileError) as exc:
        print(f"f16-plant: {exc}", file=sys.stderr)
        return 2
    except FileWriteError as exc:  # a file it cannot write (a full disk): named, errno too
        return fatal("f16-plant", exc)
    except OSError as exc:
        print(f"f16-plant: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
