"""Tracking and control-activity metrics of a run (the JSON every run folder holds)."""

from __future__ import annotations

import math

import numpy as np

AXES = ("alpha", "beta", "phi")
SURFACES = ("elevator", "aileron", "rudder")
FINAL_WINDOW_S = 2.0  #: e1_final is the peak |e1| over the run's last 2 s


def _per(names: tuple[str, ...], values: np.ndarray) -> dict[str, float | None]:
    """Name the values; a non-finite one is None (null in JSON, which has no NaN)."""
    return {
        name: float(v) if math.isfinite(v) else None for name, v in zip(names, values, strict=True)
    }


def tracking_metrics(
    time_s: np.ndarray,
    e1_rad: np.ndarray,
    command_rad: np.ndarray,
    surface_rad: np.ndarray,
    airspeed_m_s: np.ndarray,
    diverged: bool,
) -> dict[str, object]:
    """The run's metrics, angles in degrees.

    Parameters
    ----------
    time_s : numpy.ndarray
        (n,) control-step times, s.
    e1_rad : numpy.ndarray
        (n, 3) tracking error x1 - y_c (alpha, beta, phi), rad, from the true state.
    command_rad : numpy.ndarray
        (n, 3) surface commands, rad.
    surface_rad : numpy.ndarray
        (n, 3) actual surface deflections, rad.
    airspeed_m_s : numpy.ndarray
        (n,) true airspeed, m/s.
    diverged : bool
        Whether the run left the envelope.

    Returns
    -------
    dict
        ``e1_rms_deg``, ``e1_peak_deg``, ``e1_final_deg`` (per axis), ``iadu_deg``
        (integral of |du/dt| of the commands) and ``max_surface_deg`` (per surface),
        ``min_airspeed_m_s``, ``sim_s``, ``diverged``. The tracking errors are taken
        from the first step with a finite e1 on (before it the controller is not engaged
        and y_c does not exist, as in the first frames of a real-time run); a non-finite
        e1 after it is a divergence.
    """
    tracked = np.flatnonzero(np.isfinite(e1_rad).all(axis=1))
    start = int(tracked[0]) if len(tracked) else 0
    sim_s = float(time_s[-1] - time_s[0] + (time_s[1] - time_s[0])) if len(time_s) > 1 else 0.0
    time_s, e1_rad = time_s[start:], e1_rad[start:]
    command_rad, surface_rad = command_rad[start:], surface_rad[start:]
    e1 = np.degrees(np.abs(e1_rad))
    final = time_s >= time_s[-1] - FINAL_WINDOW_S + 1e-9
    return {
        "e1_rms_deg": _per(AXES, np.sqrt(np.mean(e1**2, axis=0))),
        "e1_peak_deg": _per(AXES, e1.max(axis=0)),
        "e1_final_deg": _per(AXES, e1[final].max(axis=0)),
        "iadu_deg": _per(SURFACES, np.degrees(np.abs(np.diff(command_rad, axis=0)).sum(axis=0))),
        "max_surface_deg": _per(SURFACES, np.degrees(np.abs(surface_rad).max(axis=0))),
        "min_airspeed_m_s": float(airspeed_m_s.min()),
        "sim_s": sim_s,
        "diverged": bool(diverged) or not math.isfinite(float(e1.sum())),
    }


ESTIMATED_ANGLES = ("alpha", "beta", "phi", "theta", "psi")
ESTIMATED_RATES = ("p", "q", "r")
CONVERGENCE_S = 5.0  #: estimation errors are taken after the EKF's first 5 s


def estimation_metrics(
    time_s: np.ndarray, truth: np.ndarray, estimate: np.ndarray
) -> dict[str, dict[str, float]]:
    """RMS estimation errors after :data:`CONVERGENCE_S`, degrees and degrees per second.

    Parameters
    ----------
    time_s : numpy.ndarray
        (n,) step times, s.
    truth : numpy.ndarray
        (n, >= 8) true alpha, beta, phi, theta, psi (rad), p, q, r (rad/s).
    estimate : numpy.ndarray
        (n, 8) the estimator's values in the same order (NaN while not healthy).

    Returns
    -------
    dict
        ``estimation_rms_deg`` (alpha, beta, phi, theta, psi) and
        ``estimation_rms_rate_deg_s`` (p, q, r).
    """
    keep = (time_s >= time_s[0] + CONVERGENCE_S) & np.isfinite(estimate).all(axis=1)
    err = estimate[keep] - truth[keep, :8]
    err[:, 4] = (err[:, 4] + math.pi) % (2.0 * math.pi) - math.pi  # heading wraps
    rms = np.degrees(np.sqrt(np.mean(err**2, axis=0))) if keep.any() else np.full(8, np.nan)
    return {
        "estimation_rms_deg": _per(ESTIMATED_ANGLES, rms[:5]),
        "estimation_rms_rate_deg_s": _per(ESTIMATED_RATES, rms[5:]),
    }
