"""The truth-feedback loop compiled whole: the same kernels, no Python between frames.

:func:`gcs_tools.closed_loop.fly` flies each frame through the flight computer's own
:func:`autopilot.flight.step.fly_frame`, which costs tens of microseconds of Python per
frame around a few microseconds of compiled arithmetic. :func:`fly_span` flies a span of
frames in one compiled call. It calls the very kernels ``fly_frame`` calls (the
controller's initial-state and step kernels, the onboard actuator model, the plant's
RK4 advance and outputs) with the same arguments in the same order, and takes the same
decisions, so every number it records is the reference loop's to the last bit
(``tests/gcs_tools/test_truth_loop.py`` holds the two against each other):

- before the controller engages, the onboard actuator model follows the plant's
  surfaces and the attitude loop holds the plant's throttle (``follow_actuators``);
- the scenario's targets take effect at their frame (``target_at``); without a target
  the loop holds the true angle of attack with wings level, and adopts that target;
- a true state that is not finite is unhealthy: the command holds on the onboard
  surfaces and the controller's state is not advanced; an invalid controller step holds
  likewise; after a hold of more than one step the controller re-engages from the
  current input, as at first engagement; a command that is not finite never leaves.

What the compiled loop does not fly is named by :func:`ineligibility` (a fault-injected
estimate, another estimator, a flight law or flight state with fields it does not know);
:func:`gcs_tools.closed_loop.fly` then flies the Python loop, which stays the reference.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control import layout as ct
from autopilot.control.actuator_model import actuator_kernel
from autopilot.estimation.truth import TruthFeedback
from autopilot.flight.step import FlightLaw, FlightState
from autopilot.flight.targets import TargetSchedule
from simlink.borrowed import borrowed
from sitl_plant.aero.tables import AeroTables, EngineTables
from sitl_plant.dynamics import outputs as plant_out
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.integrate import inside_tables, rk4_advance_into
from sitl_plant.dynamics.packing import unpack_engine, unpack_params, unpack_tables
from sitl_plant.dynamics.params import PlantParams

__all__ = [
    "KNOWN_LAW_FIELDS",
    "KNOWN_STATE_FIELDS",
    "advance_observed",
    "controller_kind",
    "controller_step",
    "fly_span",
    "ineligibility",
    "observe",
    "schedule_arrays",
]

#: The FlightLaw and FlightState fields the compiled loop flies; a law or state with any
#: other field (a new mode of the flight code) flies the Python loop until it is ported.
KNOWN_LAW_FIELDS = (
    "controller",
    "gains",
    "model",
    "morelli",
    "actuator",
    "dt_s",
    "estimator",
    "autothrottle",
    "record",
)
KNOWN_STATE_FIELDS = ("memory", "controller_gains", "ekf_pending", "filtered")
_KINDS = {"tsmc": 0, "baseline": 1}  #: the ``kind`` argument of :func:`fly_span`

# Memory slots of the integer vector ``counters`` of :func:`fly_span`.
C_TIME_US, C_HELD, C_ENGAGED, C_NEXT_TARGET, C_HAS_TARGET = 0, 1, 2, 3, 4
N_COUNTERS = 5
# Memory slots of the float vector ``onboard``: the onboard actuator model's surfaces,
# the throttle the attitude loop holds and the throttle the plant reports (flies).
O_SURFACES, O_THROTTLE, O_REPORTED = 0, 3, 4
N_ONBOARD = 5

# Slices as integer bounds (compiled code reads these as constants).
_TRUTH0, _TRUTH1 = plant_out.OUT_ALPHA, plant_out.OUT_ALTITUDE + 1
_SURF0, _SURF1 = sl.ELEVATOR, sl.RUDDER + 1
_CMD0, _CMD1 = ct.OUT_CMD.start, ct.OUT_CMD.stop
_VALID = ct.OUT_VALID.start


@numba.njit(cache=True, error_model="numpy")
def controller_step(
    kind: int,
    ctrl: np.ndarray,
    inp: np.ndarray,
    init: bool,
    law: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float],
) -> tuple[np.ndarray, np.ndarray]:
    """The controller's (re-)engagement if ``init``, then its step (as ``frame_step.step_frame``).

    Parameters
    ----------
    kind : int
        0 for the TSMC, 1 for the baseline.
    ctrl : numpy.ndarray
        The controller's state before the step (ignored when ``init``).
    inp : numpy.ndarray
        (N_INPUT,) the step's input, record ``ControlInput``.
    init : bool
        True to (re-)engage from ``inp`` first, bumplessly.
    law : tuple
        (gains, onboard model, Morelli coefficients, actuator params, dt_s).

    Returns
    -------
    tuple of numpy.ndarray
        The new controller state and the (N_OUTPUT,) output.
    """
    gains, model, morelli, _, dt_s = law
    if kind == 0:
        if init:
            ctrl = attitude_controller.initial_state_kernel(inp, gains, model, morelli)
        return attitude_controller.tsmc_step_kernel(ctrl, inp, dt_s, gains, model, morelli)
    if init:
        ctrl = baseline_backstepping.initial_state_kernel(inp, gains, model, morelli)
    return baseline_backstepping.baseline_step_kernel(ctrl, inp, dt_s, gains, model, morelli)


def ineligibility(law: FlightLaw, state: FlightState, hooked: bool) -> str | None:
    """Why :func:`fly_span` cannot fly this run (None: it can).

    Parameters
    ----------
    law : FlightLaw
        The run's flight law.
    state : FlightState
        The flight state the run starts from.
    hooked : bool
        True if a callback replaces the true state handed to the flight computer.

    Returns
    -------
    str or None
        The reason the Python loop must fly the run instead, or None.
    """
    if hooked:
        return "the estimate handed to the flight computer is replaced by a callback"
    law_fields = tuple(f.name for f in dataclasses.fields(law))
    if law_fields != KNOWN_LAW_FIELDS:
        return f"the flight law has fields {law_fields}, not {KNOWN_LAW_FIELDS}"
    state_fields = tuple(f.name for f in dataclasses.fields(state))
    if state_fields != KNOWN_STATE_FIELDS:
        return f"the flight state has fields {state_fields}, not {KNOWN_STATE_FIELDS}"
    if not isinstance(law.estimator, TruthFeedback):
        return f"the estimator is {type(law.estimator).__name__}, not truth feedback"
    if law.controller not in _KINDS:
        return f"controller {law.controller!r} has no compiled step"
    if law.autothrottle is not None:
        return "the autothrottle is on (it has no compiled step)"
    if (
        state.controller is not None
        or state.estimator is not None
        or state.held_steps
        or state.autothrottle is not None
    ):
        return "the flight state is not the initial one"
    if not math.isfinite(state.throttle_frac):
        return "the initial throttle is not finite"
    return None


def controller_kind(law: FlightLaw) -> int:
    """The ``kind`` argument of :func:`fly_span` for the law's controller (0 TSMC, 1 baseline)."""
    return _KINDS[law.controller]


