"""The flight computer's frame as a pure function of its inputs, around the compiled step.

:func:`autopilot.flight.frame_step.step_frame` takes every step decision (the actuators
followed, the target in force, the estimate, engagement, holds, the autothrottle, the
finite-command guard, the onboard actuator model). This module is its typed face for
callers that hold the flight as values (log replay, the tests, the in-process loops):
:class:`FlightLaw` and :class:`FlightState` carry the kernel's records, and
:func:`fly_frame` and :func:`flight_step` copy the state, apply the events the kernel does
not take (a parameter change retunes the observers, :func:`retune_state`; the filter
starts from the first frames, ``autopilot.estimation.initialisation``) and call it once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autopilot.control import layout
from autopilot.control.autothrottle import AutothrottleParams, AutothrottleState
from autopilot.control.disturbance_observer import retune_observers
from autopilot.estimation import ekf, truth
from autopilot.estimation import layout as el
from autopilot.estimation.initialisation import (
    initial_state,
    merge_pending,
    missing_for_initialisation,
    uninitialised_state,
)
from autopilot.estimation.packing import pack_frame
from autopilot.flight import frame_step as fs
from autopilot.flight.targets import TargetSchedule
from autopilot.messages import (
    AttitudeTarget,
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    StateEstimate,
    SurfaceCommand,
    VaneSample,
)

FloatArray = layout.FloatArray
CONTROLLERS = ("tsmc", "baseline")
#: GPS-delay rows of a flight memory on truth feedback (no filter: the default config's)
TRUTH_HISTORY_LENGTH = 64


@dataclass(frozen=True, slots=True)
class FlightLaw:
    """Everything fixed for a flight: which controller, its gains, the onboard models."""

    controller: str  #: "tsmc" or "baseline"
    gains: FloatArray  #: (N_GAINS,) packed gains of that controller
    model: FloatArray  #: (N_MODEL,) packed onboard model parameters
    morelli: FloatArray  #: (19, 10) Morelli 1998 coefficients of the onboard model
    actuator: FloatArray  #: packed onboard actuator model (bandwidth, limits)
    dt_s: float  #: control step, s
    #: EKF noise, gates and constants; or TruthFeedback: each frame is the true state
    #: (a StateEstimate), passed to the controller without a filter (the design loop)
    estimator: ekf.EkfParams | truth.TruthFeedback
    #: airspeed held through the throttle (``autopilot.control.autothrottle``); None: the
    #: throttle holds the value it engaged at (the reported trim throttle)
    autothrottle: AutothrottleParams | None = None
    #: (1,) the kernel's ``frame_step.LAW`` record of the fields above
    record: np.recarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ValueError(f"controller must be one of {CONTROLLERS}, got {self.controller!r}")
        r = fs.new_record(fs.LAW)
        r.kind = fs.TSMC if self.controller == "tsmc" else fs.BASELINE
        r.dt_s = self.dt_s
        r[0].gains, r[0].model, r[0].morelli = self.gains, self.model, self.morelli
        r[0].actuator = self.actuator
        if isinstance(self.estimator, ekf.EkfParams):
            r.estimator = fs.EKF
            r[0].ekf_params = self.estimator.packed
            r.gyro_density2 = self.estimator.gyro_noise_density_rad_s_rt_hz**2
        else:
            r.estimator = fs.GIVEN
        speed = self.autothrottle
        r.speed_hold = speed is not None
        if speed is not None:
            r.speed_kp_per_m_s, r.speed_ki_per_m = speed.kp_per_m_s, speed.ki_per_m
            target = speed.airspeed_target_m_s
            r.speed_target_m_s = math.nan if target is None else target
        r.flags.writeable = False
        object.__setattr__(self, "record", r)

    @property
    def history_length(self) -> int:
        """Rows of the flight memory's GPS-delay history."""
        if isinstance(self.estimator, ekf.EkfParams):
            return self.estimator.history_length
        return TRUTH_HISTORY_LENGTH


