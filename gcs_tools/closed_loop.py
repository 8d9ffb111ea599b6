"""The in-process closed loop: the plant core and the flight computer's cores in one process.

Each control period (250 Hz by default) reads as the flight code does: the plant's outputs
(truth feedback) and the onboard actuator model's deflections form the controller input;
the controller's surface command is held (zero-order hold) while the plant integrates its
1 kHz steps and the onboard actuator model follows the same command. No MAVLink, sensors or
estimator: this is the fast design loop that the SITL pair is checked against.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from autopilot.config import AutopilotConfig
from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control import layout as ct
from autopilot.control.actuator_model import ActuatorModelParams, actuator_kernel
from gcs_tools.scenario import Scenario
from sitl_plant.config import PlantConfig, build_model
from sitl_plant.dynamics import outputs as po
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.integrate import advance_packed
from sitl_plant.model import PlantModel
from sitl_plant.trim.solver import TrimRequest, TrimResult, trim

CONTROLLERS = ("tsmc", "backstepping")

#: Columns of the per-step log (all SI and rad).
LOG_TRUTH = ("alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "airspeed", "altitude")
_TRUTH_IDX = np.array(
    [
        po.OUT_ALPHA,
        po.OUT_BETA,
        po.OUT_PHI,
        po.OUT_THETA,
        po.OUT_PSI,
        po.OUT_P,
        po.OUT_Q,
        po.OUT_R,
        po.OUT_AIRSPEED,
        po.OUT_ALTITUDE,
    ]
)
#: Plant outputs read by the controller, in the order of its inputs IN_ALPHA..IN_R.
_ATTITUDE_IDX = _TRUTH_IDX[:8]


@dataclass(frozen=True, slots=True)
class LoopSetup:
    """Everything one closed-loop run needs, resolved from the configs and the scenario."""

    scenario: Scenario  #: targets and start condition
    controller: str  #: "tsmc" or "backstepping"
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
    diverged: bool  #: the run left the envelope or went non-finite
    wall_s: float  #: wall time of the loop, s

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
) -> LoopSetup:
    """Resolve a scenario against the configs: loadings, uncertainty switches, the trim.

    Parameters
    ----------
    scenario : Scenario
        The scenario (its loadings must exist in both configs).
    controller : str
        "tsmc" or "backstepping".
    plant_config : PlantConfig
        Plant config (loading and uncertainty are taken from the scenario).
    autopilot_config : AutopilotConfig
        Autopilot config, already loaded with the scenario's onboard loading.
    rate_limits : bool
        False removes the actuator rate limits from the plant and the onboard model.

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
            autopilot_config.tsmc, servo_rate_gap_rad=act.rate_saturation_gap_rad
        )
        autopilot_config = dataclasses.replace(autopilot_config, actuator_model=act, tsmc=tsmc)
    plant = build_model(config)
    trimmed = trim(TrimRequest(scenario.airspeed_m_s, scenario.altitude_m), plant)
    return LoopSetup(scenario, controller, plant, autopilot_config, trimmed, rate_limits)


def _controller_kernels(setup: LoopSetup) -> tuple[Callable, Callable, np.ndarray]:
    if setup.controller == "tsmc":
        return (
            attitude_controller.tsmc_step_kernel,
            attitude_controller.initial_state_kernel,
            setup.autopilot.tsmc.packed,
        )
    return (
        baseline_backstepping.baseline_step_kernel,
        baseline_backstepping.initial_state_kernel,
        setup.autopilot.baseline.packed,
    )


def _fill_truth_input(inp: np.ndarray, y: np.ndarray) -> None:
    """Write the plant's outputs (truth feedback) into the controller input vector."""
    inp[ct.IN_ALPHA : ct.IN_R + 1] = y[_ATTITUDE_IDX]
    inp[ct.IN_AIRSPEED], inp[ct.IN_QBAR] = y[po.OUT_AIRSPEED], y[po.OUT_QBAR]


