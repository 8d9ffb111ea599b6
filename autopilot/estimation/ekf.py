"""Error-state extended Kalman filter of the flight computer: sensor frames -> estimate.

State (``layout.py``): attitude quaternion body->NED, velocity and position NED, gyro
and accelerometer biases, 3-D wind NED, a baro altitude bias and a magnetometer bias; the
covariance is over the 22-dimensional error state with a body-frame attitude error
(multiplicative), so the quaternion is never in it. Each frame predicts with the IMU
(strapdown on the mean of the previous and current samples) and fuses the aiding samples
it carries, each gated by a chi-square test on its NIS (``fusion.py``). Models and
Jacobians are in ``models.py``, the covariance algebra in ``kalman.py``, start-up in
``initialisation.py``.

Filter machinery, decided by measurement (``benchmarks/ekf_step.py`` times each choice on
the machine at hand): filterpy's functional ``predict`` and ``update``, and a plain
``ExtendedKalmanFilter`` with numpy models, pay numpy's dispatch on these small matrices
at every call, and a frame with its four aiding samples then runs over the 50 us a step
may take. The covariance algebra is therefore numba kernels (``kalman.py``) computing
filterpy's formulas, and the tests hold them to ``filterpy.kalman.predict`` and
``filterpy.kalman.update`` on random inputs to 1e-10 relative: filterpy is the reference
and the benchmark's comparison, not called at run time. One compiled call per frame does
the prediction, every update and the output (``frame_kernel``); ``step`` is its typed
wrapper.

References
----------
J. Sola, "Quaternion kinematics for the error-state Kalman filter", arXiv:1711.02508,
2017, sec. 5-7.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numba
import numpy as np

from autopilot.estimation.fusion import FilterState, Fused, fuse_frame
from autopilot.estimation.initialisation import (
    initial_state,
    merge_pending,
    missing_for_initialisation,
    state_from_known,
    uninitialised_state,
)
from autopilot.estimation.layout import (
    EST_AIRSPEED,
    EST_ALPHA,
    EST_ALTITUDE,
    EST_BETA,
    EST_PHI,
    EST_PSI,
    EST_QBAR,
    EST_RATES,
    EST_THETA,
    N_EST,
    N_SOURCES,
    ST_REJECTED_GATE,
    ST_REJECTED_NONFINITE,
    ST_REJECTED_STALE,
    FusionStatus,
    Source,
)
from autopilot.estimation.output import compute_estimate
from autopilot.estimation.packing import pack_frame
from autopilot.estimation.types import (
    EkfDiagnostics,
    EkfParams,
    EkfState,
    IntArray,
    KnownState,
    RejectionCounts,
    empty_diagnostics,
)
from autopilot.messages import FloatArray, SensorFrame, StateEstimate

__all__ = [
    "EkfDiagnostics",
    "EkfParams",
    "EkfState",
    "FilterState",
    "FrameResult",
    "FusionStatus",
    "KnownState",
    "RejectionCounts",
    "Source",
    "estimate_of",
    "filter_state",
    "frame_kernel",
    "initial_state",
    "pack_frame",
    "state_from_known",
    "step",
    "uninitialised_state",
]

_REJECTED = (ST_REJECTED_GATE, ST_REJECTED_NONFINITE, ST_REJECTED_STALE)


class FrameResult(NamedTuple):
    """One frame of the filter: the frame fused and the estimate it gives."""

    fused: Fused  #: the new filter state and each source's diagnostics
    estimate: FloatArray  #: (N_EST,) the estimate (layout ``EST_*``)
    variance: FloatArray  #: (N_EST,) its variances
    rejected: bool  #: whether any source was rejected
    healthy: bool  #: every value finite and every variance >= 0


@numba.njit(cache=True)
def frame_kernel(
    state: FilterState,
    meas: FloatArray,
    present: FloatArray,
    time_us: float,
    dt_s: float,
    params: FloatArray,
    gyro_sample_var: float,
) -> FrameResult:
    """``fuse_frame`` then ``compute_estimate`` in one compiled call.

    Also tells whether any source was rejected and whether the estimate is healthy
    (every value finite, every variance >= 0). The flight computer's frame step
    (:func:`autopilot.flight.frame_step.estimate_frame`) calls it as :func:`step` does.

    Parameters
    ----------
    state : FilterState
        The filter at the previous frame.
    meas : numpy.ndarray
        (N_MEAS,) packed sensor frame (layout ``MZ_*``).
    present : numpy.ndarray
        (N_SOURCES,) 1.0 where the frame holds a new sample of that source.
    time_us : float
        Time of this frame, us.
    dt_s : float
        Time since the previous frame, s (>= 0).
    params : numpy.ndarray
        (N_PARAMS,) ``EkfParams.packed``.
    gyro_sample_var : float
        Variance of one gyro sample's white noise, (rad/s)^2.

    Returns
    -------
    FrameResult
        The frame fused, the estimate and its variances, rejection and health.
    """
    fused = fuse_frame(state, meas, present, time_us, dt_s, params)
    after = fused.state
    est, var = compute_estimate(
        after.nominal, after.covariance, after.last_imu[0:3].copy(), after.air, gyro_sample_var
    )
    rejected = False
    for code in fused.status:
        rejected = rejected or code in _REJECTED
    healthy = True
    for i in range(N_EST):
        healthy = healthy and np.isfinite(est[i]) and var[i] >= 0.0
    return FrameResult(fused, est, var, rejected, healthy)


def _to_estimate(time_us: int, est: FloatArray, var: FloatArray, healthy: bool) -> StateEstimate:
    e = est.tolist()
    rates = est[EST_RATES].copy()
    return StateEstimate(
        time_us=time_us,
        alpha_rad=e[EST_ALPHA],
        beta_rad=e[EST_BETA],
        phi_rad=e[EST_PHI],
        theta_rad=e[EST_THETA],
        psi_rad=e[EST_PSI],
        omega_b_rad_s=rates,
        airspeed_m_s=e[EST_AIRSPEED],
        altitude_m=e[EST_ALTITUDE],
        qbar_pa=e[EST_QBAR],
        variance=var,
        healthy=healthy,
    )


def estimate_of(state: EkfState, params: EkfParams) -> StateEstimate:
    """Return the ``StateEstimate`` of a state (unhealthy, NaN, if not initialised).

    Parameters
    ----------
    state : EkfState
        Filter state.
    params : EkfParams
        Filter parameters.

    Returns
    -------
    StateEstimate
        The estimate at ``state.time_us``; the rates' variance excludes the gyro noise.
    """
    if not state.initialised:
        nan = np.full(N_EST, np.nan)
        return _to_estimate(state.time_us, nan, nan.copy(), False)
    est, var = compute_estimate(
        state.nominal, state.covariance, state.last_imu[0:3].copy(), state.air, 0.0
    )
    healthy = bool(np.all(np.isfinite(est)) and np.all(var >= 0.0))
    return _to_estimate(state.time_us, est, var, healthy)


def _count_rejections(counts: RejectionCounts, status: IntArray) -> RejectionCounts:
    rejected = [int(status[s]) in _REJECTED for s in range(N_SOURCES)]
    return RejectionCounts(*(c + int(r) for c, r in zip(counts.as_tuple(), rejected, strict=True)))


def _step_uninitialised(
    state: EkfState, frame: SensorFrame, params: EkfParams
) -> tuple[EkfState, StateEstimate, EkfDiagnostics]:
    pending = merge_pending(state.pending, frame)
    if missing_for_initialisation(pending, params):
        waiting = dataclasses.replace(state, time_us=frame.imu.time_us, pending=pending)
        return waiting, estimate_of(waiting, params), empty_diagnostics()
    started = initial_state(pending, params)
    return started, estimate_of(started, params), empty_diagnostics()


def step(
    state: EkfState, frame: SensorFrame, params: EkfParams
) -> tuple[EkfState, StateEstimate, EkfDiagnostics]:
    """Advance the EKF by one sensor frame.

    Parameters
    ----------
    state : EkfState
        State after the previous frame (``initial_state``, ``state_from_known`` or
        ``uninitialised_state`` to start).
    frame : SensorFrame
        This frame's samples: the IMU always, the aiding samples that are new.
    params : EkfParams
        Filter parameters.

    Returns
    -------
    state, estimate, diagnostics : tuple
        The state at ``frame.imu.time_us``; the estimate for the controller (unhealthy
        until initialised); innovations, NIS and fusion status of each source.
    """
    if not state.initialised:
        return _step_uninitialised(state, frame, params)
    time_us = frame.imu.time_us
    dt_s = max(time_us - state.time_us, 0) * 1e-6
    gyro_var = params.gyro_noise_density_rad_s_rt_hz**2 / dt_s if dt_s > 0 else 0.0
    meas, present = pack_frame(frame)
    return after_frame(
        state.rejections,
        time_us,
        frame_kernel(
            filter_state(state), meas, present, float(time_us), dt_s, params.packed, gyro_var
        ),
    )


def filter_state(state: EkfState) -> FilterState:
    """What the frame kernel carries of an (initialised) ``EkfState``.

    Parameters
    ----------
    state : EkfState
        The filter's state.

    Returns
    -------
    FilterState
        Its nominal state, covariance, last IMU sample, GPS history, air data and alignment.
    """
    return FilterState(
        state.nominal, state.covariance, state.last_imu, state.history, state.air,
        state.gps_aligned,
    )  # fmt: skip


def after_frame(
    rejections: RejectionCounts, time_us: int, result: FrameResult
) -> tuple[EkfState, StateEstimate, EkfDiagnostics]:
    """The state, estimate and diagnostics :func:`step` returns from ``frame_kernel``'s results.

    Parameters
    ----------
    rejections : RejectionCounts
        The counts before the frame.
    time_us : int
        The frame's time, us.
    result : FrameResult
        ``frame_kernel``'s result for the frame.

    Returns
    -------
    state, estimate, diagnostics : tuple
        As :func:`step`.
    """
    fused, after = result.fused, result.fused.state
    estimate = _to_estimate(time_us, result.estimate, result.variance, result.healthy)
    counts = _count_rejections(rejections, fused.status) if result.rejected else rejections
    new_state = EkfState(
        time_us=time_us,
        nominal=after.nominal,
        covariance=after.covariance,
        last_imu=after.last_imu,
        omega_b_rad_s=estimate.omega_b_rad_s,
        air=after.air,
        history=after.history,
        rejections=counts,
        initialised=True,
        gps_aligned=after.gps_aligned,
    )
    return new_state, estimate, EkfDiagnostics(fused.innovations, fused.nis, fused.status)
