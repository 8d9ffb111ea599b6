"""``f16-sitl``: fly a scenario; ``offline`` runs the plant and flight-computer cores in process.

The reports (matplotlib, Rerun) and the Rerun live view are imported by the subcommands
that use them, not at start-up: ``f16-sitl offline`` does not pay for them.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import signal
import sys
import time
from pathlib import Path

import numpy as np

from autopilot.config import load_autopilot_config
from autopilot.flight.failsafe import FlightMode
from gcs_tools.closed_loop import CONTROLLERS, fly, prepare, run_metrics
from gcs_tools.estimated_loop import WIRES, fly_estimated
from gcs_tools.link import LinkTimeout
from gcs_tools.link_faults import LinkFaults, LinkFaultsError, parse_link_faults
from gcs_tools.metrics import estimation_metrics, tracking_metrics
from gcs_tools.offline.run import Checkpoints
from gcs_tools.processes import ChildError
from gcs_tools.replay.flight_series import FlightSeries, load_flight_series
from gcs_tools.scenario import Scenario, check_envelope, load_scenario
from gcs_tools.sitl_run import SitlOptions, autopilot_overrides, hold_stop_signals, run_sitl
from simlink.config import ConfigError, default_config_path, parse_overrides
from simlink.endpoint import LOOPBACK, announce_argument
from sitl_plant.config import build_model, load_plant_config
from sitl_plant.dynamics.envelope import ALPHA_MAX_RAD, ALPHA_MIN_RAD, BETA_MAX_RAD
from sitl_plant.sensor_config import load_sensor_config, seed_argument
from sitl_plant.sweep import ActuatorSweep, SweepSpecError, parse_sweep
from sitl_plant.trim.solver import TrimError, TrimRequest, trim

#: ``--rerun`` without an address (:data:`gcs_tools.report.live_view.SPAWN`; that module is
#: imported only when a live view is asked for).
SPAWN = "spawn"

#: The old name of the baseline, still accepted by ``--controller`` with a notice.
BASELINE_ALIAS = "backstepping"
#: What ``--controller`` accepts: the controllers, and the alias.
CONTROLLER_CHOICES = (*CONTROLLERS, BASELINE_ALIAS)
CONTROLLER_HELP = (
    "tsmc (the paper) or baseline (NDO backstepping); backstepping is an alias of baseline"
)


def controller_name(name: str) -> str:
    """The controller a ``--controller`` value names; the alias, with a notice on stderr."""
    if name == BASELINE_ALIAS:
        print(f"f16-sitl: --controller {BASELINE_ALIAS} is an alias of baseline", file=sys.stderr)
        return "baseline"
    return name


def _progress(duration_s: float):
    def show(t_s: float) -> None:
        print(
            f"\rflying: {t_s:5.1f} / {duration_s:.1f} s simulated",
            end="",
            file=sys.stderr,
            flush=True,
        )

    return show


def _diverged(run: str, left_s: float) -> None:
    """The one line that says a run left the flight envelope, and when."""
    print(
        f"f16-sitl: {run} left the flight envelope at t = {left_s:.1f} s (diverged)",
        file=sys.stderr,
    )


def _checkpoints(args: argparse.Namespace, scenario_name: str) -> Checkpoints:
    """``--checkpoint-every``, ``--checkpoint-dir`` and ``--from`` as :class:`Checkpoints`."""
    every = args.checkpoint_every
    if every is not None and not (every > 0.0 and math.isfinite(every)):
        raise ValueError(f"--checkpoint-every {every}: must be a positive number of seconds")
    folder = None
    if every is not None:
        stamp = time.strftime("%Y%m%d-%H%M%S")
        folder = Path(args.checkpoint_dir or f"runs/checkpoints-{scenario_name}-{stamp}")
        if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            raise ValueError(f"--checkpoint-dir {folder}: exists and is not empty")
        folder.mkdir(parents=True, exist_ok=True)
    elif args.checkpoint_dir is not None:
        raise ValueError("--checkpoint-dir needs --checkpoint-every S")
    resume = None if args.from_checkpoint is None else Path(args.from_checkpoint)
    if resume is not None and not resume.is_file():
        raise ValueError(f"--from {resume}: no such checkpoint file")
    return Checkpoints(every, folder, resume)


def _cmd_offline(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.uncertainty is not None:
        scenario = scenario.with_uncertainty(args.uncertainty == "on")
    controller = controller_name(args.controller)
    autopilot = load_autopilot_config(
        args.autopilot_config,
        overrides={
            "onboard_model.loading": scenario.autopilot_loading,
            **parse_overrides(args.set),
        },
    )
    if not args.quiet:
        print(
            "trimming and loading the compiled kernels (the first run after install compiles "
            "them, about 15 s) ...",
            file=sys.stderr,
            flush=True,
        )
    plant_config = load_plant_config(args.plant_config)
    setup = prepare(
        scenario,
        controller,
        plant_config,
        autopilot,
        rate_limits=not args.no_rate_limits,
    )
    show = None if args.quiet else _progress(scenario.duration_s)
    checkpoints = _checkpoints(args, scenario.name)
    extra: dict[str, object] = {}
    if args.estimator == "ekf":
        sensors = load_sensor_config(args.sensor_config)
        seed = sensors.seed if args.seed is None else args.seed
        est = fly_estimated(
            setup, sensors.params, seed, progress=show, wire=args.wire, checkpoints=checkpoints
        )
        log = est.loop
        extra = {
            "seed": seed,
            **estimation_metrics(log.time_s, log.truth, est.estimate),
            "estimator_rejections": est.rejections,
        }
    else:
        log = fly(setup, progress=show, checkpoints=checkpoints)
    if not args.quiet:
        print(file=sys.stderr)
    if checkpoints.every_s is not None and not args.quiet:
        print(f"checkpoints: {checkpoints.folder}", file=sys.stderr)
    unc = scenario.coefficient_scaling or scenario.moment_disturbance
    metrics = {
        "scenario": scenario.name,
        "controller": controller,
        "uncertainty": unc,
        "rate_limits": not args.no_rate_limits,
        "feedback": "ekf" if args.estimator == "ekf" else "truth",
        **run_metrics(log, _servo_rate_limits(plant_config)),
        **extra,
    }
    text = json.dumps(metrics, indent=1)
    if args.json:
        write_output(Path(args.json), text + "\n", "--json")
    print(text)
    if metrics["diverged"]:
        # The in-process loop stops at the step that left the envelope.
        _diverged(
            f"offline {scenario.name} ({controller}, uncertainty {'on' if unc else 'off'})",
            float(metrics["sim_s"]),
        )
        return 1
    return 0


def _servo_rate_limits(config) -> np.ndarray:
    """(3,) the plant config's elevator, aileron, rudder rate limits, rad/s."""
    servos = (config.elevator, config.aileron, config.rudder)
    return np.array([s.rate_limit_rad_s for s in servos])