@dataclass(frozen=True, slots=True)
class FlightState:
    """The flight computer's memory between frames: the kernel's record, and two events'.

    The record is never written once it is in a :class:`FlightState`: a step copies it.
    """

    memory: np.recarray  #: (1,) ``frame_step.memory_dtype`` record
    #: the law's packed gains the controller was last stepped with (None: not engaged); a
    #: different ``law.gains`` at the next step is a parameter change
    controller_gains: FloatArray | None = None
    #: newest sample of each kind while the EKF waits to start (None once started)
    ekf_pending: SensorFrame | None = None
    filtered: bool = True  #: False on truth feedback: the record holds no filter state

    @classmethod
    def start(
        cls,
        estimator: ekf.EkfState | None,
        surfaces_rad: FloatArray,
        throttle_frac: float,
        history_length: int = TRUTH_HISTORY_LENGTH,
    ) -> FlightState:
        """A flight not yet engaged, from an EKF state (None on truth feedback).

        Parameters
        ----------
        estimator : EkfState or None
            The filter's state to start from (initialised or not); None: truth feedback.
        surfaces_rad : FloatArray
            (3,) the onboard actuator model's deflections, rad.
        throttle_frac : float
            The throttle held, 0..1.
        history_length : int
            GPS-delay rows on truth feedback (the EKF's state gives its own).

        Returns
        -------
        FlightState
            The controller not engaged.
        """
        rows = history_length if estimator is None else estimator.history.shape[0]
        memory = fs.new_record(fs.memory_dtype(rows))
        memory.last_estimate[0] = np.nan
        if estimator is not None:
            write_ekf_state(memory, estimator)
        memory[0].surfaces_rad = surfaces_rad
        memory.throttle_frac = throttle_frac
        if estimator is None:
            return cls(memory, None, None, False)
        return cls(memory, None, estimator.pending)

    @property
    def estimator(self) -> ekf.EkfState | None:
        """The EKF's state (a copy); None on truth feedback."""
        if not self.filtered:
            return None
        m = self.memory[0]
        return ekf.EkfState(
            time_us=int(m.ekf_time_us),
            nominal=m.nominal.copy(),
            covariance=m.covariance.copy(),
            last_imu=m.last_imu.copy(),
            omega_b_rad_s=m.last_estimate[el.EST_RATES].copy(),
            air=m.air.copy(),
            history=m.history.copy(),
            rejections=ekf.RejectionCounts(*(int(c) for c in m.rejections)),
            initialised=bool(m.initialised),
            gps_aligned=bool(m.gps_aligned),
            pending=self.ekf_pending,
        )

    @property
    def rejections(self) -> ekf.RejectionCounts:
        """Samples the estimator has rejected so far, per source."""
        return ekf.RejectionCounts(*(int(c) for c in self.memory[0].rejections))

    @property
    def controller(self) -> FloatArray | None:
        """The controller's state vector (a copy); None until engaged."""
        m = self.memory[0]
        return m.controller.copy() if m.engaged else None

    @property
    def surfaces_rad(self) -> FloatArray:
        """(3,) the onboard actuator model's deflections, rad (a copy)."""
        return np.array(self.memory[0].surfaces_rad)

    @property
    def throttle_frac(self) -> float:
        """The throttle held by the attitude loop, 0..1."""
        return float(self.memory[0].throttle_frac)

    @property
    def held_steps(self) -> int:
        """Consecutive steps the engaged controller held the command."""
        return int(self.memory[0].held_steps)

    @property
    def autothrottle(self) -> AutothrottleState | None:
        """The autothrottle's memory; None while it is off or not engaged."""
        m = self.memory[0]
        if not m.speed_engaged:
            return None
        return AutothrottleState(float(m.speed_integral_frac), float(m.speed_engaged_airspeed_m_s))

    def replace(self, **fields: float | FloatArray) -> FlightState:
        """A copy with memory fields changed (``surfaces_rad``, ``throttle_frac``, ...).

        Parameters
        ----------
        **fields : float or FloatArray
            Field names of ``frame_step.memory_dtype`` and their values.

        Returns
        -------
        FlightState
            A copy with those fields set.
        """
        memory = self.memory.copy()
        for name, value in fields.items():
            memory[name][0] = value
        return FlightState(memory, self.controller_gains, self.ekf_pending, self.filtered)


