"""The metrics table of a set of runs: tracking per axis, activity per surface.

Per run and axis (alpha, beta, phi), from e1 = x1 - y_c of the true state:

- ``e1_rms_deg``, ``e1_peak_deg``: RMS and peak |e1| over the run (:func:`tracking_metrics`).
- ``e1_ss_deg``: steady-state error, the peak |e1| over the run's last 2 s
  (``e1_final_deg`` of :func:`tracking_metrics`).
- ``settling_time_s``: the worst settling time over the target steps (see
  :func:`settling_times`); ``None`` when e1 is still outside its band as the step's window
  ends, or when the run has no target step.

Per run and surface (elevator, aileron, rudder):

- ``iadu_deg``: integral of |du/dt| of the surface command, i.e. its total variation
  (``iadu_deg`` of :func:`tracking_metrics`).
- ``saturation_s``: time the actual surface spends at or beyond 99 % of its position limit
  (see :func:`saturation_times`).
- ``command_rate_rms_quiet_deg_s``, ``command_over_rate_frac``: RMS of the command rate in
  quiet flight (the run's last :data:`~gcs_tools.metrics.QUIET_WINDOW_S` s) and the share
  of command samples beyond the servo's rate limit; ``surface_rate_rms_quiet_deg_s``,
  ``surface_over_rate_frac``, ``surface_iadu_deg``: the same and the integral of |du/dt|
  for the actual surfaces (:func:`gcs_tools.metrics.rate_activity`).

``metrics_table.json`` holds the full-precision numbers; ``metrics_table.md`` prints the
same numbers with :data:`MD_DECIMALS` decimals (``n/a`` for ``None``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs_tools.metrics import (
    AXES,
    FINAL_WINDOW_S,
    QUIET_WINDOW_S,
    SURFACES,
    servo_rate_limits_rad_s,
    tracking_metrics,
)
from gcs_tools.replay.flight_series import SURFACE_LIMITS_RAD, FlightSeries

STEP_THRESHOLD_RAD = 1e-4  #: a target change larger than this (any axis) starts a step
SETTLING_FRACTION = 0.02  #: settling band: 2 % of the axis's step size ...
SETTLING_FLOOR_RAD = math.radians(0.1)  #: ... but never narrower than 0.1 deg
SATURATION_FRACTION = 0.99  #: a surface at >= 99 % of its limit counts as saturated
MD_DECIMALS = 4  #: decimals of every number in the Markdown table

DEFINITIONS = {
    "e1": "x1 - y_c from the true state (alpha, beta, phi), deg",
    "e1_ss_deg": f"max |e1| over the run's last {FINAL_WINDOW_S:g} s, deg",
    "settling_time_s": (
        "per target step (a change > 1e-4 rad of any axis's target): time from the step to "
        "the first sample after which |e1| stays within max(2 % of that axis's step size, "
        "0.1 deg) until the next step or the run's end; 0 if it never leaves the band, "
        "null if it is outside the band at the window's end; the table shows the worst step"
    ),
    "iadu_deg": "sum over steps of |change of the surface command|, deg",
    "saturation_s": (
        "time with |actual surface| >= 99 % of its position limit (elevator "
        "25, aileron 21.5, rudder 30 deg), each sample held until the next"
    ),
    "command_rate_rms_quiet_deg_s": (
        f"RMS of the command's backward-difference rate over the run's last "
        f"{QUIET_WINDOW_S:g} s (quiet flight), deg/s"
    ),
    "command_over_rate_frac": (
        "share of the command's rate samples beyond the servo's rate limit (plant config: "
        "elevator {:g}, aileron {:g}, rudder {:g} deg/s), 0..1".format(
            *np.degrees(servo_rate_limits_rad_s())
        )
    ),
    "surface_rate_rms_quiet_deg_s": "the same RMS for the actual surface, deg/s",
    "surface_over_rate_frac": "the same share for the actual surface, 0..1",
    "surface_iadu_deg": "sum over steps of |change of the actual surface|, deg",
}
#: Per-surface activity keys copied from :func:`tracking_metrics` into the table.
ACTIVITY_KEYS = (
    "command_rate_rms_quiet_deg_s",
    "command_over_rate_frac",
    "surface_rate_rms_quiet_deg_s",
    "surface_over_rate_frac",
    "surface_iadu_deg",
)


@dataclass(frozen=True, slots=True)
class StepSettling:
    """How one axis settled after one target step."""

    axis: str  #: "alpha", "beta" or "phi"
    step_time_s: float  #: time of the first sample with the new target, s
    step_size_rad: float  #: signed change of this axis's target, rad
    band_rad: float  #: half-width of the settling band, rad
    settling_time_s: float | None  #: time from the step to settling, s (None: not settled)


def _sample_durations_s(time_s: np.ndarray) -> np.ndarray:
    if len(time_s) < 2:
        return np.zeros(len(time_s))
    dt = np.diff(time_s)
    return np.append(dt, dt[-1])


def step_indices(target_rad: np.ndarray) -> np.ndarray:
    """Indices of the samples where the target steps.

    Parameters
    ----------
    target_rad : numpy.ndarray
        (n, 3) targets y_d (alpha, beta, phi), rad.

    Returns
    -------
    numpy.ndarray
        (k,) indices i where ``|target[i] - target[i-1]| > STEP_THRESHOLD_RAD`` on any axis.
    """
    jump = np.abs(np.diff(target_rad, axis=0)).max(axis=1) > STEP_THRESHOLD_RAD
    return np.flatnonzero(jump) + 1


def settling_times(
    time_s: np.ndarray, target_rad: np.ndarray, e1_rad: np.ndarray
) -> list[StepSettling]:
    """Settling time of each axis after each target step.

    For step k at sample i_k, the window runs to the next step (or the run's end). The band
    of an axis is ``max(SETTLING_FRACTION * |step size of that axis|, SETTLING_FLOOR_RAD)``.
    The settling time is ``t[j] - t[i_k]`` for the first sample j of the window after which
    every sample of the window has ``|e1| <= band``: the last time |e1| leaves the band.

    Parameters
    ----------
    time_s : numpy.ndarray
        (n,) sample times, s.
    target_rad : numpy.ndarray
        (n, 3) targets y_d, rad.
    e1_rad : numpy.ndarray
        (n, 3) tracking errors, rad.

    Returns
    -------
    list of StepSettling
        One entry per step and axis, steps in time order, axes in :data:`AXES` order.
    """
    steps = step_indices(target_rad)
    ends = [*steps[1:], len(time_s)]
    result = []
    for start, end in zip(steps, ends, strict=True):
        for i, axis in enumerate(AXES):
            size = float(target_rad[start, i] - target_rad[start - 1, i])
            band = max(SETTLING_FRACTION * abs(size), SETTLING_FLOOR_RAD)
            outside = np.flatnonzero(np.abs(e1_rad[start:end, i]) > band)
            if outside.size == 0:
                settled: float | None = 0.0
            elif start + outside[-1] == end - 1:
                settled = None
            else:
                settled = float(time_s[start + outside[-1] + 1] - time_s[start])
            result.append(StepSettling(axis, float(time_s[start]), size, band, settled))
    return result


def saturation_times(
    time_s: np.ndarray, surface_rad: np.ndarray, limits_rad: np.ndarray = SURFACE_LIMITS_RAD
) -> dict[str, float]:
    """Time each surface spends at or beyond 99 % of its position limit.

    Sample i counts for ``t[i+1] - t[i]`` (the last sample for the step before it) when
    ``|surface[i]| >= SATURATION_FRACTION * limit``.

    Parameters
    ----------
    time_s : numpy.ndarray
        (n,) sample times, s.
    surface_rad : numpy.ndarray
        (n, 3) actual elevator, aileron, rudder deflections, rad.
    limits_rad : numpy.ndarray, optional
        (3,) position limits, rad (the plant's: 25, 21.5 and 30 deg).

    Returns
    -------
    dict of str to float
        Seconds at the limit per surface name.
    """
    at_limit = np.abs(surface_rad) >= SATURATION_FRACTION * np.asarray(limits_rad)
    dt = _sample_durations_s(time_s)
    return {name: float(dt[at_limit[:, i]].sum()) for i, name in enumerate(SURFACES)}


def _worst(steps: list[StepSettling], axis: str) -> float | None:
    times = [s.settling_time_s for s in steps if s.axis == axis]
    if not times or any(t is None for t in times):
        return None
    return max(t for t in times if t is not None)


def run_metrics(series: FlightSeries, label: str, role: str) -> dict[str, object]:
    """One run's table entry.

    Parameters
    ----------
    series : FlightSeries
        The run's time series.
    label : str
        The run's name in the table.
    role : str
        What the run stands for ("nominal", "tsmc", "baseline", ...).

    Returns
    -------
    dict
        ``label``, ``role``, ``axes`` (per axis: ``e1_rms_deg``, ``e1_peak_deg``,
        ``e1_ss_deg``, ``settling_time_s``), ``surfaces`` (per surface: ``iadu_deg``,
        ``saturation_s`` and the :data:`ACTIVITY_KEYS`) and ``steps`` (every
        :class:`StepSettling`, angles in deg).
    """
    base = tracking_metrics(
        series.time_s,
        series.e1_rad,
        series.command_rad,
        series.surface_rad,
        series.truth[:, 8],
        diverged=False,
    )
    steps = settling_times(series.time_s, series.target_rad, series.e1_rad)
    saturation = saturation_times(series.time_s, series.surface_rad)
    axes = {
        a: {
            "e1_rms_deg": base["e1_rms_deg"][a],
            "e1_peak_deg": base["e1_peak_deg"][a],
            "e1_ss_deg": base["e1_final_deg"][a],
            "settling_time_s": _worst(steps, a),
        }
        for a in AXES
    }
    surfaces = {
        s: {
            "iadu_deg": base["iadu_deg"][s],
            "saturation_s": saturation[s],
            **{key: base[key][s] for key in ACTIVITY_KEYS},
        }
        for s in SURFACES
    }
    step_rows = [
        {
            "axis": s.axis,
            "step_time_s": s.step_time_s,
            "step_size_deg": math.degrees(s.step_size_rad),
            "band_deg": math.degrees(s.band_rad),
            "settling_time_s": s.settling_time_s,
        }
        for s in steps
    ]
    return {"label": label, "role": role, "axes": axes, "surfaces": surfaces, "steps": step_rows}


def metrics_table(runs: Sequence[tuple[FlightSeries, str, str]]) -> dict[str, object]:
    """The table of several runs.

    Parameters
    ----------
    runs : sequence of (FlightSeries, str, str)
        Each run's series, label and role.

    Returns
    -------
    dict
        ``definitions`` (text of every column) and ``runs`` (:func:`run_metrics` each).
    """
    return {
        "definitions": DEFINITIONS,
        "runs": [run_metrics(series, label, role) for series, label, role in runs],
    }


def _fmt(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.{MD_DECIMALS}f}"


AXIS_COLUMNS = ("e1_rms_deg", "e1_peak_deg", "e1_ss_deg", "settling_time_s")
SURFACE_COLUMNS = ("iadu_deg", "saturation_s", *ACTIVITY_KEYS)


def table_markdown(table: dict[str, object]) -> str:
    """The table as Markdown: one row per run and axis, then one per run and surface.

    Parameters
    ----------
    table : dict
        As from :func:`metrics_table`.

    Returns
    -------
    str
        Two pipe tables; numbers with :data:`MD_DECIMALS` decimals, ``n/a`` for null.
    """
    runs = table["runs"]
    lines = [
        "## Tracking per axis",
        "",
        "| run | role | axis | " + " | ".join(AXIS_COLUMNS) + " |",
        "|---|---|---|" + "---:|" * len(AXIS_COLUMNS),
    ]
    for run in runs:
        for axis, row in run["axes"].items():
            cells = " | ".join(_fmt(row[c]) for c in AXIS_COLUMNS)
            lines.append(f"| {run['label']} | {run['role']} | {axis} | {cells} |")
    lines += [
        "",
        "## Control activity per surface",
        "",
        "| run | role | surface | " + " | ".join(SURFACE_COLUMNS) + " |",
        "|---|---|---|" + "---:|" * len(SURFACE_COLUMNS),
    ]
    for run in runs:
        for surface, row in run["surfaces"].items():
            cells = " | ".join(_fmt(row[c]) for c in SURFACE_COLUMNS)
            lines.append(f"| {run['label']} | {run['role']} | {surface} | {cells} |")
    lines += ["", "## Definitions", ""]
    lines += [f"- `{key}`: {text}" for key, text in table["definitions"].items()]
    return "\n".join(lines) + "\n"


def _finite(value: object) -> object:
    """The same structure with NaN and infinities as ``None`` (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_table(table: dict[str, object], out_dir: Path | str) -> tuple[Path, Path]:
    """Write ``metrics_table.json`` and ``metrics_table.md``.

    Parameters
    ----------
    table : dict
        As from :func:`metrics_table`.
    out_dir : Path or str
        Folder (created if missing).

    Returns
    -------
    tuple of Path
        The JSON file and the Markdown file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / "metrics_table.json", out / "metrics_table.md"
    json_path.write_text(json.dumps(_finite(table), indent=1, allow_nan=False) + "\n")
    md_path.write_text(table_markdown(table))
    return json_path, md_path