def schedule_arrays(schedule: TargetSchedule) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """A schedule as arrays: current (3,), pending times us (m,) and targets (m, 3), has current."""
    current = schedule.current
    has = current is not None
    now = np.array(
        (current.alpha_rad, current.beta_rad, current.phi_rad)
        if current is not None
        else (0.0,) * 3,
        dtype=np.float64,
    )
    times = np.array([t for t, _ in schedule.pending], dtype=np.int64)
    targets = np.array(
        [(g.alpha_rad, g.beta_rad, g.phi_rad) for _, g in schedule.pending], dtype=np.float64
    ).reshape(-1, 3)
    return now, times, targets, has


@numba.njit(cache=True, error_model="numpy")
def observe(
    x: np.ndarray,
    throttle_frac: float,
    t_s: float,
    params: np.ndarray,
    tables: np.ndarray,
    engine: np.ndarray,
) -> np.ndarray:
    """:func:`sitl_plant.dynamics.outputs.compute_outputs` on the packed model (``OUT_*``).

    Parameters
    ----------
    x : numpy.ndarray
        (N_STATES,) packed plant state.
    throttle_frac : float
        Throttle in force, 0..1.
    t_s : float
        Time of the state, s.
    params, tables, engine : numpy.ndarray
        The plant's packed records (``PlantModel.packed``).

    Returns
    -------
    numpy.ndarray
        (N_OUTPUTS,) the outputs ``OUT_*``.
    """
    return plant_out.compute_outputs(
        x, throttle_frac, t_s, unpack_params(params), unpack_tables(tables), unpack_engine(engine)
    )


