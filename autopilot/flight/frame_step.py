"""One frame of the flight computer, compiled: the only home of every step decision.

:func:`step_frame` is what the flight computer does with a sensor frame, read top to
bottom as the flight code: before the controller engages the onboard actuator model
follows the actuators' reported positions (:func:`follow_actuators`); the schedule's due
targets come into force (:func:`advance_schedule`); the estimator turns the frame into the
estimate (:func:`estimate_frame`: the EKF's ``frame_kernel``, or an estimate given whole:
the truth on truth feedback, the filter's start); the target flown is a failsafe's
override, the schedule's, or the estimated angle of attack held with wings level
(:func:`target_flown`); the controller engages, steps, holds or re-engages
(:func:`control`); the autothrottle holds the airspeed (:func:`hold_speed`); a command that
is not finite never leaves (:func:`guard_command`); the onboard actuator model follows the
command. Every runner calls it: the flight-computer process for every frame it flies (in
lockstep and real time, signed or not), log replay, and the in-process loops of
``gcs_tools``. What Python keeps are events: ground-station requests, parameter changes,
the filter's start, the failsafe decisions taken on the wall clock (their outcome enters as
the frame's ``override``).

Its state travels in record arrays (one record each, ``numpy.recarray`` of shape (1,)),
with their fields named here: :func:`memory_dtype` (the estimator's, the controller's,
the actuator model's and the autothrottle's memory), :data:`SCHEDULE` (the target in force
and those waiting), :data:`FRAME` (the frame's inputs), :data:`LAW` (the flight law) and
:data:`STEP` (what the step produced). With ``NUMBA_DISABLE_JIT=1`` the same source runs as
Python, the readable reference (``tests/autopilot/flight/test_frame_step.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control import layout as ct
from autopilot.control.actuator_model import actuator_kernel
from autopilot.control.autothrottle import autothrottle_kernel, clip_throttle
from autopilot.estimation import layout as el
from autopilot.estimation.ekf import FilterState, frame_kernel
from autopilot.flight.targets import MAX_PENDING_TARGETS
from simlink.borrowed import borrowed

TSMC, BASELINE = 0, 1  #: ``LAW.kind``
EKF, GIVEN = 0, 1  #: ``LAW.estimator``: the EKF, or every frame's estimate given (truth)

_CMD0, _CMD1, _VALID = ct.OUT_CMD.start, ct.OUT_CMD.stop, ct.OUT_VALID.start
_EST_RATES = el.EST_RATES.start
_REJECTED = (el.ST_REJECTED_GATE, el.ST_REJECTED_NONFINITE, el.ST_REJECTED_STALE)
N_ACTUATOR = 7  #: ``ActuatorModelParams.packed``: bandwidth, 3 position, 3 rate limits


def memory_dtype(history_length: int) -> np.dtype:
    """The flight memory's record: what the flight computer keeps between frames.

    Parameters
    ----------
    history_length : int
        Rows of the EKF's GPS-delay history (``EkfParams.history_length``).

    Returns
    -------
    numpy.dtype
        Fields: the EKF's state (``ekf_time_us``, ``nominal``, ``covariance``,
        ``last_imu``, ``history``, ``air``, ``gps_aligned``, ``rejections`` per source,
        ``initialised``), the last estimate flown (``last_estimate``), the controller's
        (``engaged``, ``controller``, ``held_steps``), the onboard actuator model's
        (``surfaces_rad``, ``throttle_frac``) and the autothrottle's (``speed_engaged``,
        ``speed_integral_frac``, ``speed_engaged_airspeed_m_s``).
    """
    return np.dtype(
        [
            ("ekf_time_us", np.int64),
            ("nominal", np.float64, (el.N_NOMINAL,)),
            ("covariance", np.float64, (el.N_ERROR, el.N_ERROR)),
            ("last_imu", np.float64, (6,)),
            ("history", np.float64, (history_length, el.N_HIST_COLS)),
            ("air", np.float64, (2,)),
            ("gps_aligned", np.bool_),
            ("initialised", np.bool_),
            ("rejections", np.int64, (el.N_SOURCES,)),
            ("last_estimate", np.float64, (el.N_EST,)),
            ("engaged", np.bool_),
            ("controller", np.float64, (ct.N_STATE_TSMC,)),
            ("held_steps", np.int64),
            ("surfaces_rad", np.float64, (3,)),
            ("throttle_frac", np.float64),
            ("speed_engaged", np.bool_),
            ("speed_integral_frac", np.float64),
            ("speed_engaged_airspeed_m_s", np.float64),
        ],
        align=True,
    )


#: The target in force and those waiting: entries ``next_pending .. n_pending - 1`` of
#: ``pending_us`` (effective time, us, sorted) and ``pending_rad`` (alpha, beta, phi, rad).
SCHEDULE = np.dtype(
    [
        ("target_rad", np.float64, (3,)),
        ("has_target", np.bool_),
        ("next_pending", np.int64),
        ("n_pending", np.int64),
        ("pending_us", np.int64, (MAX_PENDING_TARGETS,)),
        ("pending_rad", np.float64, (MAX_PENDING_TARGETS, 3)),
    ],
    align=True,
)

#: One frame's inputs: the sensor frame as the EKF's measurement vector (``meas``,
#: ``present``, layouts ``MZ_*`` and ``Source``), the actuators' last reported positions
#: (elevator, aileron, rudder rad, throttle; NaN: none), the estimate when it is given
#: whole (``estimate_given``: the truth, or the filter's start; layout ``EST_*``), and a
#: failsafe's target flown instead of the schedule's (``has_override``).
FRAME = np.dtype(
    [
        ("time_us", np.int64),
        ("meas", np.float64, (el.N_MEAS,)),
        ("present", np.float64, (el.N_SOURCES,)),
        ("reported", np.float64, (4,)),
        ("estimate_given", np.bool_),
        ("given", np.float64, (el.N_EST,)),
        ("given_variance", np.float64, (el.N_EST,)),
        ("given_healthy", np.bool_),
        ("has_override", np.bool_),
        ("override_rad", np.float64, (3,)),
    ],
    align=True,
)

#: The flight law: controller (``kind``), its packed gains, the onboard models, the control
#: step, the estimator (``EKF`` with its packed parameters, or ``GIVEN``) and the
#: autothrottle (``speed_hold``, gains, the ground station's airspeed target or NaN).
LAW = np.dtype(
    [
        ("kind", np.int64),
        ("dt_s", np.float64),
        ("gains", np.float64, (ct.N_GAINS,)),
        ("model", np.float64, (ct.N_MODEL,)),
        ("morelli", np.float64, (19, 10)),
        ("actuator", np.float64, (N_ACTUATOR,)),
        ("estimator", np.int64),
        ("ekf_params", np.float64, (el.N_PARAMS,)),
        ("gyro_density2", np.float64),
        ("speed_hold", np.bool_),
        ("speed_kp_per_m_s", np.float64),
        ("speed_ki_per_m", np.float64),
        ("speed_target_m_s", np.float64),
    ],
    align=True,
)

#: What one step produced: the command (rad, and the throttle), the target flown, the
#: estimate the controller flew on (layout ``EST_*``), the controller's outputs (layout
#: ``OUT_*``) and the estimator's diagnostics of the frame.
STEP = np.dtype(
    [
        ("command_rad", np.float64, (3,)),
        ("throttle_frac", np.float64),
        ("target_rad", np.float64, (3,)),
        ("estimate", np.float64, (el.N_EST,)),
        ("variance", np.float64, (el.N_EST,)),
        ("healthy", np.bool_),
        ("diagnostics", np.float64, (ct.N_OUTPUT,)),
        ("innovations", np.float64, (el.N_INNOV,)),
        ("nis", np.float64, (el.N_SOURCES,)),
        ("status", np.int64, (el.N_SOURCES,)),
        ("rejected", np.bool_),
    ],
    align=True,
)


def new_record(dtype: np.dtype) -> np.recarray:
    """A zeroed record of ``dtype``: a ``numpy.recarray`` of shape (1,).

    Parameters
    ----------
    dtype : numpy.dtype
        One of this module's record types.

    Returns
    -------
    numpy.recarray
        Its fields read and written as attributes, in Python and in compiled code.
    """
    return np.zeros(1, dtype=dtype).view(np.recarray)


@numba.njit(cache=True, error_model="numpy")
def controller_input(
    est: np.ndarray, throttle: float, target: np.ndarray, surfaces: np.ndarray
) -> np.ndarray:
    """The controller's input (record ``ControlInput``) from an estimate vector.

    Parameters
    ----------
    est : numpy.ndarray
        (N_EST,) the estimate: angles, rates, airspeed, altitude, qbar (layout ``EST_*``).
    throttle : float
        The throttle held, 0..1.
    target : numpy.ndarray
        (3,) alpha, beta, phi targets, rad.
    surfaces : numpy.ndarray
        (3,) the onboard actuator model's deflections, rad.

    Returns
    -------
    numpy.ndarray
        (N_INPUT,) layout ``IN_*``.
    """
    inp = np.empty(ct.N_INPUT)
    inp[0:5] = est[0:5]
    inp[5:8] = est[_EST_RATES : _EST_RATES + 3]
    inp[8] = est[el.EST_AIRSPEED]
    inp[9] = est[el.EST_QBAR]
    inp[10] = throttle
    inp[11:14] = target
    inp[14:17] = surfaces
    return inp


@numba.njit(cache=True, error_model="numpy")
def _all_finite(a: np.ndarray) -> bool:
    """``np.isfinite(a).all()`` without the temporary array."""
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@numba.njit(cache=True, error_model="numpy")
def follow_actuators(m: np.record, reported: np.ndarray) -> None:
    """Until the controller engages, the actuators' reported positions (bumpless).

    The onboard actuator model starts from the surfaces the plant reports and the
    attitude loop holds the throttle it reports (the trim's), so engaging causes no jump.
    Once engaged, or without a finite report, nothing changes.

    Parameters
    ----------
    m : numpy.record
        The flight memory (``memory_dtype``), written.
    reported : numpy.ndarray
        (4,) reported elevator, aileron, rudder (rad) and throttle; NaN: none.
    """
    if m.engaged or not _all_finite(reported[0:3]):
        return
    m.surfaces_rad[:] = reported[0:3]
    if math.isfinite(reported[3]):
        m.throttle_frac = reported[3]
    m.held_steps = 0
    m.speed_engaged = False


@numba.njit(cache=True, error_model="numpy")
def advance_schedule(s: np.record, time_us: int) -> None:
    """Every pending target due at ``time_us`` comes into force (the last one stays).

    Parameters
    ----------
    s : numpy.record
        The schedule (:data:`SCHEDULE`), written.
    time_us : int
        The frame's time, us.
    """
    j = s.next_pending
    while j < s.n_pending and s.pending_us[j] <= time_us:
        s.target_rad[:] = s.pending_rad[j]
        s.has_target = True
        j += 1
    s.next_pending = j


@numba.njit(cache=True, error_model="numpy")
def _given_finite(est: np.ndarray) -> bool:
    """Whether every value the controller reads from an estimate vector is finite."""
    for i in (el.EST_ALPHA, el.EST_BETA, el.EST_PHI, el.EST_THETA, el.EST_PSI):
        if not math.isfinite(est[i]):
            return False
    if not (math.isfinite(est[el.EST_AIRSPEED]) and math.isfinite(est[el.EST_QBAR])):
        return False
    return _all_finite(est[_EST_RATES : _EST_RATES + 3])


@numba.njit(cache=True, error_model="numpy")
def _no_aiding(o: np.record) -> None:
    """Diagnostics with every aiding source absent."""
    o.innovations[:] = np.nan
    o.nis[:] = np.nan
    o.status[:] = el.ST_ABSENT
    o.rejected = False


@numba.njit(cache=True, error_model="numpy")
def estimate_frame(m: np.record, f: np.record, law: np.record, o: np.record) -> None:
    """The estimate of this frame: the EKF's, or the one given whole.

    Parameters
    ----------
    m : numpy.record
        The flight memory; the EKF's state is advanced (not for a given estimate).
    f : numpy.record
        The frame (:data:`FRAME`).
    law : numpy.record
        The flight law (:data:`LAW`).
    o : numpy.record
        The step's output (:data:`STEP`): ``estimate``, ``variance``, ``healthy`` and the
        diagnostics are written.
    """
    if f.estimate_given:
        # Truth feedback, or the filter's start: unhealthy if a value read is not finite.
        o.estimate[:] = f.given
        o.variance[:] = f.given_variance
        o.healthy = f.given_healthy and _given_finite(f.given)
        _no_aiding(o)
        return
    t = f.time_us
    dt_s = max(t - m.ekf_time_us, 0) * 1e-6
    gyro_var = law.gyro_density2 / dt_s if dt_s > 0 else 0.0
    before = FilterState(
        borrowed(m.nominal), borrowed(m.covariance), borrowed(m.last_imu),
        borrowed(m.history), borrowed(m.air), m.gps_aligned,
    )  # fmt: skip
    r = frame_kernel(
        before, borrowed(f.meas), borrowed(f.present), float(t), dt_s,
        borrowed(law.ekf_params), gyro_var,
    )  # fmt: skip
    after, fused = r.fused.state, r.fused
    m.ekf_time_us = t
    m.nominal[:] = after.nominal
    m.covariance[:] = after.covariance
    m.last_imu[:] = after.last_imu
    m.history[:] = after.history
    m.air[:] = after.air
    m.gps_aligned = after.gps_aligned
    if r.rejected:
        for src in range(el.N_SOURCES):
            code = fused.status[src]
            if code == _REJECTED[0] or code == _REJECTED[1] or code == _REJECTED[2]:
                m.rejections[src] += 1
    o.estimate[:] = r.estimate
    o.variance[:] = r.variance
    o.healthy = r.healthy
    o.innovations[:] = fused.innovations
    o.nis[:] = fused.nis
    o.status[:] = fused.status
    o.rejected = r.rejected


@numba.njit(cache=True, error_model="numpy")
def target_flown(s: np.record, f: np.record, o: np.record) -> None:
    """The target of this frame into ``o.target_rad``.

    A failsafe's override if there is one, else the schedule's target in force, else
    (before any target) the estimated angle of attack held with wings level and no
    sideslip (zero while the estimate is unhealthy).

    Parameters
    ----------
    s : numpy.record
        The schedule, after :func:`advance_schedule`.
    f : numpy.record
        The frame (its override).
    o : numpy.record
        The step's output, with the estimate written.
    """
    if f.has_override:
        o.target_rad[:] = f.override_rad
    elif s.has_target:
        o.target_rad[:] = s.target_rad
    else:
        o.target_rad[0] = o.estimate[el.EST_ALPHA] if o.healthy else 0.0
        o.target_rad[1] = 0.0
        o.target_rad[2] = 0.0


@numba.njit(cache=True, error_model="numpy")
def _controller_step(
    law: np.record, ctrl: np.ndarray, inp: np.ndarray, init: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The law's controller (re-)engaged from ``inp`` if ``init``, then stepped."""
    gains, model = borrowed(law.gains), borrowed(law.model)
    morelli, dt_s = borrowed(law.morelli), law.dt_s
    if law.kind == TSMC:
        if init:
            ctrl = attitude_controller.initial_state_kernel(inp, gains, model, morelli)
        return attitude_controller.tsmc_step_kernel(ctrl, inp, dt_s, gains, model, morelli)
    if init:
        ctrl = baseline_backstepping.initial_state_kernel(inp, gains, model, morelli)
    return baseline_backstepping.baseline_step_kernel(ctrl, inp, dt_s, gains, model, morelli)


@numba.njit(cache=True, error_model="numpy")
def control(m: np.record, law: np.record, o: np.record) -> None:
    """Engage, step, hold or re-engage the controller; its outputs into ``o.diagnostics``.

    Until the estimate is healthy the controller is not engaged and the surfaces hold.
    While the estimate is unhealthy or the controller's step is invalid, the command holds
    on the onboard surfaces and the controller's state is not advanced; after such a hold
    of more than one step the controller re-engages bumplessly from the current input, as
    at first engagement, instead of flying on with its stale state (the observers, the
    NTD and e2_prev would resume from a gap of unknown size).

    Parameters
    ----------
    m : numpy.record
        The flight memory: ``engaged``, ``controller`` and ``held_steps`` are advanced.
    law : numpy.record
        The flight law.
    o : numpy.record
        The step's output, with the estimate and the target written.
    """
    if not o.healthy:
        o.diagnostics[:] = np.nan
        o.diagnostics[_CMD0:_CMD1] = m.surfaces_rad
        o.diagnostics[_VALID] = 0.0
    else:
        inp = controller_input(
            borrowed(o.estimate), m.throttle_frac, borrowed(o.target_rad), m.surfaces_rad
        )
        init = not m.engaged or m.held_steps > 1
        ctrl, out = _controller_step(law, borrowed(m.controller), inp, init)
        m.controller[:] = ctrl
        m.engaged = True
        o.diagnostics[:] = out
    if not m.engaged or o.diagnostics[_VALID] > 0.5:
        m.held_steps = 0
    else:
        m.held_steps += 1


@numba.njit(cache=True, error_model="numpy")
def hold_speed(m: np.record, law: np.record, airspeed_m_s: float) -> None:
    """The autothrottle: the airspeed held through the throttle, a PI law in 0..1.

    It engages with the controller, bumplessly: the integral is the throttle flown and the
    target, unless the ground station set one, is the airspeed flown; then each step is
    ``autopilot.control.autothrottle.autothrottle_kernel`` (the law, its anti-windup and
    gains; ``benchmarks/studies/autothrottle_gains.py`` for their margins).

    Parameters
    ----------
    m : numpy.record
        The flight memory: the autothrottle's state and ``throttle_frac`` are advanced.
    law : numpy.record
        The flight law (``speed_*``).
    airspeed_m_s : float
        The estimated airspeed, m/s.
    """
    if not m.speed_engaged:
        m.speed_engaged = True
        m.speed_integral_frac = clip_throttle(m.throttle_frac)
        m.speed_engaged_airspeed_m_s = airspeed_m_s
    integral, throttle = autothrottle_kernel(
        m.speed_integral_frac, m.speed_engaged_airspeed_m_s, law.speed_target_m_s,
        airspeed_m_s, law.speed_kp_per_m_s, law.speed_ki_per_m, law.dt_s,
    )  # fmt: skip
    m.speed_integral_frac = integral
    m.throttle_frac = throttle


@numba.njit(cache=True, error_model="numpy")
def guard_command(m: np.record, o: np.record) -> None:
    """The command into ``o``: the controller's, or the onboard surfaces held if not finite.

    Parameters
    ----------
    m : numpy.record
        The flight memory (the surfaces before this step, the throttle flown).
    o : numpy.record
        The step's output: ``command_rad`` and ``throttle_frac`` are written.
    """
    o.command_rad[:] = o.diagnostics[_CMD0:_CMD1]
    if not (_all_finite(o.command_rad) and math.isfinite(m.throttle_frac)):
        o.command_rad[:] = m.surfaces_rad  # never a NaN on a surface: hold
    o.throttle_frac = m.throttle_frac


@numba.njit(cache=True, error_model="numpy")
def step_frame(
    memory: np.ndarray, schedule: np.ndarray, frame: np.ndarray, law: np.ndarray, out: np.ndarray
) -> None:
    """Fly one sensor frame: estimate, target, control, command (module docstring).

    Parameters
    ----------
    memory : numpy.ndarray
        (1,) flight memory record (:func:`memory_dtype`), advanced in place.
    schedule : numpy.ndarray
        (1,) :data:`SCHEDULE` record, advanced in place (due targets, the hold target
        adopted when none was given).
    frame : numpy.ndarray
        (1,) :data:`FRAME` record: this frame's inputs (not written).
    law : numpy.ndarray
        (1,) :data:`LAW` record (not written).
    out : numpy.ndarray
        (1,) :data:`STEP` record, written.
    """
    m, s, f, lw, o = memory[0], schedule[0], frame[0], law[0], out[0]
    follow_actuators(m, f.reported)
    advance_schedule(s, f.time_us)
    estimate_frame(m, f, lw, o)
    target_flown(s, f, o)
    control(m, lw, o)
    if lw.speed_hold and m.engaged and o.healthy:
        hold_speed(m, lw, o.estimate[el.EST_AIRSPEED])
    guard_command(m, o)
    m.surfaces_rad[:] = actuator_kernel(
        m.surfaces_rad, borrowed(o.command_rad), lw.dt_s, borrowed(lw.actuator)
    )
    m.last_estimate[:] = o.estimate
    if not f.has_override and not s.has_target and o.healthy:
        s.target_rad[:] = o.target_rad  # the hold target is adopted
        s.has_target = True