def _resolve_scenario(args: argparse.Namespace) -> Scenario:
    scenario = load_scenario(args.scenario)
    if args.uncertainty is not None:
        scenario = scenario.with_uncertainty(args.uncertainty == "on")
    return scenario


def mission_error_rad(series: FlightSeries, run_dir: Path) -> np.ndarray:
    """(n, 3) tracking error against the mission, rad: never against a failsafe's target.

    In the steps flown NORMAL it is the paper's e1 = x1 - y_c (the filtered command of the
    ground station's target); in a step flown in a failsafe (HOLD, WINGS_LEVEL) the flight
    computer tracks something else, and the error is taken against the scenario's target
    of that moment (``configs/scenario.toml`` of the run folder, its "trim" targets the
    trim alpha of ``run.json`` and zero beta and phi).
    """
    e1 = series.e1_rad
    away = np.flatnonzero(series.mode != FlightMode.NORMAL)
    if len(away) == 0:
        return e1
    scenario = load_scenario(str(run_dir / "configs" / "scenario.toml"))
    trim = (float(json.loads((run_dir / "run.json").read_text())["trim_alpha_rad"]), 0.0, 0.0)
    e1 = e1.copy()
    for i in away:
        e1[i] = series.truth[i, 0:3] - scenario.targets_rad(float(series.time_s[i]), trim)
    return e1


def mode_share(mode: np.ndarray) -> dict[str, float]:
    """The share of the steps flown in each flight mode (0..1), by mode name."""
    n = max(len(mode), 1)
    return {m.name: float(np.count_nonzero(mode == m)) / n for m in FlightMode}


def sitl_metrics(run_dir: Path, wall_s: float) -> dict[str, object]:
    """The metrics JSON of a SITL run folder, from its logs (offline's keys, ``mode_share``)."""
    series = load_flight_series(run_dir)
    plant_report = json.loads((run_dir / "plant.json").read_text())
    metrics = tracking_metrics(
        series.time_s,
        mission_error_rad(series, run_dir),
        series.command_rad,
        series.surface_rad,
        series.truth[:, 8],
        bool(plant_report.get("envelope_exceeded", False)),
    )
    metrics["wall_s"] = wall_s
    metrics["mode_share"] = mode_share(series.mode)
    metrics.update(estimation_metrics(series.time_s, series.truth, series.estimate))
    return metrics


#: The three runs the paper shows: (folder, controller, uncertainty).
COMPARE_RUNS = (
    ("tsmc-nominal", "tsmc", False),
    ("tsmc-uncertain", "tsmc", True),
    ("baseline-uncertain", "baseline", True),
)


def _plan_one(
    args: argparse.Namespace, scenario: Scenario, controller: str, out: Path
) -> SitlOptions:
    """One SITL run's options, with every config its processes will read loaded and checked.

    Nothing is written and nothing started: a bad file, key or ``--set`` raises here
    (``ConfigError``, ``TrimError``), with the same overrides the plant and the flight
    computer would be started with.
    """
    plant_config = load_plant_config(args.plant_config, {"loading": scenario.plant_loading})
    load_plant_config(
        args.plant_config,
        {  # as the plant process will load it
            "loading": scenario.plant_loading,
            "uncertainty.coefficient_scaling": scenario.coefficient_scaling,
            "uncertainty.moment_disturbance": scenario.moment_disturbance,
            **(
                {}
                if scenario.thrust_n is None
                else {
                    "engine.thrust_n": scenario.thrust_n,
                    "engine.thrust_from_s": scenario.thrust_from_s,
                }
            ),
        },
    )
    sensors = load_sensor_config(args.sensor_config)
    opt = SitlOptions(
        scenario=scenario,
        controller=controller,
        realtime=args.realtime,
        seed=sensors.seed if args.seed is None else args.seed,
        out_dir=out,
        trim_alpha_rad=math.nan,
        plant_config=Path(plant_config.source),
        sensor_config=Path(sensors.source),
        autopilot_config=Path(args.autopilot_config or default_config_path("autopilot.toml")),
        autopilot_sets=tuple(args.set),
        link_faults=args.link_faults,
        gcs_link_faults=args.gcs_link_faults,
        insecure=getattr(args, "insecure", False),
        sign_plant_link=getattr(args, "sign_plant_link", False),
        rerun=getattr(args, "rerun", None),
        actuator_sweep=getattr(args, "actuator_sweep", None),
        gcs_announce=getattr(args, "gcs_announce", (LOOPBACK, 14550)),
    )
    autopilot = load_autopilot_config(opt.autopilot_config, autopilot_overrides(opt))
    where = f"[envelope] of {opt.autopilot_config}" + (" with --set" if args.set else "")
    check_envelope(scenario, autopilot.envelope_rad, where)
    trimmed = trim(
        TrimRequest(scenario.airspeed_m_s, scenario.altitude_m), build_model(plant_config)
    )
    return dataclasses.replace(opt, trim_alpha_rad=trimmed.condition.alpha_rad)


