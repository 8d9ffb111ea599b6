"""The in-process closed loop on truth feedback: the plant core and the flight computer's.

Each control period (250 Hz by default) is one frame of the flight computer's own compiled
frame step (``autopilot.flight.frame_step``: engagement, hold and re-engagement, as the
process and log replay fly it), with the plant's true outputs in place of sensors and the
EKF (:class:`autopilot.estimation.truth.TruthFeedback`), and one period of the plant's own
compiled step (``sitl_plant.simulation.period``); both composed in one compiled loop,
:mod:`gcs_tools.offline`. No MAVLink, sensors or filter: this is the fast design loop that
the SITL pair is checked against. :mod:`gcs_tools.estimated_loop` flies the same loop on
sensors and the EKF, over the wire as MAVLink carries it.

The loop keeps simulated time as ``k * dt`` in seconds, as it always has; the plant
process counts integer microseconds (``time_us * 1e-6``). The two may differ in the last
bit, which the time-varying uncertainties would carry into the flight, so this loop
advances the plant with its own time (``gcs_tools.offline.loop``, ``TRUTH``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from autopilot.config import AutopilotConfig, flight_law
from autopilot.control import layout as ct
from autopilot.control.actuator_model import ActuatorModelParams
from autopilot.estimation.truth import TruthFeedback
from autopilot.flight.step import CONTROLLERS, FlightLaw
from autopilot.flight.targets import TargetSchedule
from autopilot.messages import AttitudeTarget
from gcs_tools.metrics import tracking_metrics
from gcs_tools.offline.run import Checkpoints, OfflineLog, fly_offline
from gcs_tools.scenario import Scenario, speed_hold_config
from sitl_plant.config import PlantConfig, build_model, trim_model
from sitl_plant.simulation.model import PlantModel
from sitl_plant.trim.solver import TrimRequest, TrimResult, trim

__all__ = [
    "CONTROLLERS",
    "LOG_TRUTH",
    "LoopLog",
    "LoopSetup",
    "fly",
    "log_of",
    "prepare",
    "run_metrics",
    "truth_law",
    "truth_schedule",
]

#: Columns of the per-step log (all SI and rad).
LOG_TRUTH = ("alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "airspeed", "altitude")


@dataclass(frozen=True, slots=True)
class LoopSetup:
    """Everything one closed-loop run needs, resolved from the configs and the scenario."""

    scenario: Scenario  #: targets and start condition
    controller: str  #: "tsmc" or "baseline"
    plant: PlantModel  #: the plant model (loading and uncertainty of the scenario)
    autopilot: AutopilotConfig  #: flight-computer config (onboard loading of the scenario)
    trim: TrimResult  #: the trim the run starts from
    rate_limits: bool  #: False: plant and onboard actuator model without rate limits


@dataclass(frozen=True, slots=True)
class LoopLog:
    """Per-control-step records of a run; every array has one row per step."""

    time_s: np.ndarray  #: (n,) time of the step, s
    truth: np.ndarray  #: (n, 10) LOG_TRUTH columns, rad, rad/s, m/s, m
    target_rad: np.ndarray  #: (n, 3) y_d: alpha, beta, phi targets
    y_c_rad: np.ndarray  #: (n, 3) filtered command y_c
    command_rad: np.ndarray  #: (n, 3) surface commands (elevator, aileron, rudder)
    surface_rad: np.ndarray  #: (n, 3) actual plant surfaces
    diagnostics: np.ndarray  #: (n, N_OUTPUT) controller output vectors (layout.ControlOutput)
    diverged: bool  #: the run left the envelope, reached the ground or went non-finite
    wall_s: float  #: wall time of the loop, s

    @classmethod
    def of_records(
        cls,
        dt_s: float,
        records: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
        diverged: bool,
        wall_s: float,
    ) -> LoopLog:
        """The log of (truth, target, command, surface, diagnostics) rows, one per step.

        The time axis comes from the control period and y_c from the diagnostics.
        """
        truth, target, command, surface, diagnostics = records
        time_s = np.arange(len(truth)) * dt_s
        y_c = ct.output_view(diagnostics).y_c
        return cls(time_s, truth, target, y_c, command, surface, diagnostics, diverged, wall_s)

    @property
    def e1_rad(self) -> np.ndarray:
        """(n, 3) tracking error x1 - y_c from the true state, rad."""
        return self.truth[:, 0:3] - self.y_c_rad


def prepare(
    scenario: Scenario,
    controller: str,
    plant_config: PlantConfig,
    autopilot_config: AutopilotConfig,
    rate_limits: bool = True,
    trimmer: Callable[[TrimRequest, PlantConfig], TrimResult] | None = None,
) -> LoopSetup:
    """Resolve a scenario against the configs: loadings, uncertainty switches, the trim.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its loadings must exist in both configs).
    controller : str
        "tsmc" or "baseline".
    plant_config : PlantConfig
        Plant config (loading and uncertainty are taken from the scenario).
    autopilot_config : AutopilotConfig
        Autopilot config, already loaded with the scenario's onboard loading.
    rate_limits : bool
        False removes the actuator rate limits from the plant and the onboard model.
    trimmer : callable, optional
        ``trimmer(request, config)`` returns the trim of the resolved plant config (a
        memo of :func:`sitl_plant.trim.solver.trim` on :func:`sitl_plant.config.trim_model`,
        the default).

    Returns
    -------
    LoopSetup
        Ready to fly.
    """
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    if scenario.plant_loading not in plant_config.loadings:
        raise ValueError(
            f"{scenario.source}: plant_loading {scenario.plant_loading!r} is not "
            f"in {plant_config.source}"
        )
    unc = dataclasses.replace(
        plant_config.uncertainty,
        coefficient_scaling=scenario.coefficient_scaling,
        moment_disturbance=scenario.moment_disturbance,
    )
    config = dataclasses.replace(plant_config, loading_name=scenario.plant_loading, uncertainty=unc)
    if not rate_limits:
        unlimited = 1e6
        config = dataclasses.replace(
            config,
            elevator=dataclasses.replace(config.elevator, rate_limit_rad_s=unlimited),
            aileron=dataclasses.replace(config.aileron, rate_limit_rad_s=unlimited),
            rudder=dataclasses.replace(config.rudder, rate_limit_rad_s=unlimited),
        )
        act = autopilot_config.actuator_model
        act = ActuatorModelParams(act.bandwidth_rad_s, act.position_limits, np.full(3, unlimited))
        tsmc = dataclasses.replace(
            autopilot_config.tsmc,
            servo_rate_gap_rad=act.rate_saturation_gap_rad,
            servo_rate_limits_rad_s=act.rate_limits_rad_s,
        )
        baseline = dataclasses.replace(
            autopilot_config.baseline, servo_rate_limits_rad_s=act.rate_limits_rad_s
        )
        autopilot_config = dataclasses.replace(
            autopilot_config, actuator_model=act, tsmc=tsmc, baseline=baseline
        )
    if scenario.thrust_n is not None:  # the plant flies the held thrust, trimmed on the engine
        config = dataclasses.replace(
            config, fixed_thrust_n=scenario.thrust_n, fixed_thrust_from_s=scenario.thrust_from_s
        )
    plant = build_model(config)
    request = TrimRequest(scenario.airspeed_m_s, scenario.altitude_m)
    trimmed = trim(request, trim_model(config)) if trimmer is None else trimmer(request, config)
    if scenario.thrust_mode == "trim_airspeed":  # the autothrottle holds the trim airspeed
        autopilot_config = speed_hold_config(autopilot_config, scenario.airspeed_m_s)
    return LoopSetup(scenario, controller, plant, autopilot_config, trimmed, rate_limits)


def log_of(log: OfflineLog) -> LoopLog:
    """The :class:`LoopLog` of an in-process run's records.

    Parameters
    ----------
    log : OfflineLog
        What :func:`gcs_tools.offline.run.fly_offline` recorded.

    Returns
    -------
    LoopLog
        The same rows.
    """
    r = log.records
    records = (r.truth, r.target, r.command, r.surface, r.diagnostics)
    return LoopLog.of_records(log.dt_s, records, log.diverged, log.wall_s)


def truth_law(setup: LoopSetup) -> FlightLaw:
    """The setup's flight law with truth feedback in place of the EKF."""
    law = flight_law(setup.autopilot, setup.controller)
    return dataclasses.replace(law, estimator=TruthFeedback())