def write_ekf_state(memory: np.recarray, state: ekf.EkfState) -> None:
    """Put an EKF state into a flight memory record (the filter's start, a known state).

    Parameters
    ----------
    memory : numpy.recarray
        (1,) flight memory, written.
    state : EkfState
        The filter's state.
    """
    m = memory[0]
    m.ekf_time_us = state.time_us
    m.nominal, m.covariance, m.last_imu = state.nominal, state.covariance, state.last_imu
    m.history, m.air = state.history, state.air
    m.gps_aligned, m.initialised = state.gps_aligned, state.initialised
    m.rejections = state.rejections.as_tuple()


@dataclass(frozen=True, slots=True)
class FlightOutput:
    """What one step produced, for the surfaces, the ground station and the logs."""

    command: SurfaceCommand  #: surface and throttle command for this frame (finite)
    target: AttitudeTarget  #: the target flown (the hold target if none was given)
    estimate: StateEstimate  #: the EKF's estimate the controller flew on
    #: (N_OUTPUT,) controller outputs; read them by name with ``layout.output_view``
    diagnostics: FloatArray
    estimator: ekf.EkfDiagnostics  #: innovations and rejections of this frame


def output_of(out: np.recarray, time_us: int) -> FlightOutput:
    """The :class:`FlightOutput` of a ``frame_step.STEP`` record.

    Parameters
    ----------
    out : numpy.recarray
        (1,) the step's record.
    time_us : int
        The frame's time, us.

    Returns
    -------
    FlightOutput
        Its values as the typed boundary (copies).
    """
    o = out[0]
    c, t, e = o.command_rad.tolist(), o.target_rad.tolist(), o.estimate.tolist()
    estimate = StateEstimate(
        time_us=time_us,
        alpha_rad=e[el.EST_ALPHA],
        beta_rad=e[el.EST_BETA],
        phi_rad=e[el.EST_PHI],
        theta_rad=e[el.EST_THETA],
        psi_rad=e[el.EST_PSI],
        omega_b_rad_s=np.array(o.estimate[el.EST_RATES]),
        airspeed_m_s=e[el.EST_AIRSPEED],
        altitude_m=e[el.EST_ALTITUDE],
        qbar_pa=e[el.EST_QBAR],
        variance=np.array(o.variance),
        healthy=bool(o.healthy),
    )
    return FlightOutput(
        SurfaceCommand(time_us, c[0], c[1], c[2], float(o.throttle_frac)),
        AttitudeTarget(t[0], t[1], t[2]),
        estimate,
        np.array(o.diagnostics),
        ekf.EkfDiagnostics(np.array(o.innovations), np.array(o.nis), np.array(o.status)),
    )


def retune_state(state: FlightState, law: FlightLaw) -> FlightState:
    """The flight state for flying on with ``law`` after its gains changed (pure).

    A change of an observer's gain scale shifts that observer's state so that its
    disturbance estimate stays where it was at the last control input
    (:func:`autopilot.control.disturbance_observer.retune_observers`); that input's
    x1 = [alpha, beta, phi] and x2 = [p, q, r] are the estimate of the last frame flown.

    Parameters
    ----------
    state : FlightState
        The state after the last step; ``controller_gains`` are the gains it was flown
        with (None: unknown, nothing is shifted).
    law : FlightLaw
        The law about to fly, with the new gains.

    Returns
    -------
    FlightState
        ``state`` itself if the controller is not engaged; else with the observers
        shifted (where a gain scale changed and the last input is finite) and
        ``controller_gains`` set to ``law.gains``.
    """
    if not state.memory[0].engaged:
        return state
    memory = state.memory.copy()
    if state.controller_gains is not None:
        retune_memory(memory, state.controller_gains, law.gains)
    return FlightState(memory, law.gains, state.ekf_pending, state.filtered)


