"""Replay a run folder through the flight computer's cores: no sockets, no plant.

The recorded plant-link traffic gives the sensor frames in the order the flight computer
received them; the recorded ground-station traffic gives the targets, arming and gain
changes, each applied before the first frame at or after its stamp (the flight computer
stamps them so). The decisions are the flight computer's own: which frame to fly
(:func:`autopilot.mavlink.codec.frame_messages.frame_action`), what a ground-station request changes
(:func:`autopilot.flight.gcs_commands.handle_gcs_request`), the target a failsafe imposes
(:func:`autopilot.flight.failsafe.failsafe_target`). Every frame goes through the same
compiled frame path as in flight (:class:`autopilot.flight.onboard.Onboard`: the frame's
messages, ``frame_step.step_frame``, the answer), and the commands
it computes are compared with the recorded ``HIL_ACTUATOR_CONTROLS`` bit for bit (float32
on the wire).

The failsafes decide on wall-clock measurements a replay cannot repeat (the frames' age and
the link latency in real time, the silence of either link), so the replay does not decide
them again: it reads the mode each frame was flown in from the flight computer's record
(``F16_CONTROLLER_STATUS.mode`` in ``flight.tlog``, written with each step) and flies that
frame with the override the mode imposes, wings level at the angle of attack the replay
engaged at, as the flight computer does. A frame without a record (a folder without
``flight.tlog``, or a log cut short) is flown in NORMAL mode.

With a changed config (``overrides``) the replay is open loop: the aircraft is the recorded
one and cannot respond, so only the commands and the controller's internals change.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from autopilot.config import flight_law, load_autopilot_config
from autopilot.control import layout as ct
from autopilot.flight.failsafe import FlightMode
from autopilot.flight.onboard import Onboard
from autopilot.flight.step import initial_flight_state
from autopilot.mavlink import codec
from autopilot.mavlink.codec.frame_messages import FRAME, INBOUND_ROWS, R_ANSWER
from gcs_tools.replay.log_reader import ReadReport, read_tlog

CHANNELS = ("elevator", "aileron", "rudder", "throttle")
SYSTEM_ID = 1


@dataclass(frozen=True, slots=True)
class Divergence:
    """The first control step where the replay and the record disagree."""

    time_us: int  #: frame time, us
    channel: str  #: which control
    recorded: float  #: the value in the log (float32)
    replayed: float  #: the value the cores computed (float32)


@dataclass(slots=True)
class ReplayResult:
    """What a replay found."""

    frames: int = 0  #: frames flown
    compared: int = 0  #: frames with a recorded command to compare against
    divergence: Divergence | None = None  #: the first disagreement, if any
    time_s: list[float] = field(default_factory=list)  #: per flown frame
    recorded: list[tuple[float, ...]] = field(default_factory=list)  #: recorded controls
    replayed: list[tuple[float, ...]] = field(default_factory=list)  #: replayed controls
    diagnostics: list[np.ndarray] = field(default_factory=list)  #: controller outputs
    reports: tuple[ReadReport, ...] = ()  #: how the logs read
    limits_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: surface limits of the wire

    @property
    def identical(self) -> bool:
        """True if every compared command matched to the last bit."""
        return self.divergence is None and self.compared > 0


class RunInfoError(ValueError):
    """A run folder's ``run.json`` is not JSON or lacks what replay needs (one line)."""


def read_run_info(run_dir: Path) -> dict[str, Any]:
    """A run folder's ``run.json``, checked to be a JSON object.

    Parameters
    ----------
    run_dir : Path
        The run folder.

    Returns
    -------
    dict
        Its contents.

    Raises
    ------
    RunInfoError
        ``<folder>/run.json: not valid JSON (...)`` or ``... must be a JSON object``.
    """
    path = run_dir / "run.json"
    try:
        info = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise RunInfoError(f"{path}: not valid JSON ({exc})") from exc
    except UnicodeDecodeError as exc:
        raise RunInfoError(f"{path}: not text ({exc.reason})") from exc
    if not isinstance(info, dict):
        raise RunInfoError(f"{path}: must be a JSON object, got {type(info).__name__}")
    return info


def _run_config(run_dir: Path, overrides: dict[str, Any] | None) -> tuple[Any, str]:
    run = read_run_info(run_dir)
    path = run_dir / "run.json"
    controller = run.get("controller")
    if not isinstance(controller, str):
        why = "is missing" if controller is None else f"must be a string, got {controller!r}"
        raise RunInfoError(f"{path}: 'controller' {why} (the controller the run flew)")
    recorded = run.get("autopilot_overrides", {})
    if not isinstance(recorded, dict):
        raise RunInfoError(f"{path}: 'autopilot_overrides' must be an object, got {recorded!r}")
    sets = dict(recorded)
    sets.update(overrides or {})
    config = load_autopilot_config(run_dir / "configs" / "autopilot.toml", sets)
    return config, controller