def write_output(path: Path, text: str, what: str) -> None:
    """Write ``text`` to ``path``; an OSError says which file (``what``: how it is named).

    Raises
    ------
    OSError
        One line: ``<what> <path>: cannot write: <reason>``.
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError as exc:
        raise OSError(f"{what} {path}: cannot write: {exc.strerror or exc}") from exc


def _run_metrics(args: argparse.Namespace, opt: SitlOptions, wall_s: float) -> dict[str, object]:
    scenario = opt.scenario
    return {
        "scenario": scenario.name,
        "controller": opt.controller,
        "uncertainty": scenario.coefficient_scaling or scenario.moment_disturbance,
        "rate_limits": True,
        "feedback": "ekf",
        "mode": "realtime" if args.realtime else "lockstep",
        "seed": opt.seed,
        **sitl_metrics(opt.out_dir, wall_s),
    }


EXIT_REALTIME_NOT_KEPT = 4  #: ``f16-sitl run --realtime``: the machine did not keep the rate
#: Real time is kept when at most this share of the plant's frames went out a period or
#: more after their deadline. One pause (the plant stopped or starved once) is one late
#: frame, however long: the run is that much behind (``behind_s``) and flies on; a machine
#: that cannot keep the rate slips a period again and again.
REALTIME_MAX_LATE = 0.01


def realtime_record(run_dir: Path, metrics: dict[str, object]) -> dict[str, object]:
    """How well a real-time run kept the rate, from ``plant.json`` and its metrics.

    One pause (the plant stopped or starved once) is one late frame and costs the run its
    length of real time; a machine that cannot keep the rate is late on many frames
    (:data:`REALTIME_MAX_LATE`). The record goes into ``run.json`` (``realtime``).

    Returns
    -------
    dict
        ``x_real_time`` (simulated seconds per wall second of the flight), ``frames``,
        ``frames_late`` (sent a period or more after their deadline), ``behind_s`` (wall
        time the flight took beyond its simulated time), ``mode_share`` and ``kept``.
    """
    plant = json.loads((run_dir / "plant.json").read_text())
    timing = plant.get("loop_timing") or {}
    ticks = int(timing.get("ticks", 0))
    late = int(timing.get("overruns", 0))
    x = float(plant.get("x_real_time", math.nan))
    behind_s = float(plant.get("flight_wall_s", math.nan)) - float(plant["end_time_us"]) * 1e-6
    kept = late <= REALTIME_MAX_LATE * max(ticks, 1)
    return {
        "x_real_time": x,
        "frames": int(plant.get("frames", 0)),
        "frames_late": late,
        "behind_s": behind_s,
        "mode_share": metrics.get("mode_share"),
        "kept": bool(kept),
    }


def realtime_line(run_dir: Path, record: dict[str, object]) -> str:
    """The one line that says a real-time run did not keep the rate."""
    share = record["mode_share"] or {}
    modes = " ".join(f"{k} {100 * v:.0f} %" for k, v in share.items())  # type: ignore[union-attr]
    return (
        f"{run_dir}: real time not kept: {record['x_real_time']:.3f}x real time, "
        f"{record['frames_late']} of {record['frames']} frames late, "
        f"{record['behind_s']:.2f} s behind; flown {modes}"
    )


def _record_realtime(opt: SitlOptions, metrics: dict[str, object]) -> bool:
    """Real time: add how the rate was kept to ``run.json``; False (and one line) if not."""
    record = realtime_record(opt.out_dir, metrics)
    path = opt.out_dir / "run.json"
    run = json.loads(path.read_text())
    run["realtime"] = record
    write_output(path, json.dumps(run, indent=1) + "\n", "run record")
    if not record["kept"]:
        print(f"f16-sitl run: {realtime_line(opt.out_dir, record)}", file=sys.stderr)
    return bool(record["kept"])


def _fly_one(args: argparse.Namespace, opt: SitlOptions) -> dict[str, object]:
    """One SITL run into ``opt.out_dir``; its metrics (also written to its metrics.json)."""
    scenario, out = opt.scenario, opt.out_dir
    unc = scenario.coefficient_scaling or scenario.moment_disturbance
    if not args.quiet:
        print(
            f"run folder: {out} ({opt.controller}, uncertainty {'on' if unc else 'off'})",
            file=sys.stderr,
        )
    wall_s = run_sitl(opt, progress=None if args.quiet else sys.stderr)
    metrics = _run_metrics(args, opt, wall_s)
    if opt.realtime:
        metrics["realtime_kept"] = _record_realtime(opt, metrics)
    write_output(out / "metrics.json", json.dumps(metrics, indent=1) + "\n", "metrics")
    return metrics


def summary_table(results: dict[str, dict[str, object]], out: Path) -> str:
    """What ``f16-sitl run`` prints: one row per run (its e1 RMS, the share flown NORMAL)."""
    rows = [f"{'controller':<22} {'e1 RMS alpha/beta/phi (deg)':>28} {'NORMAL':>7}  folder"]
    for name, m in results.items():
        rms = m.get("e1_rms_deg") or {}
        e1 = "/".join(
            "nan" if rms.get(a) is None else f"{rms[a]:.3f}"  # type: ignore[union-attr, index]
            for a in ("alpha", "beta", "phi")
        )
        share = (m.get("mode_share") or {}).get("NORMAL")  # type: ignore[union-attr]
        normal = "-" if share is None else f"{100 * share:.1f}%"
        folder = out if name == out.name else out / name
        flag = "  diverged" if m.get("diverged") else ""
        rows.append(f"{m.get('controller', '-')!s:<22} {e1:>28} {normal:>7}  {folder}{flag}")
    rows.append(f"metrics: {out / 'metrics.json'}")
    return "\n".join(rows)


def _interrupted(
    args: argparse.Namespace, opt: SitlOptions, wall_s: float, ended: str = "interrupted"
) -> str:
    """After Ctrl-C/SIGTERM or a child's failure: metrics.json of what was flown; one line.

    ``ended`` names how the run ended (``"interrupted"``, ``"failed"``); the record says
    so. Where no step can be read back, the record is a note why; where the folder cannot
    be written (a full disk), the line says that instead.
    """
    if not opt.out_dir.is_dir():
        return f"{ended} before the run folder was made; nothing flown"
    duration_s = opt.scenario.duration_s
    try:
        metrics = _run_metrics(args, opt, wall_s)
    except (OSError, ValueError, KeyError) as exc:
        note = f"{ended} before any control step could be read back: no metrics ({exc})"
        record: dict[str, object] = {ended: True, "note": note}
        where = "before any control step was flown"
    else:
        flown_s = float(metrics["sim_s"])  # type: ignore[arg-type]
        note = f"{ended} at t = {flown_s:.1f} s of {duration_s:g} s: metrics of what was flown"
        record = {ended: True, "note": note, **metrics}
        where = f"at t = {flown_s:.1f} s of {duration_s:g} s simulated"
    try:
        write_output(opt.out_dir / "metrics.json", json.dumps(record, indent=1) + "\n", "metrics")
    except OSError as exc:
        return f"{ended} {where}; children stopped; {exc}"
    return (
        f"{ended} {where}; children stopped, their reports and "
        f"{opt.out_dir / 'metrics.json'} written"
    )


def _make_run_folder(out: Path) -> None:
    """Create ``--out`` before anything is started; refuse it in one line if it cannot be."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot make the run folder: {exc.strerror or exc}") from exc