def retune_memory(memory: np.recarray, old_gains: FloatArray, new_gains: FloatArray) -> None:
    """:func:`retune_state` on a flight memory record, in place (the process's event).

    Parameters
    ----------
    memory : numpy.recarray
        (1,) flight memory of an engaged controller, written.
    old_gains, new_gains : FloatArray
        The packed gains flown so far and from now on.
    """
    old, new = layout.gains_view(old_gains), layout.gains_view(new_gains)
    if old.l1 == new.l1 and old.l2 == new.l2:
        return
    m = memory[0]
    last = m.last_estimate
    m.controller = retune_observers(
        np.array(m.controller, dtype=np.float64),
        np.array(last[el.EST_ALPHA : el.EST_PHI + 1], dtype=np.float64),
        np.array(last[el.EST_RATES], dtype=np.float64),
        float(old.l1),
        float(new.l1),
        float(old.l2),
        float(new.l2),
    )


def estimate_vector(estimate: StateEstimate) -> FloatArray:
    """An estimate as the kernels' vector (layout ``EST_*``).

    Parameters
    ----------
    estimate : StateEstimate
        The estimate.

    Returns
    -------
    FloatArray
        (N_EST,) alpha, beta, phi, theta, psi, p, q, r, airspeed, altitude, qbar.
    """
    return np.array(
        (
            estimate.alpha_rad,
            estimate.beta_rad,
            estimate.phi_rad,
            estimate.theta_rad,
            estimate.psi_rad,
            *np.asarray(estimate.omega_b_rad_s, dtype=np.float64).tolist(),
            estimate.airspeed_m_s,
            estimate.altitude_m,
            estimate.qbar_pa,
        ),
        dtype=np.float64,
    )


def give_estimate(f: np.record, estimate: StateEstimate | None) -> None:
    """Hand the kernel the frame's estimate whole (truth, the filter's start; None: waiting).

    Parameters
    ----------
    f : numpy.record
        The frame's ``frame_step.FRAME`` record, written.
    estimate : StateEstimate or None
        The estimate; None while the filter waits to start (unhealthy, NaN).
    """
    f.estimate_given = True
    if estimate is None:  # the filter waits to start: unhealthy, NaN
        f.given, f.given_variance, f.given_healthy = math.nan, math.nan, False
        return
    f.given = estimate_vector(estimate)
    f.given_variance = estimate.variance
    f.given_healthy = estimate.healthy


def samples_of(frame: np.recarray) -> SensorFrame:
    """The samples of a ``frame_step.FRAME`` record's measurement vector (for the start).

    The inverse of ``estimation.packing.pack_frame``: the filter's start takes typed
    samples (``autopilot.estimation.initialisation``).

    Parameters
    ----------
    frame : numpy.recarray
        (1,) the frame record.

    Returns
    -------
    SensorFrame
        Its samples, each stamped with the frame's time (the fix with its own).
    """
    f = frame[0]
    t, z, present = int(f.time_us), f.meas, f.present
    have = [bool(present[s]) for s in range(el.N_SOURCES)]
    gps = None
    if have[el.SRC_GPS]:
        fix_us = t - round(float(z[el.MZ_GPS_AGE]) * 1e6)
        gps = GpsSample(fix_us, z[el.MZ_GPS_P].copy(), z[el.MZ_GPS_V].copy())
    return SensorFrame(
        time_us=t,
        imu=ImuSample(t, z[el.MZ_ACCEL].copy(), z[el.MZ_GYRO].copy()),
        mag=MagSample(t, z[el.MZ_MAG].copy()) if have[el.SRC_MAG] else None,
        baro=(
            BaroSample(t, float(z[el.MZ_BARO_P]), float(z[el.MZ_BARO_T]))
            if have[el.SRC_BARO]
            else None
        ),
        pitot=PitotSample(t, float(z[el.MZ_PITOT])) if have[el.SRC_PITOT] else None,
        vanes=(
            VaneSample(t, float(z[el.MZ_VANES.start]), float(z[el.MZ_VANES.start + 1]))
            if have[el.SRC_VANES]
            else None
        ),
        gps=gps,
    )