def truth_schedule(scenario: Scenario, trim_x1: tuple[float, ...], dt_s: float) -> TargetSchedule:
    """The scenario's targets as a schedule of frame times, exact in float64.

    A segment is in force from the first frame ``k`` with ``start_s <= k * dt_s`` (the
    first segment from the start); a target the scenario leaves out is the trim value.
    """
    targets = []
    for seg in scenario.segments:
        values = (seg.alpha_rad, seg.beta_rad, seg.phi_rad)
        target = AttitudeTarget(
            *(float(trim_x1[i]) if v is None else float(v) for i, v in enumerate(values))
        )
        k = max(int(math.floor(seg.start_s / dt_s)) - 1, 0)
        while k * dt_s < seg.start_s:
            k += 1
        targets.append((k * int(round(dt_s * 1e6)), target))
    return TargetSchedule(targets[0][1], tuple(targets[1:]))


def fly(
    setup: LoopSetup,
    progress: Callable[[float], None] | None = None,
    checkpoints: Checkpoints | None = None,
) -> LoopLog:
    """Fly the scenario in process on truth feedback and record every control step.

    Parameters
    ----------
    setup : LoopSetup
        From :func:`prepare`.
    progress : callable, optional
        Called with the simulated time about once per simulated second.
    checkpoints : Checkpoints, optional
        Save the flight's state, or fly on from a checkpoint (``gcs_tools.offline.run``).

    Returns
    -------
    LoopLog
        The run's records.
    """
    law = truth_law(setup)
    n, schedule = frame_plan(setup, law)
    return log_of(
        fly_offline(setup, schedule, n, "truth", progress=progress, checkpoints=checkpoints)
    )


def frame_plan(setup: LoopSetup, law: FlightLaw) -> tuple[int, TargetSchedule]:
    """Frames in the run, and the targets from the trim.

    Raises ValueError if the control period is not a whole number of plant steps.
    """
    plant = setup.plant
    period_us = int(round(law.dt_s * 1e6))
    if period_us % plant.step_us:
        raise ValueError(
            f"control period {period_us} us is not a multiple of the plant step {plant.step_us} us"
        )
    n = int(round(setup.scenario.duration_s * 1e6 / period_us))
    condition = setup.trim.condition
    trim_x1 = (condition.alpha_rad, condition.beta_rad, condition.phi_rad)
    return n, truth_schedule(setup.scenario, trim_x1, law.dt_s)


def run_metrics(log: LoopLog, rate_limits_rad_s: np.ndarray | None = None) -> dict[str, object]:
    """The metrics JSON of a closed-loop log, with the wall time.

    ``rate_limits_rad_s`` (3,) are the servo rate limits the activity metrics count
    against (default: the installed plant config's).
    """
    metrics = tracking_metrics(
        log.time_s,
        log.e1_rad,
        log.command_rad,
        log.surface_rad,
        log.truth[:, 8],
        log.diverged,
        rate_limits_rad_s=rate_limits_rad_s,
    )
    metrics["wall_s"] = log.wall_s
    return metrics