def envelope_exit_s(series: FlightSeries) -> float | None:
    """Time of the first frame whose true alpha or beta is outside the plant's tables, s.

    The SITL plant latches ``envelope_exceeded`` but flies on to the scenario's end, so a
    diverged run's ``sim_s`` is its duration; this is when it left. None if no frame shows
    it (the exit fell between frames, or the run diverged by going non-finite).
    """
    alpha, beta = series.truth[:, 0], series.truth[:, 1]
    with np.errstate(invalid="ignore"):
        outside = ~(
            (alpha >= ALPHA_MIN_RAD) & (alpha <= ALPHA_MAX_RAD) & (np.abs(beta) <= BETA_MAX_RAD)
        )
    hits = np.flatnonzero(outside)
    return float(series.time_s[hits[0]]) if len(hits) else None


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = _resolve_scenario(args)
    controller = controller_name(args.controller)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    if args.compare:
        out = Path(args.out) if args.out else Path("runs") / f"{scenario.name}-compare-{stamp}"
        plan = [(out / name, ctl, scenario.with_uncertainty(u)) for name, ctl, u in COMPARE_RUNS]
    else:
        unc = "on" if scenario.coefficient_scaling or scenario.moment_disturbance else "off"
        name = f"{scenario.name}-{controller}-unc-{unc}-{stamp}"
        out = Path(args.out) if args.out else Path("runs") / name
        plan = [(out, controller, scenario)]
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(
            f"--out {out}: exists and is not empty (a run folder is never overwritten)"
        )
    # Every config of every run is checked before a folder is made or a process started.
    options = [_plan_one(args, sc, ctl, run_dir) for run_dir, ctl, sc in plan]
    _make_run_folder(out)
    results = {}
    opt, started = options[0], time.monotonic()
    try:
        for opt in options:
            started = time.monotonic()
            results[opt.out_dir.name] = _fly_one(args, opt)
    except (ChildError, LinkTimeout) as exc:
        print(f"f16-sitl run: {exc}", file=sys.stderr)
        line = _interrupted(args, opt, time.monotonic() - started, "failed")
        print(f"f16-sitl run: {line}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        hold_stop_signals()  # a second Ctrl-C must not cut the reports short
        line = _interrupted(args, opt, time.monotonic() - started)
        print(f"{'' if args.quiet else chr(10)}f16-sitl run: {line}", file=sys.stderr)
        return 130
    summary: dict[str, object] = results[out.name] if not args.compare else results
    if args.compare:
        from gcs_tools.report import write_report

        report = write_report([d for d, _, _ in plan], out)
        write_output(out / "metrics.json", json.dumps(results, indent=1) + "\n", "metrics")
        if not args.quiet:
            print(report.summary(), file=sys.stderr)
    if args.json:
        write_output(Path(args.json), json.dumps(summary, indent=1) + "\n", "--json")
    print(summary_table(results, out))
    diverged = [opt.out_dir for opt in options if results[opt.out_dir.name]["diverged"]]
    for run_dir in diverged:
        left_s = envelope_exit_s(load_flight_series(run_dir))
        _diverged(str(run_dir), float(results[run_dir.name]["sim_s"]) if left_s is None else left_s)
    if diverged:
        return 1
    late = [r for r in results.values() if r.get("realtime_kept") is False]
    return EXIT_REALTIME_NOT_KEPT if late else 0


def _campaign_sample(args: argparse.Namespace) -> dict[str, object]:
    """The sample of ``--from-campaign DIR --row N`` (both or neither must be given)."""
    from gcs_tools.campaign.cli import load_row

    if args.row is None:
        raise ValueError("--from-campaign needs --row N")
    return json.loads(str(load_row(args.from_campaign, args.row)["sample_json"]))


def _cmd_offline_entry(args: argparse.Namespace) -> int:
    if args.from_campaign is None:
        if args.row is not None:
            raise ValueError("--row needs --from-campaign DIR")
        return _cmd_offline(args)
    from gcs_tools.campaign.flight import fly_sample

    metrics = fly_sample(_campaign_sample(args))
    text = json.dumps(metrics, indent=1)
    if args.json:
        write_output(Path(args.json), text + "\n", "--json")
    print(text)
    if metrics["diverged"]:
        _diverged(f"campaign {args.from_campaign} row {args.row}", float(metrics["sim_s"]))
        return 1
    return 0


def _cmd_run_entry(args: argparse.Namespace) -> int:
    if args.from_campaign is None:
        if args.row is not None:
            raise ValueError("--row needs --from-campaign DIR")
        return _cmd_run(args)
    import tempfile

    from gcs_tools.campaign.flight import sitl_inputs

    sample = _campaign_sample(args)
    if sample.get("rate_limits") is False:
        raise ValueError("this row flew without rate limits, which the SITL pair cannot")
    out = Path(args.out) if args.out else Path(args.from_campaign) / "reflights" / f"row-{args.row}"
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(
            f"--out {out}: exists and is not empty (a run folder is never overwritten)"
        )
    with tempfile.TemporaryDirectory(prefix="f16-campaign-row-") as tmp:
        inputs = sitl_inputs(sample, Path(tmp))
        row_args = argparse.Namespace(**vars(args))
        row_args.plant_config = str(inputs["plant_config"])
        row_args.autopilot_config = sample.get("autopilot_config") or args.autopilot_config
        row_args.sensor_config = sample.get("sensor_config") or args.sensor_config
        row_args.set = [*inputs["autopilot_sets"], *args.set]
        row_args.seed = inputs["seed"] if args.seed is None else args.seed
        opt = _plan_one(row_args, inputs["scenario"], inputs["controller"], out)
        _make_run_folder(out)
        started = time.monotonic()
        try:
            metrics = _fly_one(row_args, opt)
        except (ChildError, LinkTimeout) as exc:
            print(f"f16-sitl run: {exc}", file=sys.stderr)
            return 3
        except KeyboardInterrupt:
            hold_stop_signals()
            line = _interrupted(row_args, opt, time.monotonic() - started)
            print(f"{'' if args.quiet else chr(10)}f16-sitl run: {line}", file=sys.stderr)
            return 130
    text = json.dumps(metrics, indent=1)
    if args.json:
        write_output(Path(args.json), text + "\n", "--json")
    print(text)
    if metrics["diverged"]:
        left_s = envelope_exit_s(load_flight_series(out))
        _diverged(str(out), float(metrics["sim_s"]) if left_s is None else left_s)
        return 1
    return 0


def _cmd_campaign(args: argparse.Namespace) -> int:
    from gcs_tools.campaign.cli import run_campaign

    summary = run_campaign(
        args.spec,
        out=args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        batch=args.batch,
        quiet=args.quiet,
    )
    print(json.dumps(summary, indent=1))
    return 0


def _from_campaign_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--from-campaign", metavar="DIR", help="fly a row of this campaign folder (with --row)"
    )
    parser.add_argument("--row", type=int, metavar="N", help="the row id to fly again")