def start_filter(
    memory: np.recarray,
    pending: SensorFrame | None,
    frame: SensorFrame,
    params: ekf.EkfParams,
) -> tuple[SensorFrame | None, StateEstimate | None]:
    """The filter's start, an event of the frames before it is initialised (in place).

    The newest sample of each kind is kept until the IMU, magnetometer, baro and either
    GPS or pitot with vanes have been seen in steady flight; then the filter starts from
    them (``autopilot.estimation.initialisation``).

    Parameters
    ----------
    memory : numpy.recarray
        (1,) flight memory of a filter not yet initialised, written.
    pending : SensorFrame or None
        The samples kept so far.
    frame : SensorFrame
        This frame.
    params : EkfParams
        The filter's parameters.

    Returns
    -------
    tuple
        (the samples still kept, None once started; the started filter's estimate at its
        start, None while it waits).
    """
    waiting = merge_pending(pending, frame)
    if missing_for_initialisation(waiting, params):
        memory[0].ekf_time_us = frame.imu.time_us
        return waiting, None
    started = initial_state(waiting, params)
    write_ekf_state(memory, started)
    return None, ekf.estimate_of(started, params)


def _frame_record(
    state: FlightState,
    memory: np.recarray,
    frame: SensorFrame | StateEstimate,
    law: FlightLaw,
) -> tuple[np.recarray, SensorFrame | None]:
    """The kernel's frame record of ``frame``, and the filter's samples still kept."""
    f = fs.new_record(fs.FRAME)
    f.time_us = frame.time_us
    f.reported = math.nan
    pending = None
    if isinstance(law.estimator, truth.TruthFeedback):
        if not isinstance(frame, StateEstimate):
            raise TypeError("truth feedback flies StateEstimate frames")
        give_estimate(f[0], frame)
    elif not isinstance(frame, SensorFrame):
        raise TypeError("the EKF flies SensorFrame frames")
    elif frame.imu.time_us != frame.time_us:
        raise ValueError(
            f"frame at {frame.time_us} us has its IMU sample at {frame.imu.time_us} us"
        )
    elif not memory[0].initialised:
        pending, estimate = start_filter(memory, state.ekf_pending, frame, law.estimator)
        give_estimate(f[0], estimate)
    else:
        f[0].meas, f[0].present = pack_frame(frame)
    return f, pending


def _fly(
    state: FlightState,
    schedule: np.recarray,
    frame: SensorFrame | StateEstimate,
    law: FlightLaw,
    reported: tuple[FloatArray | None, float | None],
    override: AttitudeTarget | None,
) -> tuple[FlightState, FlightOutput]:
    if state.memory[0].engaged and state.controller_gains is not law.gains:
        state = retune_state(state, law)
    memory = state.memory.copy()
    f, pending = _frame_record(state, memory, frame, law)
    positions, throttle = reported
    if positions is not None:
        f[0].reported[0:3] = positions
    if throttle is not None:
        f[0].reported[3] = throttle
    if override is not None:
        f.has_override = True
        f[0].override_rad = (override.alpha_rad, override.beta_rad, override.phi_rad)
    out = fs.new_record(fs.STEP)
    fs.step_frame(memory, schedule, f, law.record, out)
    gains = law.gains if memory[0].engaged else None
    return FlightState(memory, gains, pending, state.filtered), output_of(out, frame.time_us)


def schedule_record(schedule: TargetSchedule) -> np.recarray:
    """The kernel's ``frame_step.SCHEDULE`` record of a target schedule.

    Parameters
    ----------
    schedule : TargetSchedule
        The target in force and those waiting.

    Returns
    -------
    numpy.recarray
        (1,) the record.
    """
    r = fs.new_record(fs.SCHEDULE)
    s = r[0]
    if schedule.current is not None:
        c = schedule.current
        s.has_target = True
        s.target_rad = (c.alpha_rad, c.beta_rad, c.phi_rad)
    n = len(schedule.pending)
    s.n_pending = n
    for j, (time_us, target) in enumerate(schedule.pending):
        s.pending_us[j] = time_us
        s.pending_rad[j] = (target.alpha_rad, target.beta_rad, target.phi_rad)
    return r


