"""Autothrottle: airspeed held through the throttle, a PI law with anti-windup in 0..1.

The throttle is ``u = clip(i + k_p e, 0, 1)`` with ``e = V_target - V`` (m/s) and the
integral term ``i`` (throttle, 0..1) advanced by ``k_i e dt``. Anti-windup is by
conditional integration: while the unclipped throttle is beyond a bound and the error
would drive it further out, ``i`` is not advanced; ``i`` itself is kept in 0..1. At
engagement ``i`` is the throttle the aircraft flies (bumpless) and the target, unless one
was set, is the airspeed it flies, so engaging changes nothing at the first step.

The engine between the throttle and the airspeed is a lag (the F100's power level follows
its command with a time constant of about 1 s for small steps, up to 10 s for large ones,
Stevens & Lewis App. A, PDOT/RTAU), so the gains of ``[autothrottle]`` in
``configs/autopilot.toml`` put the loop's crossover well below 1 rad/s; the study
``benchmarks/studies/autothrottle_gains.py`` prints the margins and responses they give.
The flight computer knows no engine model: these two gains are all it has of the engine.

The law is one compiled kernel (:func:`autothrottle_kernel`): the flight computer's frame
step calls it (``autopilot.flight.frame_step.hold_speed``, which also engages the law);
:func:`engage` and :func:`autothrottle_step` are its typed face for studies and tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba

#: The throttle's range: the plant refuses a command outside it.
THROTTLE_MIN_FRAC, THROTTLE_MAX_FRAC = 0.0, 1.0


@dataclass(frozen=True, slots=True)
class AutothrottleParams:
    """The law's gains, the accepted airspeed targets and the target in force."""

    kp_per_m_s: float  #: proportional gain, throttle per m/s of airspeed error, > 0
    ki_per_m: float  #: integral gain, throttle per m of integrated airspeed error, >= 0
    min_airspeed_m_s: float  #: lowest airspeed target accepted (MAV_CMD_DO_CHANGE_SPEED), m/s
    max_airspeed_m_s: float  #: highest airspeed target accepted, m/s
    #: airspeed target set by the ground station, m/s; None: the airspeed at engagement
    airspeed_target_m_s: float | None = None


@dataclass(frozen=True, slots=True)
class AutothrottleState:
    """The law's memory between steps."""

    integral_frac: float  #: integral term i, throttle 0..1
    #: the airspeed at engagement, m/s: the target while the ground station sets none
    engaged_airspeed_m_s: float


@numba.njit(cache=True, error_model="numpy")
def clip_throttle(throttle_frac: float) -> float:
    """The throttle in its range 0..1 (NaN stays NaN).

    Parameters
    ----------
    throttle_frac : float
        Throttle, fraction.

    Returns
    -------
    float
        Clipped to ``THROTTLE_MIN_FRAC .. THROTTLE_MAX_FRAC``.
    """
    if THROTTLE_MIN_FRAC > throttle_frac:
        return THROTTLE_MIN_FRAC
    if THROTTLE_MAX_FRAC < throttle_frac:
        return THROTTLE_MAX_FRAC
    return throttle_frac


@numba.njit(cache=True, error_model="numpy")
def autothrottle_kernel(
    integral_frac: float,
    engaged_airspeed_m_s: float,
    target_m_s: float,
    airspeed_m_s: float,
    kp_per_m_s: float,
    ki_per_m: float,
    dt_s: float,
) -> tuple[float, float]:
    """One step of the PI law: the new integral and the throttle command (pure).

    Parameters
    ----------
    integral_frac : float
        The integral term i after the previous step, 0..1.
    engaged_airspeed_m_s : float
        The airspeed at engagement, m/s (the target while none is set).
    target_m_s : float
        The ground station's airspeed target, m/s; NaN: none set.
    airspeed_m_s : float
        Airspeed flown now, m/s. A non-finite value holds the integral and flies it.
    kp_per_m_s, ki_per_m : float
        Proportional (throttle per m/s) and integral (throttle per m) gains.
    dt_s : float
        Control step, s.

    Returns
    -------
    tuple of float
        (new integral, throttle command in 0..1).
    """
    if not math.isfinite(airspeed_m_s):
        return integral_frac, integral_frac
    target = engaged_airspeed_m_s if math.isnan(target_m_s) else target_m_s
    error = target - airspeed_m_s
    unclipped = integral_frac + kp_per_m_s * error
    winding_up = (unclipped >= THROTTLE_MAX_FRAC and error > 0.0) or (
        unclipped <= THROTTLE_MIN_FRAC and error < 0.0
    )
    integral = integral_frac
    if not winding_up:
        integral = clip_throttle(integral + ki_per_m * error * dt_s)
    return integral, clip_throttle(integral + kp_per_m_s * error)


def engage(throttle_frac: float, airspeed_m_s: float) -> AutothrottleState:
    """The state at engagement: integral = the throttle flown, the airspeed flown kept.

    Parameters
    ----------
    throttle_frac : float
        Throttle the aircraft flies at engagement, 0..1 (clipped into it).
    airspeed_m_s : float
        Airspeed at engagement, m/s (the target while the ground station has set none).

    Returns
    -------
    AutothrottleState
        The first state; a step from it at zero error gives ``throttle_frac`` back.
    """
    return AutothrottleState(float(clip_throttle(throttle_frac)), airspeed_m_s)


def target_m_s(state: AutothrottleState, params: AutothrottleParams) -> float:
    """The airspeed target in force: the ground station's, else the engagement airspeed.

    Parameters
    ----------
    state : AutothrottleState
        The law's state.
    params : AutothrottleParams
        The law, with the target set (or None).

    Returns
    -------
    float
        Target, m/s.
    """
    target = params.airspeed_target_m_s
    return state.engaged_airspeed_m_s if target is None else target


def autothrottle_step(
    state: AutothrottleState, airspeed_m_s: float, dt_s: float, params: AutothrottleParams
) -> tuple[AutothrottleState, float]:
    """One step of the PI law (:func:`autothrottle_kernel`): the new state and the throttle.

    Parameters
    ----------
    state : AutothrottleState
        The state after the previous step (or :func:`engage`).
    airspeed_m_s : float
        Airspeed flown now, m/s. A non-finite value holds the state and the throttle.
    dt_s : float
        Control step, s.
    params : AutothrottleParams
        Gains and the target set (:func:`target_m_s`).

    Returns
    -------
    tuple
        (new state, throttle command in 0..1).
    """
    target = math.nan if params.airspeed_target_m_s is None else params.airspeed_target_m_s
    integral, throttle = autothrottle_kernel(
        state.integral_frac, state.engaged_airspeed_m_s, target, airspeed_m_s,
        params.kp_per_m_s, params.ki_per_m, dt_s,
    )  # fmt: skip
    return AutothrottleState(float(integral), state.engaged_airspeed_m_s), float(throttle)