def _link_faults_argument(text: str) -> LinkFaults:
    try:
        return parse_link_faults(text)
    except LinkFaultsError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def rerun_argument(text: str) -> str:
    """The viewer URL of a ``--rerun`` address (argparse type; ``spawn`` kept as it is)."""
    from gcs_tools.report.live_view import viewer_url

    try:
        return viewer_url(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


RERUN_HELP = (
    "stream the telemetry the ground station receives live to a Rerun viewer: without ADDR "
    "spawn one on 127.0.0.1:9876 (or use the one there); ADDR rerun+http://HOST:PORT/proxy, "
    "HOST:PORT or PORT connects to a running one. No viewer: one line, and the run goes on"
)


def build_parser() -> argparse.ArgumentParser:
    """The ``f16-sitl`` argument parser."""
    parser = argparse.ArgumentParser(prog="f16-sitl", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    off = sub.add_parser("offline", help="fly a scenario in one process (no MAVLink)")
    off.add_argument(
        "--scenario",
        default="paper",
        help="scenario name in configs/scenarios/ or a .toml path (paper)",
    )
    off.add_argument(
        "--controller",
        choices=CONTROLLER_CHOICES,
        default="tsmc",
        help=CONTROLLER_HELP,
    )
    off.add_argument(
        "--uncertainty",
        choices=("on", "off"),
        help="the paper's uncertainties (default: as the scenario says)",
    )
    off.add_argument(
        "--no-rate-limits", action="store_true", help="actuators without rate limits (ablation)"
    )
    off.add_argument("--json", help="also write the metrics JSON here")
    off.add_argument("--plant-config", help="plant config (configs/plant.toml)")
    off.add_argument("--autopilot-config", help="autopilot config (configs/autopilot.toml)")
    off.add_argument(
        "--estimator",
        choices=("truth", "ekf"),
        default="truth",
        help="feedback: the true state, or sensors and the EKF (truth)",
    )
    off.add_argument("--seed", type=seed_argument, help="sensor noise seed (default: the config's)")
    off.add_argument(
        "--wire",
        choices=WIRES,
        default=WIRES[0],
        help="with --estimator ekf: the link's values applied in process, or real MAVLink "
        "bytes through the codecs; both fly the same numbers (equivalent)",
    )
    off.add_argument("--sensor-config", help="sensor config (configs/sensors.toml)")
    off.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override an autopilot config key",
    )
    off.add_argument(
        "--checkpoint-every",
        type=float,
        metavar="S",
        help="save the flight's whole state every S simulated seconds (checkpoint-<t>s.npz)",
    )
    off.add_argument(
        "--checkpoint-dir", help="where checkpoints go (runs/checkpoints-<scenario>-<time>)"
    )
    off.add_argument(
        "--from",
        dest="from_checkpoint",
        metavar="CHECKPOINT",
        help="fly on from a checkpoint (same scenario and configs: bit for bit; with --set: "
        "a fork with the new gains from that moment)",
    )
    off.add_argument("--quiet", action="store_true", help="no progress line")
    _from_campaign_arguments(off)
    off.set_defaults(func=_cmd_offline_entry)
    run = sub.add_parser(
        "run",
        help="fly a scenario with the plant and the flight computer "
        "as two processes over UDP MAVLink",
    )
    run.add_argument(
        "--scenario",
        default="paper",
        help="scenario name in configs/scenarios/ or a .toml path (paper)",
    )
    run.add_argument(
        "--controller", choices=CONTROLLER_CHOICES, default="tsmc", help=CONTROLLER_HELP
    )
    run.add_argument(
        "--uncertainty",
        choices=("on", "off"),
        help="the paper's uncertainties (default: as the scenario says)",
    )
    run.add_argument("--realtime", action="store_true", help="real time instead of lockstep")
    run.add_argument("--seed", type=seed_argument, help="sensor noise seed (default: the config's)")
    run.add_argument(
        "--compare",
        action="store_true",
        help="fly the paper's three runs (TSMC without uncertainties, TSMC and "
        "the baseline with) into one folder, with figures and a table",
    )
    run.add_argument("--out", help="run folder (default: runs/<scenario>-<controller>-...)")
    run.add_argument("--json", help="also write the metrics JSON here")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override an autopilot config key",
    )
    run.add_argument("--plant-config", help="plant config (configs/plant.toml)")
    run.add_argument("--sensor-config", help="sensor config (configs/sensors.toml)")
    run.add_argument("--autopilot-config", help="autopilot config (configs/autopilot.toml)")
    run.add_argument(
        "--link-faults",
        type=_link_faults_argument,
        metavar="SPEC",
        help="inject faults on the plant link: drop=P,dup=P,delay_ms=LO-HI,reorder=P,"
        "blackout=DURATION_S@START_S,seed=N (recorded in run.json)",
    )
    run.add_argument(
        "--gcs-link-faults",
        type=_link_faults_argument,
        metavar="SPEC",
        help="the same on the ground-station link",
    )
    run.add_argument(
        "--insecure",
        action="store_true",
        help="leave the ground-station link unsigned (default: signed with a key made "
        "for the run, gcs.key in the run folder)",
    )
    run.add_argument(
        "--sign-plant-link",
        action="store_true",
        help="sign the plant link too (plant.key in the run folder)",
    )
    run.add_argument(
        "--rerun", nargs="?", const=SPAWN, type=rerun_argument, metavar="ADDR", help=RERUN_HELP
    )
    run.add_argument(
        "--actuator-sweep",
        type=_sweep_argument,
        metavar="SPEC",
        help="the plant adds a multisine to one surface's command before its servo: "
        "SURFACE[,amplitude_deg=A][,start_s=S] (a frequency-response test; f16-sitl linear "
        "--sweep flies one per surface and reads the margins)",
    )
    run.add_argument(
        "--gcs-announce",
        type=announce_argument,
        default=(LOOPBACK, 14550),
        metavar="HOST:PORT|none",
        help="the flight computer also sends its telemetry to this ground-station port, "
        "heard from or not (127.0.0.1:14550: QGroundControl connects by itself; none: off)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress line")
    _from_campaign_arguments(run)
    run.set_defaults(func=_cmd_run_entry)
    camp = sub.add_parser(
        "campaign",
        help="fly a campaign (Monte Carlo, grid, worst-case search, tuning) on a Dask cluster",
    )
    camp.add_argument("spec", help="campaign spec (configs/campaigns/*.toml)")
    camp.add_argument("--out", help="campaign folder (default: runs/campaign-<name>-<time>)")
    camp.add_argument(
        "--workers", type=int, help="workers of the embedded cluster (default: one per core)"
    )
    camp.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="submit to an existing Dask scheduler"
    )
    camp.add_argument(
        "--resume", action="store_true", help="complete the campaign in --out (finished rows kept)"
    )
    camp.add_argument("--batch", type=int, help="runs per task (default: automatic)")
    camp.add_argument("--quiet", action="store_true", help="no progress line")
    camp.set_defaults(func=_cmd_campaign)
    lin = sub.add_parser(
        "linear", help="the airframe linearised about a trim: its modes, graded (MIL-F-8785C)"
    )
    lin.add_argument(
        "--condition",
        default="200,4000",
        metavar="AIRSPEED_M_S,ALTITUDE_M",
        help="the trim's airspeed and altitude (200,4000: the paper's)",
    )
    lin.add_argument("--loading", default="paper", help="loading in configs/plant.toml (paper)")
    lin.add_argument("--plant-config", help="plant config (default: the shipped one)")
    lin.add_argument("--json", help="also write the modes and the matrices here")
    lin.add_argument(
        "--sweep",
        action="store_true",
        help="also fly the SITL pair at the trim with a multisine at each actuator in turn: "
        "the loop-at-a-time margins, and the plant's response against the linear model",
    )
    lin.add_argument(
        "--controller",
        choices=[*CONTROLLERS, "backstepping"],
        default="tsmc",
        help="the flight computer's controller in the sweeps (tsmc)",
    )
    lin.add_argument("--amplitude-deg", type=float, default=1.0, help="each sweep's RMS, deg (1)")
    lin.add_argument(
        "--windows", type=int, default=4, help="multisine windows analysed per sweep (4)"
    )
    lin.add_argument("--out", help="sweep folder (default: runs/linear-<controller>-<time>)")
    lin.add_argument("--autopilot-config", help="autopilot config (configs/autopilot.toml)")
    lin.add_argument("--sensor-config", help="sensor config (configs/sensors.toml)")
    lin.add_argument("--seed", type=int, help="sensor noise seed (default: the config's)")
    lin.add_argument("--quiet", action="store_true", help="no progress line")
    lin.set_defaults(func=_cmd_linear)
    return parser


