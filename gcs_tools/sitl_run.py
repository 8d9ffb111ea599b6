"""``f16-sitl run``: the plant and the flight computer as two processes, flown from here.

Start the plant (it trims itself at the scenario's condition), start the flight computer
against it, wait for both ready lines and the flight computer's heartbeat, upload the
scenario as time-tagged targets, arm, and watch the flight until the plant has flown the
scenario's duration. Then stop everything and turn the logs into the same metrics JSON
that ``f16-sitl offline`` writes. Ctrl-C, or either child dying, stops the other and says
why. Lockstep is the default: the run is then the same, bit for bit, for the same seed.

Link security: the ground-station link is signed with a key made for the run
(``gcs.key`` in the run folder, mode 0600; ``--insecure`` leaves it unsigned), and the
plant is pinned to the flight computer's plant-link address, which the launcher chooses
(with a fault proxy in between, the plant pairs with the first to speak as the flight
computer instead). ``sign_plant_link`` signs the plant link too (``plant.key``). run.json
says which links were signed, never the keys.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import signal
import socket
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from gcs_tools import commands
from gcs_tools.link import GcsLink, LinkTimeout
from gcs_tools.link_faults import LinkFaults
from gcs_tools.processes import (
    Child,
    ChildError,
    spawn_child,
    start_child,
    stop_children,
    wait_ready,
)
from gcs_tools.scenario import Scenario
from simlink.config import parse_overrides
from simlink.endpoint import LOOPBACK
from simlink.files import EXIT_CANNOT_WRITE
from simlink.signing import generate_key, read_key, write_key
from sitl_plant.sweep import ActuatorSweep

if TYPE_CHECKING:
    from gcs_tools.report.live_view import LiveView

GCS_KEY_FILE = "gcs.key"  #: the run's ground-station link key, in the run folder
PLANT_KEY_FILE = "plant.key"  #: the run's plant link key (``sign_plant_link``)


@dataclass(frozen=True, slots=True)
class SitlOptions:
    """What one SITL run flies and where it writes."""

    scenario: Scenario  #: the scenario (uncertainty switches already applied)
    controller: str  #: "tsmc" or "baseline"
    realtime: bool  #: False: lockstep
    seed: int | None  #: sensor noise seed (None: the sensor config's; f16-sitl resolves it)
    out_dir: Path  #: run folder
    trim_alpha_rad: float  #: the trim alpha the "trim" targets stand for
    plant_config: Path  #: plant config file
    sensor_config: Path  #: sensor config file
    autopilot_config: Path  #: autopilot config file
    autopilot_sets: tuple[str, ...] = ()  #: extra KEY=VALUE overrides for the autopilot
    link_faults: LinkFaults | None = None  #: faults injected on the plant link (a proxy)
    gcs_link_faults: LinkFaults | None = None  #: faults on the ground-station link
    insecure: bool = False  #: leave the ground-station link unsigned
    sign_plant_link: bool = False  #: sign the plant link too
    rerun: str | None = None  #: live view: a Rerun viewer URL, "spawn", or None (none)
    actuator_sweep: ActuatorSweep | None = None  #: a multisine at one actuator input (plant)
    #: the flight computer also sends its telemetry here (a stock ground station's port)
    gcs_announce: tuple[str, int] | None = (LOOPBACK, 14550)


@dataclass(frozen=True, slots=True)
class _LinkPlan:
    """The run's keys and the flight computer's plant-link port (None: not pinned)."""

    gcs_key: Path | None
    plant_key: Path | None
    autopilot_plant_port: int | None
    plant_port: int | None = None  #: the plant's port, chosen here (None: its own choice)


_UNPLANNED = _LinkPlan(None, None, None)  #: no keys, no pin


def _free_udp_port() -> int:
    """A UDP port on loopback free just now (the flight computer binds it next)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((LOOPBACK, 0))
        return int(sock.getsockname()[1])


def _plan_links(opt: SitlOptions) -> _LinkPlan:
    """Write the run's keys (mode 0600) and choose the flight computer's plant port."""
    keys = []
    for wanted, name in ((not opt.insecure, GCS_KEY_FILE), (opt.sign_plant_link, PLANT_KEY_FILE)):
        path = opt.out_dir / name if wanted else None
        if path is not None:
            write_key(path, generate_key(), overwrite=True)
        keys.append(path)
    if opt.link_faults is not None:  # the proxy pairs the two: each learns the other's address
        return _LinkPlan(keys[0], keys[1], None)
    # Both ports chosen here, so that both processes start at once (their start-ups overlap).
    return _LinkPlan(keys[0], keys[1], _free_udp_port(), _free_udp_port())