@numba.njit(cache=True, error_model="numpy")
def advance_observed(
    x: np.ndarray,
    command: np.ndarray,
    t0_s: float,
    dt_s: float,
    n_steps: int,
    t_next_s: float,
    params: np.ndarray,
    tables: np.ndarray,
    engine: np.ndarray,
) -> tuple[np.ndarray, bool, bool, np.ndarray]:
    """The plant's advance and the outputs of the state reached, in one compiled call.

    Parameters
    ----------
    x : numpy.ndarray
        (N_STATES,) packed state at ``t0_s`` (not modified).
    command : numpy.ndarray
        (N_COMMANDS,) command held over the steps (its throttle enters the outputs).
    t0_s, dt_s : float
        Start time and step length, s.
    n_steps : int
        Number of steps.
    t_next_s : float
        Time of the state reached, s, for its outputs (the plant's ``time_us * 1e-6``).
    params, tables, engine : numpy.ndarray
        The plant's packed records (``PlantModel.packed``).

    Returns
    -------
    tuple
        (state reached, inside the tables' alpha/beta range, every state finite, its
        outputs ``OUT_*``; all NaN unless inside and finite).
    """
    y = x.copy()
    out = np.empty(plant_out.N_OUTPUTS)
    work = np.empty((5, y.shape[0]))
    p, tb, en = unpack_params(params), unpack_tables(tables), unpack_engine(engine)
    inside, finite = _advance_observed_into(
        y, out, command, t0_s, dt_s, n_steps, t_next_s, p, tb, en, work
    )
    return y, inside, finite, out


@numba.njit(cache=True, error_model="numpy")
def _advance_observed_into(
    x: np.ndarray,
    y: np.ndarray,
    command: np.ndarray,
    t0_s: float,
    dt_s: float,
    n_steps: int,
    t_next_s: float,
    params: PlantParams,
    tables: AeroTables,
    engine: EngineTables,
    work: np.ndarray,
) -> tuple[bool, bool]:
    """:func:`advance_observed` in place on unpacked records (what :func:`fly_span` calls).

    ``x`` is advanced, ``y`` receives its outputs (all NaN unless inside and finite),
    ``work`` is the integrator's (5, N_STATES) scratch; returns (inside, finite).
    """
    rk4_advance_into(x, command, t0_s, dt_s, n_steps, params, tables, engine, work)
    inside = inside_tables(x)
    finite = True
    for v in x:
        if not math.isfinite(v):
            finite = False
    if inside and finite:
        y[:] = plant_out.compute_outputs(x, command[3], t_next_s, params, tables, engine)
    else:
        y[:] = np.nan
    return inside, finite


@numba.njit(cache=True, error_model="numpy")
def _all_finite(a: np.ndarray) -> bool:
    """``np.isfinite(a).all()`` without the temporary array."""
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _estimate_finite(y: np.ndarray) -> bool:
    """``autopilot.estimation.truth.is_finite`` of the truth estimate of outputs ``y``."""
    for i in (
        plant_out.OUT_ALPHA,
        plant_out.OUT_BETA,
        plant_out.OUT_PHI,
        plant_out.OUT_THETA,
        plant_out.OUT_PSI,
        plant_out.OUT_AIRSPEED,
        plant_out.OUT_QBAR,
        plant_out.OUT_P,
        plant_out.OUT_Q,
        plant_out.OUT_R,
    ):
        if not math.isfinite(y[i]):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _control_input(
    y: np.ndarray, target: np.ndarray, surfaces: np.ndarray, throttle: float
) -> np.ndarray:
    """``controller_input`` of the truth estimate of ``y`` (``layout.IN_*``)."""
    inp = np.empty(ct.N_INPUT)
    inp[0] = y[plant_out.OUT_ALPHA]
    inp[1] = y[plant_out.OUT_BETA]
    inp[2] = y[plant_out.OUT_PHI]
    inp[3] = y[plant_out.OUT_THETA]
    inp[4] = y[plant_out.OUT_PSI]
    inp[5] = y[plant_out.OUT_P]
    inp[6] = y[plant_out.OUT_Q]
    inp[7] = y[plant_out.OUT_R]
    inp[8] = y[plant_out.OUT_AIRSPEED]
    inp[9] = y[plant_out.OUT_QBAR]
    inp[10] = throttle
    inp[11:14] = target
    inp[14:17] = surfaces
    return inp


