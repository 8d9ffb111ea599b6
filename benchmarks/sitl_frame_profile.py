"""Where a lockstep frame's time goes, per process, in the SITL pair.

The plant server and the flight computer of ``f16-sitl run`` are built as their command
lines build them (the shipped configs, the paper trim at 200 m/s and 4000 m, seed 1, the
logs on) and driven in one thread over their real UDP endpoints on loopback, in lockstep:
the plant encodes and sends a frame, the flight computer reads it, flies it, answers and
logs, the plant reads the answer and advances. Each stage is timed with ``perf_counter``
around the call that does it (instance methods and module functions wrapped for the run),
and reported as the median and mean over ``--frames`` frames, in µs per frame.

The critical path of a lockstep frame is the sum of both processes' stages (each waits for
the other; the flight computer's logging after its answer can overlap the plant's next
step when a core is free); its inverse is the pair's ceiling on this machine without the scheduler's
wake-ups, beside the figure of ``benchmarks/sitl_lockstep.py``. With ``--codec both`` the
same frames are flown twice, through pymavlink's packing and parsing and through the
compiled hot path (:mod:`simlink.hot_codec`), so the before and after are of one run.

These are the stages of the Python paths: both processes' compiled frame lanes (on by
default in ``f16-sitl run``) are off here, because a lane does every stage in one compiled
call; ``benchmarks/sitl_lockstep.py`` measures the pair with and without them. ::

    python benchmarks/sitl_frame_profile.py [--frames 2000] [--codec both] [--signed]
"""

from __future__ import annotations

import argparse
import select
import statistics
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

import numpy as np  # noqa: E402

from autopilot.config import flight_law, load_autopilot_config  # noqa: E402
from autopilot.control import layout as ct  # noqa: E402
from autopilot.flight.step import initial_flight_state  # noqa: E402
from autopilot.mavlink import codec as ap_codec  # noqa: E402
from autopilot.runtime import flight_computer as fc_module  # noqa: E402
from autopilot.runtime import gcs_protocol  # noqa: E402
from autopilot.runtime.flight_computer import (  # noqa: E402
    FlightComputer,
    LinkSettings,
    warm_up_kernels,
)
from simlink.endpoint import LOOPBACK  # noqa: E402
from simlink.signing import generate_key  # noqa: E402
from sitl_plant.config import build_model, load_plant_config  # noqa: E402
from sitl_plant.mavlink.codec import frame as plant_frame  # noqa: E402
from sitl_plant.runtime.server import ServerSettings, build_server  # noqa: E402
from sitl_plant.sensor_config import load_sensor_config  # noqa: E402
from sitl_plant.trim.solver import TrimRequest, trim  # noqa: E402

FRAME_US = 4000.0
GOAL_X = 20.0