def _plant_args(opt: SitlOptions, plan: _LinkPlan = _UNPLANNED) -> list[str]:
    sc = opt.scenario
    args = [
        "-m",
        "sitl_plant",
        "run",
        "--port",
        str(plan.plant_port or 0),
        "--config",
        str(opt.plant_config),
        "--sensors",
        str(opt.sensor_config),
        "--loading",
        sc.plant_loading,
        "--airspeed-m-s",
        repr(sc.airspeed_m_s),
        "--altitude-m",
        repr(sc.altitude_m),
        "--duration-s",
        repr(sc.duration_s),
        "--report",
        str(opt.out_dir / "plant.json"),
        "--set",
        f"uncertainty.coefficient_scaling={str(sc.coefficient_scaling).lower()}",
        "--set",
        f"uncertainty.moment_disturbance={str(sc.moment_disturbance).lower()}",
    ]
    if sc.thrust_n is not None:  # the engine bypassed, F_T held
        args += ["--set", f"engine.thrust_n={sc.thrust_n!r}"]
        args += ["--set", f"engine.thrust_from_s={sc.thrust_from_s!r}"]
    if opt.seed is not None:
        args += ["--seed", str(opt.seed)]
    if opt.realtime:
        args.append("--realtime")
    if opt.actuator_sweep is not None:
        args += ["--actuator-sweep", opt.actuator_sweep.to_spec()]
    if plan.autopilot_plant_port is not None:
        args += ["--autopilot", f"{LOOPBACK}:{plan.autopilot_plant_port}"]
    if plan.plant_key is not None:
        args += ["--signing-key", str(plan.plant_key)]
    return args


def autopilot_overrides(opt: SitlOptions) -> dict[str, object]:
    """Every config key the flight computer is started with, beyond its config file."""
    speed_hold = (
        {"autothrottle.enabled": True} if opt.scenario.thrust_mode == "trim_airspeed" else {}
    )
    return {
        "onboard_model.loading": opt.scenario.autopilot_loading,
        **speed_hold,
        **parse_overrides(opt.autopilot_sets),
    }


def _proxy_args(name: str, server: Child, faults: LinkFaults, out_dir: Path) -> list[str]:
    assert server.address is not None
    return [
        "-m",
        "gcs_tools.link_faults",
        "--server",
        f"{server.address[0]}:{server.address[1]}",
        "--spec",
        faults.to_spec(),
        "--name",
        name.upper(),
        "--report",
        str(out_dir / f"{name}.json"),
    ]


def _autopilot_args(
    opt: SitlOptions, plant: tuple[str, int] | None, plan: _LinkPlan = _UNPLANNED
) -> list[str]:
    assert plant is not None
    args = [
        "-m",
        "autopilot",
        "run",
        "--config",
        str(opt.autopilot_config),
        "--plant",
        f"{plant[0]}:{plant[1]}",
        "--gcs-port",
        "0",
        "--gcs-announce",
        "none" if opt.gcs_announce is None else f"{opt.gcs_announce[0]}:{opt.gcs_announce[1]}",
        "--controller",
        opt.controller,
        "--log-dir",
        str(opt.out_dir),
        "--wait-arm",
        "--report",
        str(opt.out_dir / "autopilot.json"),
        "--set",
        f'onboard_model.loading="{opt.scenario.autopilot_loading}"',
    ]
    if opt.scenario.thrust_mode == "trim_airspeed":  # the target comes with the schedule
        args += ["--set", "autothrottle.enabled=true"]
    for item in opt.autopilot_sets:
        args += ["--set", item]
    if opt.realtime:
        args.append("--realtime")
    if plan.gcs_key is None:
        args.append("--insecure")
    else:
        args += ["--signing-key", str(plan.gcs_key)]
    if plan.plant_key is not None:
        args += ["--plant-signing-key", str(plan.plant_key)]
    if plan.autopilot_plant_port is not None:
        args += ["--plant-local-port", str(plan.autopilot_plant_port)]
    return args


