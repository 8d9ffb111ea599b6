"""``f16-gcs``: command targets, fly scenarios, monitor telemetry and tune parameters.

Subcommands::

    f16-gcs command --alpha-deg A --beta-deg B --phi-deg P [--at-s T] [--user-1]
    f16-gcs scenario FILE [--trim-alpha-deg X] [--no-arm]
    f16-gcs monitor [--duration-s S] [--once]
    f16-gcs param list | get NAME | set NAME VALUE
    f16-gcs keygen FILE [--passphrase WORD]

Every subcommand that talks to the vehicle takes ``--host`` (127.0.0.1), ``--port``
(18570), ``--timeout-s`` (how long to wait for each answer, wall clock), ``--tlog PATH``
(record the link) and ``--signing-key FILE`` (sign the link with the vehicle's key; a
vehicle with a signed link ignores a ground station without it). ``keygen`` writes a new
key file (mode 0600): random, or MAVProxy's key of a passphrase.

``scenario`` resolves ``"trim"`` to ``--trim-alpha-deg`` or else to the vehicle's current
angle of attack. On a vehicle waiting to be armed (a lockstep run) it uploads the whole
schedule, time-tagged from simulated t = 0, and then arms, so no target is late; without
``--trim-alpha-deg`` it must arm first to hear the angle of attack, and the schedule then
starts at the simulated time it heard it. On a vehicle already flying, the schedule starts
at the vehicle's current simulated time.

Exit status: 0 done; 1 the vehicle refused (a DENIED or UNSUPPORTED command, a parameter
it kept, a scenario it could not fly) or the input is wrong; 2 the vehicle did not answer
(the message names the address waited on).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from gcs_tools import commands
from gcs_tools.link import (
    LOOPBACK,
    PARAM_NAME_MAX,
    GcsLink,
    LinkTimeout,
    Message,
    StatusText,
    Telemetry,
    decode_statustext,
    float32,
    is_from_vehicle,
    message_type,
    update_telemetry,
)
from gcs_tools.replay.cli import add_subcommands
from gcs_tools.scenario import load_scenario
from simlink.config import ConfigError
from simlink.signing import KeyFileError, generate_key, key_from_passphrase, read_key, write_key

if TYPE_CHECKING:
    from gcs_tools.report.live_view import LiveView

STATUSTEXT_WAIT_S = 1.0  #: how long to wait for the reason after a refusal, s
POLL_S = 0.1  #: receive wait of the display loops, s
REFRESH_TTY_S = 0.2  #: refresh period of the telemetry line on a terminal, s
REFRESH_PIPE_S = 1.0  #: period of telemetry lines when the output is not a terminal, s
RERUN_SPAWN = "spawn"  #: ``--rerun`` without an address (gcs_tools.report.live_view.SPAWN)


class _Display:
    """Telemetry folded from every received message, one refreshing line, STATUSTEXTs."""

    def __init__(self, out: TextIO) -> None:
        self.out = out
        self.tty = out.isatty()
        self.tel = Telemetry()
        self.received = 0
        self._open_line = False
        self._next_refresh = 0.0

    def on_message(self, msg: Message) -> None:
        if not is_from_vehicle(msg):
            return
        self.received += 1
        self.tel = update_telemetry(self.tel, msg)
        if message_type(msg) == "STATUSTEXT":
            self.text(decode_statustext(msg))

    def text(self, status: StatusText) -> None:
        self.finish()
        print(_format_text(status), file=self.out, flush=True)

    def show(self, line: str, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now < self._next_refresh:
            return
        self._next_refresh = now + (REFRESH_TTY_S if self.tty else REFRESH_PIPE_S)
        if self.tty:
            print("\r" + line + "\x1b[K", end="", file=self.out, flush=True)
            self._open_line = True
        else:
            print(line, file=self.out, flush=True)

    def finish(self) -> None:
        if self._open_line:
            print(file=self.out, flush=True)
            self._open_line = False


def _format_text(status: StatusText) -> str:
    return f"vehicle {status.severity_name}: {status.text}"


def _num(value: float | None, width: int = 6, digits: int = 2) -> str:
    return (
        "-".rjust(width)
        if value is None or not math.isfinite(value)
        else (f"{value:{width}.{digits}f}")
    )


def _triple(values: tuple[float, float, float] | None) -> str:
    return "-/-/-" if values is None else "/".join(f"{v:.1f}" for v in values)


def format_telemetry(tel: Telemetry) -> str:
    """One line of telemetry: time, mode, alpha/beta/phi against their targets, e1, surfaces.

    Parameters
    ----------
    tel : Telemetry
        The snapshot to show.

    Returns
    -------
    str
        Angles in degrees.
    """
    target = tel.target_deg or (None, None, None)
    mode = tel.mode or "-"
    armed = "" if tel.armed is None else (" armed" if tel.armed else " disarmed")
    return (
        f"t {_num(tel.sim_time_s, 7, 2)} s {mode}{armed} | "
        f"aoa {_num(tel.alpha_now_deg)} (tgt {_num(target[0])}) "
        f"beta {_num(tel.beta_deg)} (tgt {_num(target[1])}) "
        f"phi {_num(tel.phi_deg)} (tgt {_num(target[2])}) deg | "
        f"e1 {_triple(tel.e1_deg)} | elev/ail/rud {_triple(tel.surface_deg)} deg"
    )


def _open(
    args: argparse.Namespace,
    display: _Display | None = None,
    also: Callable[[Message], None] | None = None,
) -> GcsLink:
    def on_message(msg: Message) -> None:
        if display is not None:
            display.on_message(msg)
        if also is not None:
            also(msg)

    return GcsLink(
        (args.host, args.port),
        log_path=args.tlog,
        on_message=None if display is None and also is None else on_message,
        signing_key=None if args.signing_key is None else read_key(args.signing_key),
    )


def _cmd_keygen(args: argparse.Namespace) -> int:
    key = generate_key() if args.passphrase is None else key_from_passphrase(args.passphrase)
    write_key(args.file, key)
    print(f"signing key written to {args.file} (mode 0600)")
    return 0


# ------------------------------------------------------------------------- subcommands
def _cmd_command(args: argparse.Namespace) -> int:
    with _open(args) as link:
        ack = commands.send_target(
            link,
            args.alpha_deg,
            args.beta_deg,
            args.phi_deg,
            args.at_s,
            args.timeout_s,
            args.user_1,
        )
        texts = commands.status_texts(link, 0.0 if ack.accepted else STATUSTEXT_WAIT_S)
    print(f"{ack.command_name}: {ack.result_name}")
    for status in texts:
        print(_format_text(status))
    return 0 if ack.accepted else 1


def _cmd_speed(args: argparse.Namespace) -> int:
    with _open(args) as link:
        ack = commands.change_speed(link, args.airspeed_m_s, args.timeout_s)
        texts = commands.status_texts(link, 0.0 if ack.accepted else STATUSTEXT_WAIT_S)
    print(f"{ack.command_name}: {ack.result_name}")
    for status in texts:
        print(_format_text(status))
    return 0 if ack.accepted else 1


def _wait_controller(link: GcsLink, args: argparse.Namespace) -> None:
    link.wait_for("F16_CONTROLLER_STATUS", args.timeout_s, is_from_vehicle)


def _cmd_scenario(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.file)
    display = _Display(sys.stdout)
    with _open(args, display) as link:
        link.wait_for("HEARTBEAT", args.timeout_s, is_from_vehicle)
        was_armed = bool(display.tel.armed)
        if was_armed:
            _wait_controller(link, args)  # a flight under way: learn its simulated time
        trim_alpha_deg = args.trim_alpha_deg
        if trim_alpha_deg is None:
            if not was_armed:
                if args.no_arm:
                    print(
                        "f16-gcs: the vehicle is not armed, so it sends no angle of attack: "
                        "pass --trim-alpha-deg, or drop --no-arm",
                        file=sys.stderr,
                    )
                    return 1
                _arm(link, args)
                was_armed = True
                _wait_controller(link, args)
            trim_alpha_deg = display.tel.alpha_now_deg
            print(f"trim alpha {trim_alpha_deg:.3f} deg (from the vehicle)")
        base_s = display.tel.sim_time_s or 0.0
        acks = commands.upload_schedule(
            link, scenario, math.radians(trim_alpha_deg), base_s, args.timeout_s
        )
        print(f"{scenario.name}: {len(acks)} targets accepted, t0 = {base_s:.3f} s simulated")
        if not was_armed and not args.no_arm:
            _arm(link, args)
        return _watch(link, display, (base_s, base_s + scenario.duration_s), args.timeout_s)


def _arm(link: GcsLink, args: argparse.Namespace) -> None:
    ack = commands.arm(link, args.timeout_s)
    if not ack.accepted:
        raise commands.CommandRefusedError(ack, "arm")


def _watch(link: GcsLink, display: _Display, span_s: tuple[float, float], stall_s: float) -> int:
    """Show progress until the simulated time reaches ``span_s[1]``; raise if it stops."""
    start_s, end_s = span_s
    last_progress = time.monotonic()
    last_t = display.tel.sim_time_s
    while last_t is None or last_t < end_s:
        link.poll(POLL_S)
        if display.tel.sim_time_s != last_t:
            last_t, last_progress = display.tel.sim_time_s, time.monotonic()
        elif time.monotonic() - last_progress > stall_s:
            display.finish()
            where = "never started" if last_t is None else f"stopped at {last_t:.3f} s"
            raise LinkTimeout(
                f"F16_CONTROLLER_STATUS (simulated time {where})", link.address, stall_s
            )
        if last_t is not None:
            done = min(max((last_t - start_s) / (end_s - start_s), 0.0), 1.0)
            display.show(
                f"[{100.0 * done:3.0f}%] " + format_telemetry(display.tel), force=last_t >= end_s
            )
    display.finish()
    print("scenario done")
    return 0


def _cmd_monitor(args: argparse.Namespace) -> int:
    display = _Display(sys.stdout)
    live = None
    if args.rerun is not None:  # imported here: plain monitoring does not load Rerun
        from gcs_tools.report.live_view import open_live_view, viewer_url

        target = args.rerun if args.rerun == RERUN_SPAWN else viewer_url(args.rerun)
        live = open_live_view(target, f"monitor {args.host}:{args.port}")
    try:
        return _monitor(args, display, live)
    finally:
        if live is not None:
            live.close()


def _monitor(args: argparse.Namespace, display: _Display, live: LiveView | None) -> int:
    with _open(args, display, None if live is None else live.on_message) as link:
        if args.once:
            try:
                _wait_controller(link, args)
            except LinkTimeout:
                if not display.received:
                    raise
            print(format_telemetry(display.tel))
            return 0
        end = None if args.duration_s is None else time.monotonic() + args.duration_s
        while end is None or time.monotonic() < end:
            link.poll(POLL_S if end is None else max(min(POLL_S, end - time.monotonic()), 0))
            display.show(
                format_telemetry(display.tel)
                if display.received
                else f"waiting for telemetry from {args.host}:{args.port} ..."
            )
        display.finish()
        if not display.received:
            raise LinkTimeout("telemetry", link.address, args.duration_s)
    return 0


def _cmd_param(args: argparse.Namespace) -> int:
    with _open(args) as link:
        try:
            return _param_action(link, args)
        except LinkTimeout:
            for status in commands.status_texts(link):
                print(_format_text(status), file=sys.stderr)
            raise


def _param_action(link: GcsLink, args: argparse.Namespace) -> int:
    if args.action == "list":
        table = commands.fetch_params(
            link, (commands.RESENDS + 1) * args.timeout_s, min(0.5, args.timeout_s)
        )
        for p in table.values():
            print(f"{p.name:<16} {p.value:g}")
        print(f"{len(table)} parameters")
        return 0
    if args.action == "get":
        p = commands.get_param(link, args.name, args.timeout_s)
        print(f"{p.name} = {p.value:g}")
        return 0
    p = commands.set_param(link, args.name, args.value, args.timeout_s)
    texts = commands.status_texts(link)
    if not math.isclose(p.value, float32(args.value), rel_tol=1e-6, abs_tol=1e-12):
        print(f"refused: {p.name} stays {p.value:g}")
        for status in texts or commands.status_texts(link, STATUSTEXT_WAIT_S):
            print(_format_text(status))
        return 1
    print(f"{p.name} = {p.value:g}")
    return 0


# ------------------------------------------------------------------------- command line
def _param_name(text: str) -> str:
    if not text or len(text) > PARAM_NAME_MAX or not text.isascii():
        raise argparse.ArgumentTypeError(f"{text!r}: 1 to {PARAM_NAME_MAX} ASCII characters")
    return text


def _port(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"must be a port in [1, 65535], got {text!r}")
    return int(text)


def _parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--host", default=LOOPBACK, help="flight computer host (%(default)s)")
    common.add_argument(
        "--port", type=_port, default=18570, help="the flight computer's GCS port (%(default)s)"
    )
    common.add_argument(
        "--timeout-s", type=float, default=3.0, help="wait for each answer, s (%(default)s)"
    )
    common.add_argument("--tlog", default=None, help="record the link to this .tlog")
    common.add_argument(
        "--signing-key",
        metavar="FILE",
        default=None,
        help="sign the link with this key file (the vehicle's --signing-key)",
    )
    parser = argparse.ArgumentParser(
        prog="f16-gcs",
        description="Ground station of the F-16 SITL: targets, scenarios, "
        "telemetry, parameters. Exit status: 0 done, 1 refused, 2 no answer.",
    )
    sub = parser.add_subparsers(dest="subcommand", required=True)

    cmd = sub.add_parser("command", parents=[common], help="send one alpha/beta/phi target")
    cmd.add_argument("--alpha-deg", type=float, required=True)
    cmd.add_argument("--beta-deg", type=float, required=True)
    cmd.add_argument("--phi-deg", type=float, required=True)
    cmd.add_argument(
        "--at-s", type=float, default=0.0, help="simulated time it takes effect, s (0: now)"
    )
    cmd.add_argument("--user-1", action="store_true", help="send it as MAV_CMD_USER_1")
    cmd.set_defaults(run=_cmd_command)

    speed = sub.add_parser(
        "speed", parents=[common], help="set the airspeed target (MAV_CMD_DO_CHANGE_SPEED)"
    )
    speed.add_argument(
        "--airspeed-m-s",
        type=float,
        required=True,
        help="airspeed target, m/s (-1: no change, -2: the airspeed at engagement)",
    )
    speed.set_defaults(run=_cmd_speed)

    scen = sub.add_parser("scenario", parents=[common], help="fly a scenario's schedule")
    scen.add_argument("file", help="scenario TOML, or a name in configs/scenarios")
    scen.add_argument(
        "--trim-alpha-deg",
        type=float,
        default=None,
        help='alpha for "trim" targets, deg (default: the vehicle\'s alpha)',
    )
    scen.add_argument("--no-arm", action="store_true", help="do not arm the vehicle")
    scen.set_defaults(run=_cmd_scenario)

    mon = sub.add_parser("monitor", parents=[common], help="live telemetry")
    mon.add_argument("--duration-s", type=float, default=None, help="stop after, s (wall)")
    mon.add_argument("--once", action="store_true", help="print one line and exit")
    mon.add_argument(
        "--rerun",
        nargs="?",
        const=RERUN_SPAWN,
        metavar="ADDR",
        help="also stream the telemetry live to a Rerun viewer: without ADDR spawn one on "
        "127.0.0.1:9876 (or use the one there); ADDR rerun+http://HOST:PORT/proxy, HOST:PORT "
        "or PORT connects to a running one. No viewer: one line, and monitoring goes on",
    )
    mon.set_defaults(run=_cmd_monitor)

    par = sub.add_parser("param", help="list, read or set parameters")
    actions = par.add_subparsers(dest="action", required=True)
    actions.add_parser("list", parents=[common])
    actions.add_parser("get", parents=[common]).add_argument("name", type=_param_name)
    setter = actions.add_parser("set", parents=[common])
    setter.add_argument("name", type=_param_name)
    setter.add_argument("value", type=float)
    par.set_defaults(run=_cmd_param)

    keygen = sub.add_parser("keygen", help="write a new signing key file (mode 0600)")
    keygen.add_argument("file", help="the key file to create (never overwritten)")
    keygen.add_argument(
        "--passphrase",
        metavar="WORD",
        help="derive the key from this word as MAVProxy does (sha256), instead of random",
    )
    keygen.set_defaults(run=_cmd_keygen)
    add_subcommands(sub)
    regress = sub.add_parser("regress", help="make a recorded flight a regression test")
    regress_sub = regress.add_subparsers(dest="regress_action", required=True)
    add = regress_sub.add_parser(
        "add", help="copy a run folder into a flights folder, with its flight.toml"
    )
    add.add_argument("run_dir", help="a run folder of f16-sitl run")
    add.add_argument("--to", required=True, help="the flights folder (e.g. tests/flights)")
    add.add_argument(
        "--mode",
        choices=("exact", "refly"),
        default="refly",
        help="exact: the replay bit for bit; refly: flown again, metrics within tolerance",
    )
    add.add_argument(
        "--tolerance",
        action="append",
        default=[],
        metavar="KEY=[abs:|rel:]N",
        help="a metric's tolerance (refly), e.g. e1_rms_deg.beta=rel:0.05; repeatable",
    )
    add.set_defaults(run=_cmd_regress_add)
    export = sub.add_parser("export", help="a run folder's series as one table (Parquet, CSV)")
    export.add_argument("run_dir", help="a run folder of f16-sitl run")
    export.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    export.add_argument("--out", help="the file (default: RUN_DIR/series.parquet or .csv)")
    export.set_defaults(run=_cmd_export)
    return parser


def _cmd_export(args: argparse.Namespace) -> int:
    """``f16-gcs export RUN_DIR``: the file written, and its size, in one line."""
    from gcs_tools.replay.export import export_run

    path, rows = export_run(Path(args.run_dir), args.format, args.out)
    print(f"{path} ({rows} steps)")
    return 0


def _cmd_regress_add(args: argparse.Namespace) -> int:
    """``f16-gcs regress add RUN_DIR --to DIR``: the new flight folder, in one line."""
    from gcs_tools.regress.add import add_flight, parse_tolerances

    dest = add_flight(
        Path(args.run_dir), Path(args.to), args.mode, parse_tolerances(args.tolerance)
    )
    print(f"flight {dest} ({args.mode}); check it with: pytest --flights {args.to}")
    return 0


def _campaign_folder(run_dirs: list[str]) -> bool:
    from gcs_tools.campaign.cli import is_campaign

    return len(run_dirs) == 1 and is_campaign(Path(run_dirs[0]))


def _cmd_campaign_report(args: argparse.Namespace) -> int:
    """The report of a campaign folder (pass rates, maps, worst cases, search)."""
    from gcs_tools.campaign.report import write_campaign_report

    folder = Path(args.run_dirs[0])
    out = Path(args.out) if args.out else folder / "report"
    summary = write_campaign_report(folder, out)
    print(f"campaign report: {out / 'summary.md'} ({summary['rows']} runs)")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run ``f16-gcs``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 done, 1 refused or bad input, 2 no answer from the vehicle.
    """
    args = _parser().parse_args(argv)
    if args.subcommand == "report" and _campaign_folder(args.run_dirs):
        args.run = _cmd_campaign_report
    try:
        return int(args.run(args))
    except LinkTimeout as exc:
        hint = (
            ""
            if getattr(args, "signing_key", "") is not None
            else " (a vehicle with a signed link ignores unsigned ground stations: "
            "pass --signing-key FILE)"
        )
        print(f"f16-gcs: {exc}{hint}", file=sys.stderr)
        return 2
    except (commands.CommandRefusedError, commands.UnknownParameterError) as exc:
        print(f"f16-gcs: refused: {exc}", file=sys.stderr)
        return 1
    except (ConfigError, KeyFileError) as exc:
        print(f"f16-gcs: {exc}", file=sys.stderr)
        return 1
    except (FileNotFoundError, ValueError) as exc:
        print(f"f16-gcs: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        if not hasattr(args, "port"):  # replay, report, keygen: a file (the message names it)
            print(f"f16-gcs: {exc}", file=sys.stderr)
            return 1
        print(f"f16-gcs: cannot talk to {args.host}:{args.port}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