def schedule_of(record: np.recarray) -> TargetSchedule:
    """The :class:`TargetSchedule` of a ``frame_step.SCHEDULE`` record.

    Parameters
    ----------
    record : numpy.recarray
        (1,) the record.

    Returns
    -------
    TargetSchedule
        The target in force and those still waiting.
    """
    s = record[0]
    current = AttitudeTarget(*s.target_rad.tolist()) if s.has_target else None
    pending = tuple(
        (int(s.pending_us[j]), AttitudeTarget(*s.pending_rad[j].tolist()))
        for j in range(int(s.next_pending), int(s.n_pending))
    )
    return TargetSchedule(current, pending)


def flight_step(
    state: FlightState,
    frame: SensorFrame | StateEstimate,
    target: AttitudeTarget | None,
    law: FlightLaw,
) -> tuple[FlightState, FlightOutput]:
    """Estimate, control and command for one sensor frame, with the target given.

    Parameters
    ----------
    state : FlightState
        Memory from the previous step.
    frame : SensorFrame or StateEstimate
        The samples of this frame; on truth feedback (``law.estimator`` is a
        :class:`~autopilot.estimation.truth.TruthFeedback`) the true state instead.
    target : AttitudeTarget or None
        The attitude target y_d in force (the shell applies failsafes by choosing it);
        None holds the estimated angle of attack with wings level and no sideslip.
    law : FlightLaw
        Controller, gains and onboard models.

    Returns
    -------
    tuple
        New :class:`FlightState` and this step's :class:`FlightOutput`, as
        :func:`autopilot.flight.frame_step.step_frame` decides them (no actuators
        reported: the surfaces are the state's).
    """
    return _fly(state, schedule_record(TargetSchedule(target)), frame, law, (None, None), None)


def initial_flight_state(estimator: ekf.EkfParams | truth.TruthFeedback) -> FlightState:
    """Before the first frame: EKF waiting to start, surfaces neutral, throttle 0.

    The kernel's ``follow_actuators`` replaces surfaces and throttle with the actuators'
    reported ones until the controller engages.

    Parameters
    ----------
    estimator : EkfParams or TruthFeedback
        The law's estimator: EKF parameters, or truth feedback (no filter state).

    Returns
    -------
    FlightState
        Uninitialised EKF state (none on truth feedback), controller not engaged.
    """
    if isinstance(estimator, truth.TruthFeedback):
        return FlightState.start(None, np.zeros(3), 0.0)
    return FlightState.start(uninitialised_state(estimator), np.zeros(3), 0.0)


def fly_frame(
    state: FlightState,
    schedule: TargetSchedule,
    frame: SensorFrame | StateEstimate,
    law: FlightLaw,
    reported: tuple[FloatArray | None, float | None],
    override: AttitudeTarget | None = None,
) -> tuple[FlightState, TargetSchedule, FlightOutput]:
    """One frame as the flight computer flies it: actuators, target in force, flight step.

    Parameters
    ----------
    state : FlightState
        Memory from the previous frame.
    schedule : TargetSchedule
        Targets in force and waiting.
    frame : SensorFrame or StateEstimate
        This frame's samples (the true state on truth feedback).
    law : FlightLaw
        Controller, gains and onboard models.
    reported : tuple
        The actuators' reported (surfaces rad (3,), throttle) or Nones, for engagement.
    override : AttitudeTarget, optional
        A failsafe target flown instead of the schedule's (wings level) for this frame.
        The schedule is kept and goes on advancing underneath, so when the failsafe ends
        the uploaded mission resumes at the target it has reached by then.

    Returns
    -------
    tuple
        New state, the schedule after this frame (with the hold target adopted when
        none was given), and the step's output.
    """
    record = schedule_record(schedule)
    state, out = _fly(state, record, frame, law, reported, override)
    return state, schedule_of(record), out