def hold_stop_signals() -> None:
    """Ignore further SIGINT/SIGTERM: the children are being stopped and reports written."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)


def _write_provenance(opt: SitlOptions) -> None:
    try:
        _write_provenance_files(opt)
    except OSError as exc:
        where = exc.filename or opt.out_dir
        raise OSError(f"run folder {where}: cannot write: {exc.strerror or exc}") from exc


def _write_provenance_files(opt: SitlOptions) -> None:
    out = opt.out_dir
    out.mkdir(parents=True, exist_ok=True)
    configs = out / "configs"
    configs.mkdir(exist_ok=True)
    for src, name in (
        (opt.plant_config, "plant.toml"),
        (opt.sensor_config, "sensors.toml"),
        (opt.autopilot_config, "autopilot.toml"),
        (Path(opt.scenario.source), "scenario.toml"),
    ):
        shutil.copyfile(src, configs / name)
    try:
        version = metadata.version("f16-tsmc-sitl")
    except metadata.PackageNotFoundError:
        version = "unknown"
    (out / "run.json").write_text(
        json.dumps(
            {
                "software_version": version,
                "python": sys.version.split()[0],
                "scenario": opt.scenario.name,
                "controller": opt.controller,
                "uncertainty": {
                    "coefficient_scaling": opt.scenario.coefficient_scaling,
                    "moment_disturbance": opt.scenario.moment_disturbance,
                },
                "mode": "realtime" if opt.realtime else "lockstep",
                "seed": opt.seed,
                "trim_alpha_rad": opt.trim_alpha_rad,
                "autopilot_overrides": autopilot_overrides(opt),
                "link_faults": opt.link_faults.to_spec() if opt.link_faults else None,
                "gcs_link_faults": opt.gcs_link_faults.to_spec() if opt.gcs_link_faults else None,
                "gcs_link_signed": not opt.insecure,
                "plant_link_signed": opt.sign_plant_link,
                "plant_link_pinned": (
                    "first handshake" if opt.link_faults is not None else "address"
                ),
            },
            indent=1,
        )
        + "\n"
    )


def _fly(
    link: GcsLink, opt: SitlOptions, plant: Child, autopilot: Child, progress: TextIO | None
) -> None:
    link.wait_for("HEARTBEAT", timeout_s=60.0)
    commands.upload_schedule(link, opt.scenario, opt.trim_alpha_rad)
    commands.arm(link, timeout_s=5.0)
    wall0, shown = time.monotonic(), -1.0
    while plant.alive():
        if not autopilot.alive():
            raise ChildError(
                f"autopilot exited with code {autopilot.process.returncode} mid-run: "
                f"{_last_line(autopilot)}"
            )
        for msg in link.poll(0.2):
            sim_s = commands.sim_time_s(msg)
            if progress is not None and sim_s is not None and sim_s - shown >= 0.5:
                shown = sim_s
                rate = sim_s / max(time.monotonic() - wall0, 1e-9)
                print(
                    f"\rflying {opt.scenario.name}: {sim_s:5.1f} / "
                    f"{opt.scenario.duration_s:.1f} s simulated ({rate:4.1f}x real time)",
                    end="",
                    file=progress,
                    flush=True,
                )
            text = commands.status_text(msg)
            if text is not None and progress is not None:
                print(f"\n[autopilot] {text}", file=progress, flush=True)
    if progress is not None:
        print(file=progress, flush=True)
    if plant.process.returncode != 0:
        raise ChildError(f"plant exited with code {plant.process.returncode}: {_last_line(plant)}")


def _last_line(child: Child) -> str:
    """The reason a child gave, and where the rest is.

    Its fatal line if it left one on its standard output (a file it could not write:
    ``simlink.files.fatal``), else the last line of its standard error.
    """
    fatal = child.fatal_line()
    if fatal is not None:
        return f"{fatal} (exit {EXIT_CANNOT_WRITE}: a file it could not write)"
    tail = child.stderr_tail(1) or "(no message)"
    return f"{tail} (all of it: {child.stderr_path})"


def _open_live_view(opt: SitlOptions, progress: TextIO | None) -> LiveView | None:
    """The run's live view (``opt.rerun``), fed by the ground-station link; None without."""
    if opt.rerun is None:
        return None
    from gcs_tools.replay.replay import read_run_info
    from gcs_tools.report.live_view import open_live_view
    from gcs_tools.report.report import recording_name, run_role

    # the name (and so the id) `f16-gcs report` gives this run's .rrd: one recording in the viewer
    name = recording_name(opt.out_dir.name, run_role(read_run_info(opt.out_dir)))
    return open_live_view(opt.rerun, name, verbose=progress is not None)


