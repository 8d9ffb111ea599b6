"""Failsafe decisions of the flight computer: which target to fly, and what to announce.

Pure bookkeeping on ages the shell measures (wall-clock seconds since the last sensor
frame and since the ground station was last heard; in real time also the age of the frames
and the link's latency). It never touches a socket and reads no clock.

Lockstep: the plant is the clock, so a frame is never stale in simulated time. The shell
still reports the plant's wall-clock silence through the sensor failsafe (its texts,
heartbeat mode and health bits), but every frame clears it before it is flown
(:func:`frame_arrived`), so no pause of either process changes what is flown. The ground
station lives in wall time in both modes; only its own silence counts.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import IntEnum

from autopilot.flight.gcs_messages import Severity, StatusText
from autopilot.messages import AttitudeTarget


class FlightMode(IntEnum):
    """Modes reported in ``F16_CONTROLLER_STATUS.mode`` (same values as the dialect)."""

    NORMAL = 0  #: flying the ground station's target
    HOLD = 1  #: a link is stale: holding the last target (and surfaces, without frames)
    WINGS_LEVEL = 2  #: stale for long: wings level at the trim angle of attack


@dataclass(frozen=True, slots=True)
class FailsafeTimes:
    """When each failsafe acts, s of wall-clock silence."""

    sensor_hold_s: float  #: frames older than this: hold, health bits cleared, > 0
    sensor_wings_level_s: float  #: frames older than this: wings level, > sensor_hold_s
    gcs_hold_s: float  #: ground station silent this long: hold the last target, > 0
    gcs_wings_level_s: float  #: ground station silent this long: wings level, > gcs_hold_s
    frame_age_limit_s: float  #: real time: frames older than this (median, 0.1 s): hold, > 0
    latency_limit_s: float  #: real time: one-way link latency above this: hold, > 0
    late_wings_level_s: float  #: real time: either limit exceeded this long: wings level, > 0


@dataclass(frozen=True, slots=True)
class FailsafeState:
    """What the failsafes have decided so far."""

    sensor_mode: FlightMode = FlightMode.NORMAL  #: decision on sensor-frame age
    gcs_mode: FlightMode = FlightMode.NORMAL  #: decision on ground-station silence
    timing_mode: FlightMode = FlightMode.NORMAL  #: real time: decision on frame age, latency
    late_since_s: float | None = None  #: real time: when the link timing went past a limit

    @property
    def mode(self) -> FlightMode:
        """The strictest of the decisions."""
        return max(self.sensor_mode, self.gcs_mode, self.timing_mode)


@dataclass(frozen=True, slots=True)
class LinkTiming:
    """Real time: how late the plant link is, as the shell measured it."""

    frame_age_s: float  #: median age of the recent frames against the plant's clock, s
    latency_s: float | None  #: one-way latency (half the round trip), s; None: not measured
    now_s: float  #: the shell's clock at the measurement, s (any origin)


def link_mode(age_s: float | None, hold_s: float, wings_level_s: float) -> FlightMode:
    """The mode one link's silence calls for.

    Parameters
    ----------
    age_s : float or None
        Seconds since the link was last heard; ``None`` before the first message.
    hold_s : float
        Silence from which the flight computer holds, s.
    wings_level_s : float
        Silence from which it flies wings level, s (above ``hold_s``).

    Returns
    -------
    FlightMode
        NORMAL below ``hold_s`` (and before the first message), HOLD from ``hold_s``,
        WINGS_LEVEL from ``wings_level_s`` on.
    """
    if age_s is None or age_s < hold_s:
        return FlightMode.NORMAL
    return FlightMode.WINGS_LEVEL if age_s >= wings_level_s else FlightMode.HOLD


def update_failsafe(
    state: FailsafeState, sensor_age_s: float | None, gcs_age_s: float | None, times: FailsafeTimes
) -> tuple[FailsafeState, list[StatusText]]:
    """Decide the modes from the link ages; return the announcements of any change.

    Parameters
    ----------
    state : FailsafeState
        Previous decisions.
    sensor_age_s : float or None
        Seconds since the last new sensor frame; ``None`` before the first.
    gcs_age_s : float or None
        Seconds since the ground station was last heard; ``None`` before the first.
    times : FailsafeTimes
        Thresholds.

    Returns
    -------
    tuple
        New state and the STATUSTEXTs announcing each change, sensor link first.
    """
    sensor = link_mode(sensor_age_s, times.sensor_hold_s, times.sensor_wings_level_s)
    gcs = link_mode(gcs_age_s, times.gcs_hold_s, times.gcs_wings_level_s)
    notes: list[StatusText] = []
    critical, notice = Severity.CRITICAL, Severity.NOTICE
    if sensor != state.sensor_mode:
        if sensor == FlightMode.HOLD:
            notes.append(StatusText(critical, f"sensor frames stale {sensor_age_s:.1f} s: holding"))
        elif sensor == FlightMode.WINGS_LEVEL:
            notes.append(StatusText(critical, "sensor frames lost: wings level at trim alpha"))
        else:
            notes.append(StatusText(notice, "sensor frames back"))
    if gcs != state.gcs_mode:
        if gcs == FlightMode.HOLD:
            notes.append(StatusText(critical, f"GCS silent {gcs_age_s:.1f} s: holding last target"))
        elif gcs == FlightMode.WINGS_LEVEL:
            notes.append(StatusText(critical, "GCS lost: wings level at trim alpha"))
        else:
            notes.append(StatusText(notice, "GCS link back"))
    return replace(state, sensor_mode=sensor, gcs_mode=gcs), notes


def frame_arrived(state: FailsafeState) -> tuple[FailsafeState, list[StatusText]]:
    """Lockstep: a frame has arrived, so the sensor link is fresh in simulated time.

    Parameters
    ----------
    state : FailsafeState
        Previous decisions (the sensor one may be on the plant's wall-clock silence).

    Returns
    -------
    tuple
        The state with the sensor decision NORMAL, and "sensor frames back" if it was not.
    """
    if state.sensor_mode == FlightMode.NORMAL:
        return state, []
    note = StatusText(Severity.NOTICE, "sensor frames back")
    return replace(state, sensor_mode=FlightMode.NORMAL), [note]


def update_link_timing(
    state: FailsafeState, timing: LinkTiming, times: FailsafeTimes
) -> tuple[FailsafeState, list[StatusText]]:
    """Real time: hold while frames are late or the link slow, wings level if it lasts.

    Parameters
    ----------
    state : FailsafeState
        Previous decisions.
    timing : LinkTiming
        Frame age, latency and the time of the measurement.
    times : FailsafeTimes
        Limits (``frame_age_limit_s``, ``latency_limit_s``, ``late_wings_level_s``).

    Returns
    -------
    tuple
        New state and the STATUSTEXTs announcing a change: past a limit (which, by how
        much; WARNING), wings level (CRITICAL), back within the limits (NOTICE).
    """
    reasons = []
    if timing.frame_age_s > times.frame_age_limit_s:
        reasons.append(
            f"frame age {timing.frame_age_s * 1e3:.0f} ms > {times.frame_age_limit_s * 1e3:.0f} ms"
        )
    if timing.latency_s is not None and timing.latency_s > times.latency_limit_s:
        reasons.append(
            f"link latency {timing.latency_s * 1e3:.0f} ms > {times.latency_limit_s * 1e3:.0f} ms"
        )
    if not reasons:
        if state.timing_mode == FlightMode.NORMAL:
            return state, []
        back = StatusText(Severity.NOTICE, "link timing back within limits")
        return replace(state, timing_mode=FlightMode.NORMAL, late_since_s=None), [back]
    since = timing.now_s if state.late_since_s is None else state.late_since_s
    late_for_s = timing.now_s - since
    mode = FlightMode.WINGS_LEVEL if late_for_s >= times.late_wings_level_s else FlightMode.HOLD
    notes = []
    if mode != state.timing_mode:
        if mode == FlightMode.HOLD:
            notes.append(StatusText(Severity.WARNING, f"{', '.join(reasons)}: holding"))
        else:
            text = f"link late {late_for_s:.1f} s ({', '.join(reasons)}): wings level"
            notes.append(StatusText(Severity.CRITICAL, text))
    return replace(state, timing_mode=mode, late_since_s=since), notes


def failsafe_target(mode: FlightMode, trim_alpha_rad: float | None) -> AttitudeTarget | None:
    """The target a failsafe imposes in place of the ground station's, if any.

    Parameters
    ----------
    mode : FlightMode
        The failsafes' decision (:attr:`FailsafeState.mode`).
    trim_alpha_rad : float or None
        Angle of attack at engagement, rad; None before the controller engaged.

    Returns
    -------
    AttitudeTarget or None
        Wings level at the trim angle of attack in WINGS_LEVEL once engaged; otherwise
        None (fly the schedule: in HOLD that is the last target, which is held).
    """
    if mode == FlightMode.WINGS_LEVEL and trim_alpha_rad is not None:
        return AttitudeTarget(trim_alpha_rad, 0.0, 0.0)
    return None


def engagement_alpha(
    trim_alpha_rad: float | None, engaged: bool, estimated_alpha_rad: float
) -> float | None:
    """The wings-level failsafe's angle of attack: the estimate at the first engaged step.

    The flight computer and log replay both keep it with this rule, so a replayed
    wings-level frame flies the target the flight flew.

    Parameters
    ----------
    trim_alpha_rad : float or None
        What was kept so far; None before the controller engaged.
    engaged : bool
        Whether the controller is engaged after this step.
    estimated_alpha_rad : float
        This step's estimated angle of attack, rad.

    Returns
    -------
    float or None
        ``trim_alpha_rad`` once set; this step's estimate at the first engaged step;
        otherwise None.
    """
    if trim_alpha_rad is None and engaged:
        return estimated_alpha_rad
    return trim_alpha_rad
