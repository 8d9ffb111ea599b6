"""Tracking and control-activity metrics of a run (the JSON every run folder holds)."""

from __future__ import annotations

import functools
import math

import numpy as np

AXES = ("alpha", "beta", "phi")
SURFACES = ("elevator", "aileron", "rudder")
FINAL_WINDOW_S = 2.0  #: e1_final is the peak |e1| over the run's last 2 s
#: Quiet flight: the run's last 6 s (14-20 s of the paper scenario, after the pitch-over),
#: where the command-rate RMS measures the surface activity that noise causes.
QUIET_WINDOW_S = 6.0
#: A rate above the limit by more than this fraction counts as beyond it (the plant's
#: rate-limited surface meets its limit to the last bits).
RATE_TOLERANCE = 1e-6


@functools.cache
def servo_rate_limits_rad_s() -> np.ndarray:
    """(3,) elevator, aileron, rudder rate limits of the installed plant config, rad/s.

    ``[actuators.*] rate_limit_deg_s`` of ``configs/plant.toml`` (60, 80, 120 deg/s).
    """
    from sitl_plant.config import load_plant_config

    c = load_plant_config()
    limits = np.array(
        [c.elevator.rate_limit_rad_s, c.aileron.rate_limit_rad_s, c.rudder.rate_limit_rad_s]
    )
    limits.setflags(write=False)
    return limits


def _rates(time_s: np.ndarray, u_rad: np.ndarray) -> np.ndarray:
    """(n - 1, 3) backward-difference rates of a per-step series, rad/s."""
    if len(time_s) < 2:
        return np.zeros((0, u_rad.shape[1]))
    return np.diff(u_rad, axis=0) / np.diff(time_s)[:, None]


def rate_activity(
    time_s: np.ndarray,
    u_rad: np.ndarray,
    rate_limits_rad_s: np.ndarray,
    quiet_window_s: float = QUIET_WINDOW_S,
) -> tuple[np.ndarray, np.ndarray]:
    """Quiet-flight rate RMS and the share of samples beyond the rate limit, per surface.

    Parameters
    ----------
    time_s : numpy.ndarray
        (n,) sample times, s.
    u_rad : numpy.ndarray
        (n, 3) surface commands or deflections, rad.
    rate_limits_rad_s : numpy.ndarray
        (3,) servo rate limits, rad/s.
    quiet_window_s : float, optional
        Length of the quiet-flight window at the run's end, s.

    Returns
    -------
    rms_deg_s, over_frac : numpy.ndarray
        (3,) RMS of the backward-difference rate over the rate samples whose interval
        ends in the last ``quiet_window_s`` (deg/s), and the fraction of all rate samples
        with ``|rate| > limit (1 + RATE_TOLERANCE)`` (0..1).
    """
    rate = _rates(time_s, u_rad)
    if len(rate) == 0:
        return np.full(3, np.nan), np.full(3, np.nan)
    quiet = time_s[1:] > time_s[-1] - quiet_window_s + 1e-9
    rms = np.degrees(np.sqrt(np.mean(rate[quiet] ** 2, axis=0)))
    over = np.abs(rate) > np.asarray(rate_limits_rad_s) * (1.0 + RATE_TOLERANCE)
    return rms, over.mean(axis=0)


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
    rate_limits_rad_s: np.ndarray | None = None,
    quiet_window_s: float = QUIET_WINDOW_S,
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
    rate_limits_rad_s : numpy.ndarray, optional
        (3,) servo rate limits, rad/s; default :func:`servo_rate_limits_rad_s`.
    quiet_window_s : float, optional
        Quiet-flight window at the run's end, s (default :data:`QUIET_WINDOW_S`).

    Returns
    -------
    dict
        ``e1_rms_deg``, ``e1_peak_deg``, ``e1_final_deg`` (per axis), ``iadu_deg``
        (integral of |du/dt| of the commands) and ``max_surface_deg`` (per surface),
        ``min_airspeed_m_s``, ``sim_s``, ``diverged``; per surface the activity of
        :func:`rate_activity`: ``command_rate_rms_quiet_deg_s`` and
        ``command_over_rate_frac`` of the commands, ``surface_rate_rms_quiet_deg_s`` and
        ``surface_over_rate_frac`` of the actual surfaces, ``surface_iadu_deg`` (integral
        of |du/dt| of the actual surfaces), and ``quiet_window_s``. The tracking errors are taken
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
    limits = servo_rate_limits_rad_s() if rate_limits_rad_s is None else rate_limits_rad_s
    cmd_rms, cmd_over = rate_activity(time_s, command_rad, limits, quiet_window_s)
    srf_rms, srf_over = rate_activity(time_s, surface_rad, limits, quiet_window_s)
    return {
        "e1_rms_deg": _per(AXES, np.sqrt(np.mean(e1**2, axis=0))),
        "e1_peak_deg": _per(AXES, e1.max(axis=0)),
        "e1_final_deg": _per(AXES, e1[final].max(axis=0)),
        "iadu_deg": _per(SURFACES, np.degrees(np.abs(np.diff(command_rad, axis=0)).sum(axis=0))),
        "max_surface_deg": _per(SURFACES, np.degrees(np.abs(surface_rad).max(axis=0))),
        "min_airspeed_m_s": float(airspeed_m_s.min()),
        "sim_s": sim_s,
        # Never engaged (no step tracked): no tracking error exists, and that is no divergence.
        "diverged": bool(diverged) or (len(tracked) > 0 and not math.isfinite(float(e1.sum()))),
        "quiet_window_s": float(quiet_window_s),
        "command_rate_rms_quiet_deg_s": _per(SURFACES, cmd_rms),
        "command_over_rate_frac": _per(SURFACES, cmd_over),
        "surface_rate_rms_quiet_deg_s": _per(SURFACES, srf_rms),
        "surface_over_rate_frac": _per(SURFACES, srf_over),
        "surface_iadu_deg": _per(
            SURFACES, np.degrees(np.abs(np.diff(surface_rad, axis=0)).sum(axis=0))
        ),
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
