"""The in-process closed loop on sensors and the EKF, through the real MAVLink codecs.

Each frame goes the way it goes between the two processes, without the sockets: the
plant's frame step samples its sensors, the plant codec packs the frame's messages into
MAVLink 2 bytes, the autopilot's parser and frame assembler turn them back into a sensor
frame (float32 wire rounding included), :func:`autopilot.flight.step.flight_step`
estimates and controls, and the command travels back as ``HIL_ACTUATOR_CONTROLS`` bytes.
So this loop and a lockstep run of the two processes fly the same numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from autopilot.config import flight_law
from autopilot.control import layout as ct
from autopilot.flight.step import FlightState, fly_frame, initial_flight_state
from autopilot.flight.targets import TargetSchedule, schedule_target
from autopilot.mavlink import codec as fc_codec
from autopilot.mavlink.assembler import FrameAssembler
from autopilot.messages import AttitudeTarget
from gcs_tools.closed_loop import LoopLog, LoopSetup
from gcs_tools.commands import schedule_targets_deg
from gcs_tools.scenario import Scenario
from sitl_plant.dynamics.quaternion import euler_from_quaternion
from sitl_plant.mavlink import codec as plant_codec
from sitl_plant.runtime.plant_step import advance_frame, initial_frame
from sitl_plant.sensors.suite import SensorParams

#: Columns of ``EstimatedLog.estimate``, matching the first eight of ``LOG_TRUTH``.
ESTIMATE_COLUMNS = ("alpha", "beta", "phi", "theta", "psi", "p", "q", "r")


@dataclass(frozen=True, slots=True)
class EstimatedLog:
    """A closed-loop log plus what the estimator believed at each step."""

    loop: LoopLog  #: the same records as a truth-feedback run
    estimate: np.ndarray  #: (n, 8) ESTIMATE_COLUMNS, rad and rad/s (NaN before healthy)
    rejections: dict[str, int]  #: samples the EKF rejected, per source


class _Wire:
    """Pack messages with one side's dialect and parse them with the other's."""

    def __init__(self, tx_dialect: Any, rx_dialect: Any, tx_ids: tuple[int, int]) -> None:
        self.tx = tx_dialect.MAVLink(None, srcSystem=tx_ids[0], srcComponent=tx_ids[1])
        self.rx = rx_dialect.MAVLink(None, srcSystem=0, srcComponent=0)

    def carry(self, msg: Any) -> Any:
        frame = msg.pack(self.tx)
        self.tx.seq = (self.tx.seq + 1) % 256
        return self.rx.parse_buffer(frame)[0]


def wire_schedule(scenario: Scenario, trim_alpha_rad: float) -> TargetSchedule:
    """The scenario's targets exactly as the flight computer receives them over MAVLink.

    The ground station sends each segment in degrees as float32 ``COMMAND_LONG`` params
    with its start time; this rounds the same way, so this loop and a SITL run fly the
    same targets to the last bit.
    """
    sched = TargetSchedule()
    for start_s, *angles_deg in schedule_targets_deg(scenario, trim_alpha_rad):
        a, b, p = (math.radians(float(np.float32(v))) for v in angles_deg)
        start = float(np.float32(start_s))
        sched = schedule_target(
            sched, AttitudeTarget(a, b, p), round(start * 1e6) if start > 0 else None, 0
        )
    return sched


def fly_estimated(
    setup: LoopSetup,
    sensor_params: SensorParams,
    seed: int,
    progress: Callable[[float], None] | None = None,
) -> EstimatedLog:
    """Fly the scenario on sensors and the EKF, every frame through the codecs.

    Parameters
    ----------
    setup : LoopSetup
        From :func:`gcs_tools.closed_loop.prepare`.
    sensor_params : SensorParams
        The plant's sensor models.
    seed : int
        Seed of the plant's noise generator.
    progress : callable, optional
        Called with the simulated time about once per simulated second.

    Returns
    -------
    EstimatedLog
        Records per control step, truth and estimate.
    """
    plant, law = setup.plant, flight_law(setup.autopilot, setup.controller)
    period_us = int(round(law.dt_s * 1e6))
    n_steps, n = period_us // plant.step_us, int(round(setup.scenario.duration_s / law.dt_s))
    limits = np.array(
        [
            plant.params.elevator_limit_rad,
            plant.params.aileron_limit_rad,
            plant.params.rudder_limit_rad,
        ]
    )
    rng = np.random.default_rng(seed)
    frame, samples, truth = initial_frame(plant, setup.trim, sensor_params, rng)
    command = setup.trim.command
    dialect = fc_codec.load_dialect()
    down = _Wire(plant_codec.DIALECT, dialect, (1, 51))
    up = _Wire(dialect, plant_codec.DIALECT, (1, 1))
    assembler = FrameAssembler(limits)
    state = initial_flight_state(law.estimator)
    schedule = wire_schedule(setup.scenario, setup.trim.condition.alpha_rad)
    rec = {
        k: np.full((n, w), np.nan)
        for k, w in (
            ("truth", 10),
            ("target", 3),
            ("cmd", 3),
            ("surf", 3),
            ("out", ct.N_OUTPUT),
            ("est", 8),
        )
    }
    diverged, k = False, 0
    wall0 = time.perf_counter()
    for k in range(n):
        for msg in plant_codec.encode_frame_messages(
            samples,
            truth,
            frame.aircraft.surfaces_rad,
            limits,
            command.throttle_frac,
            plant_codec.GeoOrigin(0.0, 0.0),
        ):
            sensor_frame = assembler.add(down.carry(msg))
        t_s = frame.aircraft.time_s
        state, schedule, out = fly_frame(
            state, schedule, sensor_frame, law, (assembler.positions_rad, assembler.throttle_frac)
        )
        _, command = plant_codec.decode_actuator_controls(
            up.carry(fc_codec.encode_surface_command(out.command, limits)), limits
        )
        _record(rec, k, truth, frame.aircraft.surfaces_rad, out.target, command, out)
        frame, samples, truth = advance_frame(frame, command, n_steps, plant, sensor_params, rng)
        if frame.aircraft.envelope_exceeded or not np.isfinite(frame.aircraft.x).all():
            diverged = True
            break
        if progress is not None and k % int(round(1.0 / law.dt_s)) == 0:
            progress(t_s)
    m = k + 1
    t = np.arange(m) * law.dt_s
    loop = LoopLog(
        t,
        rec["truth"][:m],
        rec["target"][:m],
        ct.output_view(rec["out"][:m]).y_c,
        rec["cmd"][:m],
        rec["surf"][:m],
        rec["out"][:m],
        diverged,
        time.perf_counter() - wall0,
    )
    return EstimatedLog(loop, rec["est"][:m], dict(_rejections(state)))


def _record(
    rec: dict[str, np.ndarray],
    k: int,
    truth: Any,
    surfaces: np.ndarray,
    target: AttitudeTarget,
    command: Any,
    out: Any,
) -> None:
    q = truth.quaternion_bn
    phi, theta, psi = euler_from_quaternion(q[0], q[1], q[2], q[3])
    rec["truth"][k] = (
        truth.alpha_rad,
        truth.beta_rad,
        phi,
        theta,
        psi,
        *truth.omega_b_rad_s,
        truth.airspeed_m_s,
        -truth.position_ned_m[2],
    )
    rec["target"][k] = (target.alpha_rad, target.beta_rad, target.phi_rad)
    rec["cmd"][k] = (command.elevator_rad, command.aileron_rad, command.rudder_rad)
    rec["surf"][k] = surfaces
    rec["out"][k] = out.diagnostics
    e = out.estimate
    if e.healthy:
        rec["est"][k] = (
            e.alpha_rad,
            e.beta_rad,
            e.phi_rad,
            e.theta_rad,
            e.psi_rad,
            *e.omega_b_rad_s,
        )


def _rejections(state: FlightState) -> dict[str, int]:
    return asdict(state.estimator.rejections)