def _condition(text: str) -> tuple[float, float]:
    """``AIRSPEED_M_S,ALTITUDE_M`` -> (m/s, m); a ValueError naming the option."""
    try:
        speed, altitude = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--condition {text!r}: expected AIRSPEED_M_S,ALTITUDE_M") from None
    return speed, altitude


def _cmd_linear(args: argparse.Namespace) -> int:
    from gcs_tools.linear.modes import airframe_modes, modes_table
    from gcs_tools.linear.plant import Trim, linearise

    speed, altitude = _condition(args.condition)
    config = dataclasses.replace(load_plant_config(args.plant_config), loading_name=args.loading)
    model = build_model(config)
    trimmed = trim(TrimRequest(speed, altitude), model)
    sys_ = linearise(model, Trim(trimmed.state().x.copy(), trimmed.command.validated_array()))
    modes = airframe_modes(sys_)
    print(f"bare airframe at {speed:g} m/s, {altitude:g} m ({args.loading} loading):")
    print(modes_table(modes))
    if args.json:
        record = {
            "condition": {"airspeed_m_s": speed, "altitude_m": altitude, "loading": args.loading},
            "modes": [
                {
                    "name": m.name,
                    "pole": [m.pole.real, m.pole.imag],
                    "wn_rad_s": m.wn_rad_s,
                    "zeta": m.zeta,
                    "level": m.level,
                }
                for m in modes
            ],
            "states": list(sys_.state_labels),
            "inputs": list(sys_.input_labels),
            "outputs": list(sys_.output_labels),
            "A": sys_.A.tolist(),
            "B": sys_.B.tolist(),
        }
        if args.sweep:
            record["sweep"] = _sweep_record(
                args, sys_, config.actuator_bandwidth_rad_s, (speed, altitude)
            )
        write_output(Path(args.json), json.dumps(record, indent=1) + "\n", "--json")
    elif args.sweep:
        _sweep_record(args, sys_, config.actuator_bandwidth_rad_s, (speed, altitude))
    return 0


