"""The in-process closed loop on sensors and the EKF, with what the MAVLink link does.

Each frame goes the way it goes between the two processes, without the sockets, through
the two processes' own compiled steps (:mod:`gcs_tools.offline`): the plant's period
samples its sensors, its encoder builds the frame's messages, the link carries their
values to the flight computer's decoder (float32 wire rounding, scaled integers, bounds
refusals included), the flight computer's frame step estimates and controls, and the
command travels back as ``HIL_ACTUATOR_CONTROLS`` would. So this loop and a lockstep run
of the two processes fly the same numbers.

Two links fly the same numbers:

- ``"equivalent"`` (the default): each message's values make the round trip the wire
  gives them (``simlink.frame_codec.round_trip``), without packing bytes.
- ``"bytes"``: each message is packed into MAVLink 2 bytes and parsed back.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from autopilot.config import flight_law
from autopilot.flight.targets import TargetSchedule, schedule_target
from autopilot.messages import AttitudeTarget
from gcs_tools.closed_loop import LoopLog, LoopSetup, log_of
from gcs_tools.commands import schedule_targets_deg
from gcs_tools.offline.run import ORIGIN, WIRES, Checkpoints, fly_offline
from gcs_tools.scenario import Scenario
from sitl_plant.sensors.suite import SensorParams

__all__ = ["ESTIMATE_COLUMNS", "ORIGIN", "WIRES", "EstimatedLog", "fly_estimated", "wire_schedule"]

#: Columns of ``EstimatedLog.estimate``, matching the first eight of ``LOG_TRUTH``.
ESTIMATE_COLUMNS = ("alpha", "beta", "phi", "theta", "psi", "p", "q", "r")


@dataclass(frozen=True, slots=True)
class EstimatedLog:
    """A closed-loop log plus what the estimator believed at each step."""

    loop: LoopLog  #: the same records as a truth-feedback run
    estimate: np.ndarray  #: (n, 8) ESTIMATE_COLUMNS, rad and rad/s (NaN before healthy)
    rejections: dict[str, int]  #: samples the EKF rejected, per source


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
    wire: str = WIRES[0],
    checkpoints: Checkpoints | None = None,
) -> EstimatedLog:
    """Fly the scenario on sensors and the EKF, every frame through the link.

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
    wire : str, optional
        ``"equivalent"`` (default: the values' round trip) or ``"bytes"`` (packed and
        parsed): the link (module doc); both fly the same numbers.
    checkpoints : Checkpoints, optional
        Save the flight's state, or fly on from a checkpoint (``gcs_tools.offline.run``).

    Returns
    -------
    EstimatedLog
        Records per control step, truth and estimate.
    """
    law = flight_law(setup.autopilot, setup.controller)
    n = int(round(setup.scenario.duration_s / law.dt_s))
    schedule = wire_schedule(setup.scenario, setup.trim.condition.alpha_rad)
    log = fly_offline(setup, schedule, n, "ekf", (sensor_params, seed), progress, wire, checkpoints)
    return EstimatedLog(log_of(log), log.records.estimate, log.rejections)