class _Vehicle:
    """The flight computer's memory, as replay rebuilds it (:class:`Onboard`)."""

    def __init__(self, onboard: Onboard, envelope_rad: tuple[float, float, float]) -> None:
        self.onboard = onboard
        self.envelope_rad = envelope_rad
        #: the failsafe mode each frame was flown in, by frame time (the record)
        self.modes: dict[int, FlightMode] = {}
        self._sender_set = False

    def ground(self, stamp_us: int, msg: Any) -> None:
        """Apply one recorded ground-station message (the replies are not needed)."""
        request = codec.decode_gcs_request(msg, SYSTEM_ID)
        if request is not None:
            self.onboard.request(request, stamp_us, self.envelope_rad)

    def take(self, msg: Any) -> int:
        """One recorded plant message through the flight computer's frame path."""
        if not self._sender_set:  # the plant's identity, as the link paired with it
            self.onboard.link[0].plant_sender = (msg.get_srcSystem(), msg.get_srcComponent())
            self._sender_set = True
        return self.onboard.take(msg.get_msgbuf(), None, 0)


def _ground_messages(path: Path, report: ReadReport) -> list[tuple[int, Any]]:
    if not path.exists():
        return []
    return [
        (s, m)
        for s, m in read_tlog(path, codec.load_dialect(), report)
        if m.get_srcSystem() != SYSTEM_ID
    ]


_MODES = {int(m): m for m in FlightMode}


def _flight_modes(path: Path, report: ReadReport) -> dict[int, FlightMode]:
    """The failsafe mode of every frame flown, by ``time_usec``, from ``flight.tlog``.

    A mode this version does not know counts as NORMAL (no override); a stamp recorded
    twice keeps its last record.
    """
    modes: dict[int, FlightMode] = {}
    for _, msg in read_tlog(path, codec.load_dialect(), report):
        if msg.get_type() == "F16_CONTROLLER_STATUS":
            modes[int(msg.time_usec)] = _MODES.get(int(msg.mode), FlightMode.NORMAL)
    return modes


def replay_run(run_dir: Path | str, overrides: dict[str, Any] | None = None) -> ReplayResult:
    """Fly a run folder's recorded frames through the cores and compare the commands.

    Parameters
    ----------
    run_dir : Path or str
        A run folder of ``f16-sitl run`` (lockstep or real time).
    overrides : dict, optional
        Dotted autopilot-config keys to change (open-loop "what if").

    Returns
    -------
    ReplayResult
        Frames flown, the first divergence (if any), both command streams.
    """
    run_dir = Path(run_dir)
    config, controller = _run_config(run_dir, overrides)
    limits = np.array(config.tsmc.packed[ct.GN_LIMIT])
    dialect = codec.load_dialect()
    onboard = Onboard(
        flight_law(config, controller),
        initial_flight_state(config.estimator),
        dialect,
        limits,
        (1, 51, SYSTEM_ID, 1),
        armed=False,
    )
    vehicle = _Vehicle(onboard, config.envelope_rad)
    plant_rep, gcs_rep = (
        ReadReport(run_dir / "plant_link.tlog"),
        ReadReport(run_dir / "gcs_link.tlog"),
    )
    ground = _ground_messages(gcs_rep.path, gcs_rep)
    reports = (plant_rep, gcs_rep)
    flight_rep = ReadReport(run_dir / "flight.tlog")
    if flight_rep.path.exists():
        vehicle.modes = _flight_modes(flight_rep.path, flight_rep)
        reports = (*reports, flight_rep)
    result = ReplayResult(reports=reports, limits_rad=tuple(float(v) for v in limits))
    recorded: dict[int, tuple[float, ...]] = {}
    pending: dict[int, tuple[float, ...]] = {}
    g = 0
    for _, msg in read_tlog(plant_rep.path, dialect, plant_rep):
        kind = msg.get_type()
        if kind == "HIL_ACTUATOR_CONTROLS":
            recorded.setdefault(int(msg.time_usec), tuple(msg.controls[:4]))
            continue
        if kind not in INBOUND_ROWS:
            continue
        if kind == "HIL_SENSOR":
            t = int(msg.time_usec)
            while g < len(ground) and ground[g][0] <= t:
                vehicle.ground(*ground[g])
                g += 1
        # a resend (answered from the cache in flight), an old or a refused frame: not flown
        if vehicle.take(msg) != FRAME or not onboard.commanded.armed:
            continue
        pending[onboard.frame_us] = _fly(vehicle, result)
    for t, controls in pending.items():
        if t in recorded:
            result.compared += 1
            if result.divergence is None:
                result.divergence = _first_difference(t, recorded[t], controls)
        result.recorded.append(recorded.get(t, (np.nan,) * 4))
    return result


def _fly(vehicle: _Vehicle, result: ReplayResult) -> tuple[float, ...]:
    """Fly the frame taken last in the mode the record says; the controls of its answer."""
    onboard = vehicle.onboard
    time_us = onboard.frame_us
    onboard.fly(vehicle.modes.get(time_us, FlightMode.NORMAL), 0)
    values = onboard.link[0].values[R_ANSWER]
    first = int(onboard.table[0].field[R_ANSWER, 2])  # controls[0]
    controls = tuple(float(np.float32(v)) for v in values[first : first + 4])
    result.frames += 1
    result.time_s.append(time_us * 1e-6)
    result.replayed.append(controls)
    result.diagnostics.append(np.array(onboard.flight.step[0].diagnostics))
    return controls


def _first_difference(
    time_us: int, recorded: tuple[float, ...], replayed: tuple[float, ...]
) -> Divergence | None:
    for name, a, b in zip(CHANNELS, recorded, replayed, strict=True):
        if struct.pack("<f", a) != struct.pack("<f", b):
            return Divergence(time_us, name, a, b)
    return None