@numba.njit(cache=True, error_model="numpy")
def fly_span(  # noqa: PLR0913 - the loop's memory, its records and its fixed inputs
    k0: int,
    k1: int,
    kind: int,
    memory: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    records: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    fixed: tuple,
) -> tuple[int, bool, np.ndarray]:
    """Fly frames ``k0`` .. ``k1 - 1`` (or up to the one after which the plant diverged).

    Parameters
    ----------
    k0, k1 : int
        The span of frames.
    kind : int
        The controller: 0 TSMC, 1 baseline (:func:`controller_kind`).
    memory : tuple
        The loop's memory, updated in place: plant state x (N_STATES,), its outputs y
        (N_OUTPUTS,), onboard (N_ONBOARD,) surfaces rad, held and reported throttle, counters
        (N_COUNTERS,) int64, the target in force (3,) rad, the controller state (its
        length; any array until engaged).
    records : tuple
        (n, 10) truth, (n, 3) target, (n, 3) command, (n, 3) plant surfaces and
        (n, N_OUTPUT) diagnostics, row ``k`` written for frame ``k``.
    fixed : tuple
        ((params, tables, engine) of the plant, (gains, model, morelli, actuator,
        dt_s) of the law, (pending times us (m,), pending targets (m, 3)), (plant step
        s, plant steps per frame, frame us)).

    Returns
    -------
    tuple
        (last frame flown, whether the plant left the envelope or went non-finite after
        it, the controller state after it).
    """
    # The arrays the caller holds for the whole call and this loop never rebinds are read
    # through borrowed views (simlink.borrowed): no atomic reference counts on the views,
    # record fields and arguments of every frame (the derivative reads the plant's tables
    # sixteen times a frame). The controller's state is rebound each frame to the array
    # its step returns, and stays owned.
    x, y, onboard, counters, target, ctrl = memory
    x, y, onboard, counters = borrowed(x), borrowed(y), borrowed(onboard), borrowed(counters)
    target = borrowed(target)
    rec_truth, rec_target, rec_command = (
        borrowed(records[0]),
        borrowed(records[1]),
        borrowed(records[2]),
    )
    rec_surface, rec_diag = borrowed(records[3]), borrowed(records[4])
    plant, law, pending, timing = fixed
    params, tables, engine = (
        unpack_params(borrowed(plant[0])),
        unpack_tables(borrowed(plant[1])),
        unpack_engine(borrowed(plant[2])),
    )
    actuator, dt_s = law[3], law[4]
    pending_us, pending_targets = pending
    step_s, n_sub, frame_us = timing
    command = np.empty(4)
    work = np.empty((5, x.shape[0]))  # the integrator's scratch, reused every frame
    k = k0
    diverged = False
    for k in range(k0, k1):
        time_us = counters[C_TIME_US]
        surfaces = x[_SURF0:_SURF1]  # a view: read before x is advanced
        if counters[C_ENGAGED] == 0 and _all_finite(surfaces):
            onboard[O_SURFACES : O_SURFACES + 3] = surfaces  # follow_actuators: bumpless
            if math.isfinite(onboard[O_REPORTED]):
                onboard[O_THROTTLE] = onboard[O_REPORTED]
        j = counters[C_NEXT_TARGET]  # target_at
        while j < pending_us.shape[0] and pending_us[j] <= time_us:
            target[:] = pending_targets[j]
            counters[C_HAS_TARGET] = 1
            j += 1
        counters[C_NEXT_TARGET] = j
        healthy = _estimate_finite(y)
        if counters[C_HAS_TARGET] == 0:
            target[0] = y[plant_out.OUT_ALPHA] if healthy else 0.0
            target[1] = 0.0
            target[2] = 0.0
        throttle = onboard[O_THROTTLE]
        held_surfaces = onboard[O_SURFACES : O_SURFACES + 3].copy()
        if not healthy:
            out = np.full(ct.N_OUTPUT, np.nan)
            out[_CMD0:_CMD1] = held_surfaces
            out[_VALID] = 0.0
        else:
            inp = _control_input(y, target, held_surfaces, throttle)
            init = counters[C_ENGAGED] == 0 or counters[C_HELD] > 1
            ctrl, out = controller_step(kind, ctrl, inp, init, law)
            counters[C_ENGAGED] = 1
            if counters[C_HAS_TARGET] == 0:
                counters[C_HAS_TARGET] = 1  # the hold target is adopted
        if counters[C_ENGAGED] == 0 or out[_VALID] > 0.5:
            counters[C_HELD] = 0
        else:
            counters[C_HELD] += 1
        cmd_rad = out[_CMD0:_CMD1]
        if not (_all_finite(cmd_rad) and math.isfinite(throttle)):
            cmd_rad = held_surfaces
        onboard[O_SURFACES : O_SURFACES + 3] = actuator_kernel(
            held_surfaces, cmd_rad, dt_s, actuator
        )
        rec_truth[k] = y[_TRUTH0:_TRUTH1]
        rec_target[k] = target
        rec_command[k] = cmd_rad
        rec_surface[k] = surfaces
        rec_diag[k] = out
        command[0:3] = cmd_rad
        command[3] = throttle
        onboard[O_REPORTED] = throttle
        counters[C_TIME_US] = time_us + frame_us
        inside, finite = _advance_observed_into(
            x,
            y,
            command,
            k * dt_s,
            step_s,
            n_sub,
            counters[C_TIME_US] * 1e-6,
            params,
            tables,
            engine,
            work,
        )
        if not (inside and finite):
            diverged = True
            break
    return k, diverged, ctrl
