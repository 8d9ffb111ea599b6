"""Truth feedback: the flight state handed to the controller as it is, without a filter.

The design loop (``gcs_tools.closed_loop``) flies the flight computer's own per-frame
function on the plant's exact outputs instead of sensors and the EKF. Its "frame" is
then a :class:`~autopilot.messages.StateEstimate` that already holds the true state, and
this estimator passes it on unchanged, judging only its health: a value that is not
finite makes the estimate unhealthy, so the controller holds and later re-engages
exactly as it does when the EKF's estimate is unhealthy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from autopilot.estimation.types import EkfDiagnostics, empty_diagnostics
from autopilot.messages import StateEstimate


def _frozen_empty_diagnostics() -> EkfDiagnostics:
    diag = empty_diagnostics()
    for array in (diag.innovations, diag.nis, diag.status):
        array.flags.writeable = False
    return diag


#: What every truth-feedback frame reports: no aiding source (read-only, shared by all).
NO_AIDING = _frozen_empty_diagnostics()


@dataclass(frozen=True, slots=True)
class TruthFeedback:
    """The estimator choice "truth": each frame is the true state; nothing is filtered."""


def is_finite(estimate: StateEstimate) -> bool:
    """Whether every value the controller reads from ``estimate`` is finite.

    Parameters
    ----------
    estimate : StateEstimate
        The estimate to be handed to the controller.

    Returns
    -------
    bool
        True if the air angles, Euler angles, airspeed, qbar and body rates are all finite.
    """
    isfinite = math.isfinite
    return bool(
        isfinite(estimate.alpha_rad)
        and isfinite(estimate.beta_rad)
        and isfinite(estimate.phi_rad)
        and isfinite(estimate.theta_rad)
        and isfinite(estimate.psi_rad)
        and isfinite(estimate.airspeed_m_s)
        and isfinite(estimate.qbar_pa)
        and all(map(isfinite, np.ravel(estimate.omega_b_rad_s).tolist()))
    )


def step(
    frame: StateEstimate, params: TruthFeedback
) -> tuple[StateEstimate, StateEstimate, EkfDiagnostics]:
    """Pass the true state on as the estimate (the counterpart of ``ekf.step``).

    Parameters
    ----------
    frame : StateEstimate
        The true state at this frame (SI, rad).
    params : TruthFeedback
        The estimator choice (no parameters).

    Returns
    -------
    state, estimate, diagnostics : tuple
        The estimate as the estimator's memory (truth feedback remembers only the last
        state flown, for a parameter change), ``frame`` marked unhealthy if a value the
        controller reads is not finite, and diagnostics with every aiding source absent
        (:data:`NO_AIDING`, read-only).
    """
    estimate = frame
    if frame.healthy and not is_finite(frame):
        estimate = dataclasses.replace(frame, healthy=False)
    return estimate, estimate, NO_AIDING