class Stages:
    """Per-frame time of named stages (several calls in one frame add up)."""

    def __init__(self) -> None:
        self.frame: dict[str, float] = defaultdict(float)
        self.frames: dict[str, list[float]] = defaultdict(list)

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` timed under ``name``."""

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.frame[name] += time.perf_counter() - t0

        return timed

    def end_frame(self, names: list[str]) -> None:
        """Close one frame: every stage's time (0 if it did not run) is one sample."""
        for name in names:
            self.frames[name].append(self.frame.get(name, 0.0) * 1e6)
        self.frame.clear()


PLANT_STAGES = [
    ("plant.encode", "build the frame's messages (codec.encode_frame_messages)"),
    ("plant.truth", "  of which the truth (HIL_STATE_QUATERNION)"),
    ("plant.send", "pack + sendto (send_many)"),
    ("plant.sendto", "  of which sendto"),
    ("plant.receive", "recvfrom + parse the answer (receive)"),
    ("plant.parse", "  of which parse (+ signature check)"),
    ("plant.command", "decode + check the command (_take_command)"),
    ("plant.advance", "physics + sensors (advance_frame)"),
    ("plant.heartbeat", "heartbeat (1 Hz)"),
]
FC_STAGES = [
    ("fc.receive", "recvfrom + parse the frame (receive)"),
    ("fc.parse", "  of which parse (+ signature check)"),
    ("fc.assemble", "field bounds + decode (FrameAssembler)"),
    ("fc.fly", "EKF + TSMC (fly_frame)"),
    ("fc.encode", "build HIL_ACTUATOR_CONTROLS"),
    ("fc.send", "pack + sendto the answer"),
    ("fc.sendto", "  of which sendto"),
    ("fc.plant_log", "plant_link.tlog writes"),
    ("fc.flight_record", "flight.tlog record encode"),
    ("fc.flight_log", "flight.tlog writes"),
    ("fc.housekeeping", "housekeeping (telemetry, failsafes)"),
    ("fc.gcs", "ground-station link (read, telemetry sends)"),
]
#: the flight computer's stages up to its answer leaving (the rest waits behind it)
ANSWER_PATH = ("fc.receive", "fc.assemble", "fc.fly", "fc.encode", "fc.send")
#: stages whose time is inside another one's (not added to the totals)
NESTED = {"plant.truth", "plant.sendto", "plant.parse", "fc.parse", "fc.sendto"}


def build_pair(log_dir: Path, signed: bool) -> tuple[Any, FlightComputer]:
    """The plant server and flight computer of a paper run (one process, loopback)."""
    plant_config = load_plant_config(REPO_ROOT / "configs" / "plant.toml", {"loading": "paper"})
    sensors = load_sensor_config(REPO_ROOT / "configs" / "sensors.toml")
    model = build_model(plant_config)
    trimmed = trim(TrimRequest(200.0, 4000.0), model)
    key = generate_key() if signed else None
    server = build_server(
        model,
        trimmed,
        sensors.params,
        1,
        ServerSettings(bind=(LOOPBACK, 0), signing_key=key, frame_lane=False),
        sensors.frame_period_us,
    )
    config = load_autopilot_config(
        REPO_ROOT / "configs" / "autopilot.toml", {"onboard_model.loading": "paper"}
    )
    law = flight_law(config, None)
    warm_up_kernels(law, initial_flight_state(config.estimator))
    fc = FlightComputer(
        law,
        initial_flight_state(config.estimator),
        LinkSettings(
            plant_address=server.address,
            gcs_bind=(LOOPBACK, 0),
            log_dir=log_dir,
            plant_signing_key=key,
            frame_lane=False,
            telemetry_hz=config.telemetry_rate_hz,
            failsafe=config.failsafe,
            envelope_rad=config.envelope_rad,
        ),
        np.array(config.tsmc.packed[ct.GN_LIMIT]),
    )
    return server, fc


def instrument(server: Any, fc: FlightComputer, st: Stages) -> Callable[[], None]:
    """Wrap the stages; returns the undo for the module-level wraps."""
    link = server.link
    link._sendto = st.wrap("plant.sendto", link._sendto)
    link._parse = st.wrap("plant.parse", link._parse)
    server._take_command = st.wrap("plant.command", server._take_command)
    server._advance = st.wrap("plant.advance", server._advance)
    server._heartbeat = st.wrap("plant.heartbeat", server._heartbeat)
    p = fc.plant
    p._sendto = st.wrap("fc.sendto", p._sendto)
    p._parse = st.wrap("fc.parse", p._parse)
    p.receive = st.wrap("fc.receive", p.receive)
    p.receive_stamped = st.wrap("fc.receive", p.receive_stamped)  # what the loop reads with
    p.send = st.wrap("fc.send", p.send)
    fc.assembler.complete = st.wrap("fc.assemble", fc.assembler.complete)
    fc.assembler.add = st.wrap("fc.assemble", fc.assembler.add)
    fc.gcs.receive_from = st.wrap("fc.gcs", fc.gcs.receive_from)
    fc.send_gcs = st.wrap("fc.gcs", fc.send_gcs)
    fc._housekeeping = st.wrap("fc.housekeeping", fc._housekeeping)
    for log in (fc.plant_log,):
        assert log is not None
        log.write = st.wrap("fc.plant_log", log.write)
        log.write_records = st.wrap("fc.plant_log", log.write_records)
    assert fc.flight_log is not None
    fc.flight_log.write = st.wrap("fc.flight_log", fc.flight_log.write)
    saved = (fc_module.fly_frame, ap_codec.encode_surface_command, gcs_protocol.flight_record)
    saved_truth = plant_frame.encode_truth
    plant_frame.encode_truth = st.wrap("plant.truth", plant_frame.encode_truth)
    fc_module.fly_frame = st.wrap("fc.fly", fc_module.fly_frame)
    ap_codec.encode_surface_command = st.wrap("fc.encode", ap_codec.encode_surface_command)
    gcs_protocol.flight_record = st.wrap("fc.flight_record", gcs_protocol.flight_record)

    def undo() -> None:
        plant_frame.encode_truth = saved_truth
        fc_module.fly_frame, ap_codec.encode_surface_command, gcs_protocol.flight_record = saved

    return undo


def _wait(link: Any) -> None:
    if not select.select([link], [], [], 2.0)[0]:
        raise RuntimeError("no datagram within 2 s")


def fly(frames: int, hot: bool, signed: bool) -> Stages:
    """``frames`` lockstep frames through both processes' shells; the stage times."""
    st = Stages()
    with tempfile.TemporaryDirectory() as tmp:
        server, fc = build_pair(Path(tmp), signed)
        for endpoint in (server.link, fc.plant, fc.gcs):
            endpoint.use_hot_codec(hot)
        fc.plant.send(ap_codec.encode_heartbeat())
        server.wait_for_autopilot()
        undo = instrument(server, fc, st)
        names = [n for n, _ in PLANT_STAGES + FC_STAGES]
        try:
            for _ in range(frames):
                t0 = time.perf_counter()
                group = server._group()
                st.frame["plant.encode"] += time.perf_counter() - t0
                t0 = time.perf_counter()
                server.link.send_many(group)
                st.frame["plant.send"] += time.perf_counter() - t0
                time_us = server.frame.aircraft.time_us
                _wait(fc.plant)
                fc._drain()
                fc._housekeeping()
                answered = False
                while not answered:
                    _wait(server.link)
                    t0 = time.perf_counter()
                    msgs = server.link.receive()
                    st.frame["plant.receive"] += time.perf_counter() - t0
                    for msg in msgs:
                        if (
                            msg.get_type() == "HIL_ACTUATOR_CONTROLS"
                            and int(msg.time_usec) == time_us
                        ):
                            answered = server._take_command(msg)[1]
                server._advance()
                server._heartbeat()
                st.end_frame(names)
        finally:
            undo()
            fc.close()
            server.close()
    return st


def _table(st: Stages, stages: list[tuple[str, str]], title: str) -> float:
    print(f"\n{title}")
    print(f"  {'stage':<56} {'p50 us':>8} {'mean us':>8}")
    total = total_mean = 0.0
    for name, label in stages:
        xs = st.frames[name]
        p50, mean = statistics.median(xs), statistics.fmean(xs)
        if name not in NESTED:
            total, total_mean = total + p50, total_mean + mean
        print(f"  {label:<56} {p50:8.1f} {mean:8.1f}")
    print(f"  {'total':<56} {total:8.1f} {total_mean:8.1f}")
    return total


def report(st: Stages, label: str) -> float:
    """Print both processes' tables; the critical path (us per frame)."""
    print(f"\n=== {label} ===")
    plant = _table(st, PLANT_STAGES, "plant process, per frame")
    fc = _table(st, FC_STAGES, "flight-computer process, per frame")
    path = plant + fc
    print(
        f"\nplant + flight computer (sum of medians, no wake-ups): {path:.0f} us a frame -> "
        f"ceiling {FRAME_US / path:.1f}x real time (goal >= {GOAL_X:.0f}x)"
    )
    before_answer = sum(statistics.median(st.frames[n]) for n in ANSWER_PATH)
    critical = plant + before_answer
    print(
        f"critical path (the plant's frame + the flight computer's until its answer is sent; "
        f"its logs and housekeeping can overlap the plant's next frame on a second core): "
        f"{critical:.0f} us a frame -> ceiling {FRAME_US / critical:.1f}x; the truth "
        f"(HIL_STATE_QUATERNION) built at the plant: "
        f"{statistics.median(st.frames['plant.truth']):.0f} us of it"
    )
    return path


def main() -> None:
    """Profile the frames and print the breakdowns."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=2000)
    parser.add_argument("--codec", choices=("pymavlink", "hot", "both"), default="both")
    parser.add_argument("--signed", action="store_true", help="sign the plant link")
    args = parser.parse_args()
    paths = {}
    for hot in (False, True):
        if args.codec == ("hot" if not hot else "pymavlink"):
            continue
        label = "compiled hot-path codec" if hot else "pymavlink codec"
        label += ", signed" if args.signed else ", unsigned"
        paths[hot] = report(fly(args.frames, hot, args.signed), label)
    if len(paths) == 2:
        print(
            f"\nhot path saves {paths[False] - paths[True]:.0f} us a frame "
            f"({paths[False]:.0f} -> {paths[True]:.0f} us)"
        )


if __name__ == "__main__":
    main()
