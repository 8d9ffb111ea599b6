"""``f16-autopilot``: the flight computer (EKF + attitude controller) as its own process."""

from __future__ import annotations

import argparse
import json
import socket
import sys
from pathlib import Path

import numpy as np

from autopilot.config import flight_law, load_autopilot_config
from autopilot.control import layout as ct
from autopilot.flight.step import initial_flight_state
from autopilot.runtime.flight_computer import FlightComputer, LinkSettings, warm_up_kernels
from autopilot.runtime.tlog import LogWriteError
from simlink.config import ConfigError, parse_overrides
from simlink.endpoint import address_argument, announce_argument, port_argument
from simlink.files import fatal, write_text_whole
from simlink.shutdown import StopSignal
from simlink.signing import KeyFileError, read_key

NO_KEY_MESSAGE = (
    "f16-autopilot: the ground-station link is signed: pass --signing-key FILE "
    "(make one with 'f16-gcs keygen FILE'), or --insecure to accept unsigned ground stations"
)
INSECURE_WARNING = (
    "f16-autopilot: WARNING: --insecure: the ground-station link is unsigned; any local "
    "process can command this vehicle"
)


def _bind_error(args: argparse.Namespace, exc: OSError) -> str:
    """Which of our two ports could not be bound, and why (one line)."""
    for flag, port in (
        ("--gcs-port", args.gcs_port),
        ("--plant-local-port", args.plant_local_port),
    ):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind((args.host, port))
            except OSError as probe_exc:
                return f"{flag} {port}: cannot bind udp:{args.host}:{port}: {probe_exc.strerror}"
    return f"cannot bind the ground-station or plant-link port on {args.host}: {exc}"


def _write_report(path: Path, report: dict[str, object]) -> None:
    write_text_whole(path, json.dumps(report, indent=1) + "\n", "write the report")


def _cmd_run(args: argparse.Namespace) -> int:
    if args.signing_key is None and not args.insecure:
        print(NO_KEY_MESSAGE, file=sys.stderr)
        return 2
    if args.signing_key is not None and args.insecure:
        print("f16-autopilot: --signing-key and --insecure exclude each other", file=sys.stderr)
        return 2
    gcs_key = None if args.signing_key is None else read_key(args.signing_key)
    plant_key = None if args.plant_signing_key is None else read_key(args.plant_signing_key)
    if args.insecure:
        print(INSECURE_WARNING, file=sys.stderr, flush=True)
    stop = StopSignal()  # before the warm-up: a signal during it ends the process cleanly
    config = load_autopilot_config(args.config, parse_overrides(args.set))
    law = flight_law(config, args.controller)
    settings = LinkSettings(
        plant_address=args.plant,
        gcs_bind=(args.host, args.gcs_port),
        gcs_announce=args.gcs_announce,
        realtime=args.realtime,
        wait_arm=args.wait_arm,
        telemetry_hz=config.telemetry_rate_hz,
        failsafe=config.failsafe,
        envelope_rad=config.envelope_rad,
        gcs_limits=config.gcs_link,
        log_dir=Path(args.log_dir) if args.log_dir else None,
        max_runtime_s=args.max_runtime_s,
        gcs_signing_key=gcs_key,
        plant_signing_key=plant_key,
        plant_bind=(args.host, args.plant_local_port),
    )
    limits_rad = np.array(config.tsmc.packed[ct.GN_LIMIT])
    plant_ids = (settings.plant_system_id, settings.plant_component_id)
    warm_up_kernels(law, initial_flight_state(config.estimator), limits_rad, plant_ids)
    if stop.requested():
        print(f"f16-autopilot: {stop.name} before the flight started", file=sys.stderr)
        return 0
    try:
        fc = FlightComputer(
            law,
            initial_flight_state(config.estimator),
            settings,
            limits_rad,
        )
    except LogWriteError:
        raise
    except OSError as exc:
        print(f"f16-autopilot: {_bind_error(args, exc)}", file=sys.stderr)
        return 2
    host, port = fc.gcs.address
    print(f"F16-AUTOPILOT READY udp:{host}:{port}", flush=True)
    failure: LogWriteError | None = None
    try:
        fc.run(stop.requested)
    except LogWriteError as exc:
        failure = exc
    finally:
        fc.close()
    report = fc.report()
    if args.report:
        try:
            _write_report(Path(args.report), report)
        except LogWriteError as exc:
            if failure is None:
                raise
            print(f"f16-autopilot: {exc}", file=sys.stderr)  # the first failure is the cause
    if failure is not None:
        raise failure
    where = f"t = {fc.sim_time_us * 1e-6:.3f} s simulated, {report['frames']} frames flown"
    why = stop.name or "run time limit"
    print(f"f16-autopilot: {why}: stopped at {where}; logs closed", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``f16-autopilot`` argument parser."""
    parser = argparse.ArgumentParser(prog="f16-autopilot", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="fly: plant link in, surfaces out, GCS served")
    run.add_argument("--config", help="autopilot config (default: configs/autopilot.toml)")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a config key, e.g. control.tsmc.k2=[6,6,6]",
    )
    run.add_argument(
        "--controller",
        choices=("tsmc", "baseline", "backstepping"),
        help="controller (default: the config's)",
    )
    run.add_argument(
        "--plant",
        type=address_argument,
        default=("127.0.0.1", 4560),
        help="plant address HOST:PORT (127.0.0.1:4560)",
    )
    run.add_argument("--host", default="127.0.0.1", help="address for ground stations")
    run.add_argument(
        "--gcs-port",
        type=port_argument,
        default=18570,
        help="the port ground stations talk to (18570, PX4 SITL's; 0 = any)",
    )
    run.add_argument(
        "--gcs-announce",
        type=announce_argument,
        default=("127.0.0.1", 14550),
        metavar="HOST:PORT|none",
        help="also send telemetry here, heard from or not: a ground station's own port "
        "(127.0.0.1:14550, where QGroundControl and MAVProxy listen; none: only to those heard)",
    )
    run.add_argument(
        "--signing-key",
        metavar="FILE",
        help="sign the ground-station link with this key file (f16-gcs keygen FILE); "
        "unsigned, MAVLink 1 and wrongly signed frames are refused",
    )
    run.add_argument(
        "--insecure",
        action="store_true",
        help="accept unsigned ground stations (a stock GCS without the key); one of "
        "--signing-key and --insecure is required",
    )
    run.add_argument(
        "--plant-signing-key",
        metavar="FILE",
        help="also sign the plant link with this key file (the plant given the same)",
    )
    run.add_argument(
        "--plant-local-port",
        type=port_argument,
        default=0,
        help="our UDP port on the plant link (0 = any free; the plant can be pinned to it)",
    )
    run.add_argument("--realtime", action="store_true", help="real time instead of lockstep")
    run.add_argument(
        "--wait-arm",
        action="store_true",
        help="speak to the plant only once a ground station arms (the plant's flight, "
        "lockstep or real time, begins then)",
    )
    run.add_argument("--log-dir", help="write plant_link/gcs_link/flight .tlog files here")
    run.add_argument("--report", help="write counters and timing to this JSON file")
    run.add_argument("--max-runtime-s", type=float, help="stop after this much wall time")
    run.set_defaults(func=_cmd_run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``f16-autopilot``."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ConfigError, KeyFileError) as exc:
        print(f"f16-autopilot: {exc}", file=sys.stderr)
        return 2
    except LogWriteError as exc:
        return fatal("f16-autopilot", exc)


if __name__ == "__main__":
    sys.exit(main())
