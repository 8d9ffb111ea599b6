"""Tracking and control-activity metrics of a run (the JSON every run folder holds)."""

from __future__ import annotations

import math

import numpy as np

AXES = ("alpha", "beta", "phi")
SURFACES = ("elevator", "aileron", "rudder")
FINAL_WINDOW_S = 2.0  #: e1_final is the peak |e1| over the run's last 2 s


def _per(names: tuple[str, ...], values: np.ndarray) -> dict[str, float]:
    return {name: float(v) for name, v in zip(names, values, strict=True)}


def tracking_metrics(time_s: np.ndarray, e1_rad: np.ndarray, command_rad: np.ndarray,
                     surface_rad: np.ndarray, airspeed_m_s: np.ndarray,
                     diverged: bool) -> dict[str, object]:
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
        ``min_airspeed_m_s``, ``sim_s``, ``diverged``.
    """
    e1 = np.degrees(np.abs(e1_rad))
    final = time_s >= time_s[-1] - FINAL_WINDOW_S + 1e-9
    return {
        "e1_rms_deg": _per(AXES, np.sqrt(np.mean(e1 ** 2, axis=0))),
        "e1_peak_deg": _per(AXES, e1.max(axis=0)),
        "e1_final_deg": _per(AXES, e1[final].max(axis=0)),
        "iadu_deg": _per(SURFACES, np.degrees(np.abs(np.diff(command_rad, axis=0)).sum(axis=0))),
        "max_surface_deg": _per(SURFACES, np.degrees(np.abs(surface_rad).max(axis=0))),
        "min_airspeed_m_s": float(airspeed_m_s.min()),
        "sim_s": float(time_s[-1] - time_s[0] + (time_s[1] - time_s[0])) if len(time_s) > 1
        else 0.0,
        "diverged": bool(diverged) or not math.isfinite(float(e1.sum())),
    }