PORT_ATTEMPTS = 3  #: planned ports taken by another process in between: plan again, so often


def _start_pair(opt: SitlOptions, plan: _LinkPlan, children: list[Child]) -> tuple[Child, Child]:
    """Both processes at once on planned ports, both ready; the ports planned again if taken.

    A port found free here can be taken by another process before the child binds it
    (the children bind after their imports); the child then exits naming the port, and the
    pair is started again on new ports, up to :data:`PORT_ATTEMPTS` times.
    """
    for attempt in range(PORT_ATTEMPTS):
        plant = spawn_child("plant", _plant_args(opt, plan), opt.out_dir)
        to_plant = (LOOPBACK, plan.plant_port or 0)
        autopilot = spawn_child("autopilot", _autopilot_args(opt, to_plant, plan), opt.out_dir)
        pair = [plant, autopilot]
        try:
            wait_ready(plant)
            wait_ready(autopilot)
        except ChildError as exc:
            stop_children(pair)
            if "Address already in use" not in str(exc) or attempt == PORT_ATTEMPTS - 1:
                children.extend(pair)
                raise
            plan = dataclasses.replace(
                plan, autopilot_plant_port=_free_udp_port(), plant_port=_free_udp_port()
            )
            continue
        children.extend(pair)
        return plant, autopilot
    raise AssertionError("unreachable")


def run_sitl(opt: SitlOptions, progress: TextIO | None = sys.stderr) -> float:
    """Fly one SITL run and leave its run folder; return the wall time, s.

    Raises
    ------
    ChildError
        If a child fails to start or dies (the other is stopped first).
    LinkTimeout
        If the flight computer never answers the ground station.
    """
    _write_provenance(opt)
    plan = _plan_links(opt)
    children: list[Child] = []
    live: LiveView | None = None
    wall0 = time.monotonic()
    try:
        if plan.plant_port is not None:
            plant, autopilot = _start_pair(opt, plan, children)
        else:
            assert opt.link_faults is not None  # (only a proxy leaves the ports unplanned)
            plant = start_child("plant", _plant_args(opt, plan), opt.out_dir)
            children.append(plant)
            args = _proxy_args("plant_link_faults", plant, opt.link_faults, opt.out_dir)
            plant_side = start_child("plant_link_faults", args, opt.out_dir)
            children.append(plant_side)
            autopilot = start_child(
                "autopilot", _autopilot_args(opt, plant_side.address, plan), opt.out_dir
            )
            children.append(autopilot)
        gcs_side = autopilot
        if opt.gcs_link_faults is not None:
            args = _proxy_args("gcs_link_faults", autopilot, opt.gcs_link_faults, opt.out_dir)
            gcs_side = start_child("gcs_link_faults", args, opt.out_dir)
            children.append(gcs_side)
        assert gcs_side.address is not None
        if progress is not None:  # for a second ground station (f16-gcs, MAVProxy, MAVSDK)
            key_note = "unsigned" if plan.gcs_key is None else f"key {plan.gcs_key}"
            host, port = gcs_side.address
            print(f"ground-station port: udp:{host}:{port} ({key_note})", file=progress)
        key = None if plan.gcs_key is None else read_key(plan.gcs_key)
        live = _open_live_view(opt, progress)
        with GcsLink(
            gcs_side.address,
            log_path=opt.out_dir / "gcs.tlog",
            signing_key=key,
            on_message=None if live is None else live.on_message,
        ) as link:
            _fly(link, opt, plant, autopilot, progress)
    except KeyboardInterrupt:
        hold_stop_signals()  # a second Ctrl-C must not cut the children's reports short
        raise
    finally:
        stop_children(children)
        if live is not None:
            live.close()
    return time.monotonic() - wall0


__all__ = ["ChildError", "LinkTimeout", "SitlOptions", "run_sitl"]