def _warm_up(setup: LoopSetup, inp: np.ndarray, x: np.ndarray, u: np.ndarray) -> None:
    """Load (or, on a fresh install, compile) every kernel the loop calls, outside its timing."""
    plant, ap = setup.plant, setup.autopilot
    step_kernel, init_kernel, gains = _controller_kernels(setup)
    model_vec, coef = ap.onboard_model.packed, ap.onboard_model.morelli_coefficients
    y = po.compute_outputs(x, u[3], 0.0, plant.params, plant.tables, plant.engine)
    probe = inp.copy()
    _fill_truth_input(probe, y)
    probe[ct.IN_SURFACE] = x[sl.ELEVATOR : sl.RUDDER + 1]
    step_kernel(init_kernel(probe, gains, model_vec, coef), probe, 0.004, gains, model_vec, coef)
    actuator_kernel(probe[ct.IN_SURFACE], probe[ct.IN_SURFACE], 0.004, ap.actuator_model.packed)
    advance_packed(x, u, 0.0, plant.step_us * 1e-6, 1, *plant.packed)


def fly(setup: LoopSetup, progress: Callable[[float], None] | None = None) -> LoopLog:
    """Fly the scenario in process and record every control step.

    Parameters
    ----------
    setup : LoopSetup
        From :func:`prepare`.
    progress : callable, optional
        Called with the simulated time about once per simulated second.

    Returns
    -------
    LoopLog
        The run's records.
    """
    plant, ap = setup.plant, setup.autopilot
    step_kernel, init_kernel, gains = _controller_kernels(setup)
    model_vec, coef = ap.onboard_model.packed, ap.onboard_model.morelli_coefficients
    act_params = ap.actuator_model.packed
    control_us = int(round(1e6 / ap.control_rate_hz))
    if control_us % plant.step_us:
        raise ValueError(
            f"control period {control_us} us is not a multiple of the plant step {plant.step_us} us"
        )
    n_sub, dt_c = control_us // plant.step_us, control_us * 1e-6
    n = int(round(setup.scenario.duration_s * 1e6 / control_us))
    params, tables, engine = plant.packed
    c = setup.trim.command
    u = np.array([c.elevator_rad, c.aileron_rad, c.rudder_rad, c.throttle_frac])
    x = setup.trim.state().x
    trim_x1 = (
        setup.trim.condition.alpha_rad,
        setup.trim.condition.beta_rad,
        setup.trim.condition.phi_rad,
    )
    modelled = x[sl.ELEVATOR : sl.RUDDER + 1].copy()
    inp = np.zeros(ct.N_INPUT)
    inp[ct.IN_THROTTLE] = c.throttle_frac
    log_t, log_truth, log_tgt = np.zeros(n), np.zeros((n, 10)), np.zeros((n, 3))
    log_cmd, log_surf, log_out = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, ct.N_OUTPUT))
    state_vec = None
    diverged, k = False, 0
    _warm_up(setup, inp, x, u)
    wall0 = time.perf_counter()
    for k in range(n):
        t_s = k * dt_c
        y = po.compute_outputs(x, u[3], t_s, plant.params, plant.tables, plant.engine)
        _fill_truth_input(inp, y)
        inp[ct.IN_TARGET] = setup.scenario.targets_rad(t_s, trim_x1)
        inp[ct.IN_SURFACE] = modelled
        if state_vec is None:
            state_vec = init_kernel(inp, gains, model_vec, coef)
        state_vec, out = step_kernel(state_vec, inp, dt_c, gains, model_vec, coef)
        u[0:3] = ct.output_view(out).command
        log_t[k], log_tgt[k], log_out[k] = t_s, inp[ct.IN_TARGET], out
        log_truth[k] = y[_TRUTH_IDX]
        log_cmd[k], log_surf[k] = u[0:3], x[sl.ELEVATOR : sl.RUDDER + 1]
        modelled = actuator_kernel(modelled, u[0:3], dt_c, act_params)
        x, inside = advance_packed(x, u, t_s, plant.step_us * 1e-6, n_sub, params, tables, engine)
        if not inside or not np.isfinite(x).all():
            diverged = True
            break
        if progress is not None and k % int(1.0 / dt_c) == 0:
            progress(t_s)
    m = k + 1
    return LoopLog(
        log_t[:m],
        log_truth[:m],
        log_tgt[:m],
        ct.output_view(log_out[:m]).y_c,
        log_cmd[:m],
        log_surf[:m],
        log_out[:m],
        diverged,
        time.perf_counter() - wall0,
    )