def _sweep_argument(text: str) -> ActuatorSweep:
    try:
        return parse_sweep(text)
    except SweepSpecError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


HOLD_SCENARIO = """\
# The trim held while the plant sweeps one actuator (f16-sitl linear --sweep).
name = "linear-hold"
duration_s = {duration_s!r}

[trim]
airspeed_m_s = {airspeed_m_s!r}
altitude_m = {altitude_m!r}
plant_loading = "{loading}"
autopilot_loading = "{loading}"

[uncertainty]
coefficient_scaling = false
moment_disturbance = false

[[segment]]
start_s = 0.0
alpha_deg = "trim"
beta_deg = 0.0
phi_deg = 0.0
"""


def _sweep_record(
    args: argparse.Namespace,
    airframe: object,
    servo_bandwidth_rad_s: float,
    condition: tuple[float, float],
) -> dict[str, object]:
    """Fly one sweep per surface on the SITL pair; print and return margins and the check."""
    from gcs_tools.linear.plant import actuator_block
    from gcs_tools.linear.sweep import (
        OUTPUTS,
        PRIMARY,
        compare,
        identified_plant,
        margins,
        model_response,
        read_sweep,
        write_figures,
    )
    from sitl_plant.sweep import SURFACES, WINDOW_S

    controller = controller_name(args.controller)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    out = Path(args.out) if args.out else Path("runs") / f"linear-{controller}-{stamp}"
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"--out {out}: exists and is not empty; choose a new folder")
    if args.windows < 1 or not 0.0 < args.amplitude_deg <= 5.0:
        raise ValueError("--windows must be >= 1 and --amplitude-deg in (0, 5]")
    start_s = 2.0
    duration_s = start_s + WINDOW_S * (1 + args.windows)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "hold.toml"
    speed, altitude = condition
    path.write_text(
        HOLD_SCENARIO.format(
            duration_s=round(duration_s + 0.004, 3), airspeed_m_s=speed, altitude_m=altitude,
            loading=args.loading,
        )
    )  # fmt: skip
    scenario = load_scenario(str(path))
    plan_args = argparse.Namespace(
        plant_config=args.plant_config, sensor_config=args.sensor_config,
        autopilot_config=args.autopilot_config, set=[], seed=args.seed, realtime=False,
        link_faults=None, gcs_link_faults=None, insecure=False, sign_plant_link=False,
        rerun=None, actuator_sweep=None,
    )  # fmt: skip
    runs = {}
    for surface in SURFACES:
        sweep = ActuatorSweep(surface, args.amplitude_deg, start_s)
        opt = dataclasses.replace(
            _plan_one(plan_args, scenario, controller, out / surface), actuator_sweep=sweep
        )
        if not args.quiet:
            print(f"sweep {surface}: {opt.out_dir}", file=sys.stderr)
        run_sitl(opt, progress=None if args.quiet else sys.stderr)
        runs[surface] = read_sweep(opt.out_dir, sweep)
    first = runs[SURFACES[0]]
    measured = identified_plant(runs)
    servo = actuator_block(servo_bandwidth_rad_s)
    predicted = model_response(airframe, servo, first.frame_s, first.omega_rad_s)
    gain_db, phase_deg = compare(measured, predicted)
    figures = write_figures(runs, measured, predicted, out)
    print(f"\nloop at a time, the others closed ({controller}, {args.amplitude_deg:g} deg RMS):")
    print(
        f"{'actuator':<10} {'GM (dB)':>8} {'GM- (dB)':>9} {'PM (deg)':>9} {'DM (ms)':>8} "
        f"{'wgc (rad/s)':>12} {'wpc (rad/s)':>12}"
    )
    record: dict[str, object] = {"controller": controller, "amplitude_deg": args.amplitude_deg,
                                 "folder": str(out), "margins": {},
                                 "figures": {k: str(v) for k, v in figures.items()}}  # fmt: skip
    for surface, data in runs.items():
        m = margins(data)
        record["margins"][surface] = {  # type: ignore[index]
            k: v if math.isfinite(v) else None  # (none in the band: JSON null)
            for k, v in dataclasses.asdict(m).items()
        }
        print(
            f"{surface:<10} {m.gain_margin_db:8.2f} {m.gain_reduction_margin_db:9.2f} "
            f"{m.phase_margin_deg:9.2f} {m.delay_margin_ms:8.1f} "
            f"{m.gain_crossover_rad_s:12.3f} {m.phase_crossover_rad_s:12.3f}"
        )
    record["bands"] = {}
    for lo, hi in ((0.5, 20.0), (4.0, 20.0)):
        band = (first.omega_rad_s >= lo) & (first.omega_rad_s <= hi)
        key = f"{lo:g}-{hi:g}"
        record["bands"][key] = {}  # type: ignore[index]
        print(f"\nplant response against the linear model, {key} rad/s (largest misfit):")
        for j, surface in enumerate(SURFACES):
            for name in PRIMARY[surface]:
                i = OUTPUTS.index(name)
                worst_db = float(np.abs(gain_db[band, i, j]).max())
                worst_deg = float(np.abs(phase_deg[band, i, j]).max())
                record["bands"][key][f"{surface}->{name}"] = {  # type: ignore[index]
                    "gain_db": worst_db, "phase_deg": worst_deg,
                }  # fmt: skip
                print(f"  {surface:>8} -> {name:<5} {worst_db:6.2f} dB {worst_deg:6.2f} deg")
    return record


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``f16-sitl``."""
    args = build_parser().parse_args(argv)
    # SIGTERM ends a run like Ctrl-C: children stopped, their reports and logs kept.
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.func(args))
    except (ConfigError, TrimError, ValueError) as exc:
        print(f"f16-sitl: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file it cannot write (a full disk): the message names it
        print(f"f16-sitl: {exc}", file=sys.stderr)
        return 2
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _terminate(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


if __name__ == "__main__":
    sys.exit(main())
