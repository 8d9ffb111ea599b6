"""Scenario files (``configs/scenarios/*.toml``): the trim to start from and the target schedule.

Targets are alpha, beta, phi in degrees in the file and radians past the loader. A value
of ``"trim"`` holds the trimmed value of that angle. Errors are the one line of every config
file, ``<file>: '<dotted.key>' <why>`` (:class:`simlink.config.ConfigError`).

Segments start at 0 s, in increasing ``start_s`` within ``[0, duration_s)`` (a segment that
starts at or after the end would never be flown). Every target lies inside the flight
computer's envelope (``[envelope]`` of ``configs/autopilot.toml``, :data:`ENVELOPE_DEG`),
which would refuse the upload otherwise; :func:`check_envelope` checks a scenario against
another envelope (an autopilot config with overrides).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from simlink.config import ConfigError, Table, default_config_path, load_toml, show_value

#: Largest |alpha|, |beta|, |phi| target, deg: the shipped flight computer's envelope
#: (``[envelope]`` of ``configs/autopilot.toml``; a test keeps the two equal).
ENVELOPE_DEG = (25.0, 10.0, 80.0)
_TARGET_KEYS = ("alpha_deg", "beta_deg", "phi_deg")


@dataclass(frozen=True, slots=True)
class Segment:
    """Targets held from ``start_s`` until the next segment; ``None`` means the trim value."""

    start_s: float  #: segment start, s
    alpha_rad: float | None  #: alpha target, rad (None: trim alpha)
    beta_rad: float | None  #: beta target, rad (None: trim beta)
    phi_rad: float | None  #: phi target, rad (None: trim phi)


@dataclass(frozen=True, slots=True)
class Scenario:
    """A validated scenario."""

    source: str  #: file it came from
    name: str  #: scenario name
    duration_s: float  #: simulated duration, s
    airspeed_m_s: float  #: trim airspeed, m/s
    altitude_m: float  #: trim altitude, m
    plant_loading: str  #: loading name in configs/plant.toml
    autopilot_loading: str  #: loading name in configs/autopilot.toml
    coefficient_scaling: bool  #: the paper's coefficient uncertainty
    moment_disturbance: bool  #: the paper's moment disturbance
    segments: tuple[Segment, ...]  #: the schedule, by start time

    def targets_rad(self, t_s: float, trim_rad: tuple[float, float, float]) -> np.ndarray:
        """The (alpha, beta, phi) target at ``t_s``, rad, (3,)."""
        current = self.segments[0]
        for seg in self.segments:
            if seg.start_s <= t_s:
                current = seg
        values = (current.alpha_rad, current.beta_rad, current.phi_rad)
        return np.array([trim_rad[i] if v is None else v for i, v in enumerate(values)])

    def with_uncertainty(self, on: bool) -> Scenario:
        """The same scenario with both uncertainties switched on or off."""
        return Scenario(
            self.source,
            self.name,
            self.duration_s,
            self.airspeed_m_s,
            self.altitude_m,
            self.plant_loading,
            self.autopilot_loading,
            on,
            on,
            self.segments,
        )


def _angle(seg: Table, key: str, limit_deg: float) -> float | None:
    value = seg.take(key)
    if value == "trim":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise seg.error(key, f'must be a finite angle in deg or "trim", got {show_value(value)}')
    if abs(value) > limit_deg:
        raise seg.error(key, _outside(limit_deg, value, "[envelope] of configs/autopilot.toml"))
    return math.radians(value)


def _outside(limit_deg: float, value_deg: float, envelope: str) -> str:
    return (
        f"must be in [-{show_value(limit_deg)}, {show_value(limit_deg)}] deg (the flight "
        f"computer's envelope, {envelope}), got {show_value(value_deg)}"
    )


def _segments(top: Table, duration_s: float) -> tuple[Segment, ...]:
    segments: list[Segment] = []
    for seg in top.tables("segment"):
        start_s = seg.number("start_s", 0.0)
        if not segments and start_s != 0.0:
            raise seg.error("start_s", f"must be 0 s (the schedule starts at 0), got {start_s}")
        if segments and not start_s > segments[-1].start_s:
            raise seg.error(
                "start_s",
                f"must be > {show_value(segments[-1].start_s)} s (the previous segment's "
                f"start: starts increase), got {show_value(start_s)}",
            )
        if not start_s < duration_s:
            raise seg.error(
                "start_s",
                f"must be < {show_value(duration_s)} s (duration_s: a segment starting at or "
                f"after the end is never flown), got {show_value(start_s)}",
            )
        angles = [
            _angle(seg, key, lim) for key, lim in zip(_TARGET_KEYS, ENVELOPE_DEG, strict=True)
        ]
        segments.append(Segment(start_s, *angles))
        seg.finish()
    return tuple(segments)


def check_envelope(
    scenario: Scenario, envelope_rad: tuple[float, float, float], envelope: str
) -> None:
    """Refuse a scenario with a target outside ``envelope_rad`` (one line naming the key).

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario.
    envelope_rad : tuple of float
        Largest |alpha|, |beta|, |phi| target the flight computer accepts, rad.
    envelope : str
        Where that envelope comes from, for the message (``"autopilot.toml with --set"``).

    Raises
    ------
    ConfigError
        ``<file>: 'segment[i].<angle>_deg' must be in [-L, L] deg (...), got V``.
    """
    for i, seg in enumerate(scenario.segments):
        values = (seg.alpha_rad, seg.beta_rad, seg.phi_rad)
        for key, value, limit in zip(_TARGET_KEYS, values, envelope_rad, strict=True):
            # 1e-9 rad: the limit in deg and back, not a looser bound
            if value is not None and abs(value) > limit + 1e-9:
                why = _outside(
                    round(math.degrees(limit), 9), round(math.degrees(value), 9), envelope
                )
                raise ConfigError(f"{scenario.source}: 'segment[{i}].{key}' {why}")


def parse_scenario(data: dict[str, Any], source: str) -> Scenario:
    """Validate parsed TOML into a :class:`Scenario`.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    source : str
        Where it came from (named in errors).

    Returns
    -------
    Scenario
        The validated scenario, angles in rad.

    Raises
    ------
    ConfigError
        On a missing, unknown, mistyped or out-of-range key, one line
        ``<file>: '<dotted.key>' <why>``; segments are named ``segment[i]`` from 0.
    """
    top = Table(data, source)
    name = top.text("name")
    duration_s = top.number("duration_s")
    if not (duration_s > 0.0 and math.isfinite(duration_s)):
        raise top.error("duration_s", f"must be > 0 s, got {show_value(duration_s)}")
    trim, unc = top.sub("trim"), top.sub("uncertainty")
    scenario = Scenario(
        source,
        name,
        duration_s,
        trim.number("airspeed_m_s", 50.0, 400.0),
        trim.number("altitude_m", 0.0, 15000.0),
        trim.text("plant_loading"),
        trim.text("autopilot_loading"),
        unc.boolean("coefficient_scaling"),
        unc.boolean("moment_disturbance"),
        _segments(top, duration_s),
    )
    for table in (trim, unc, top):
        table.finish()
    return scenario


def load_scenario(name_or_path: str) -> Scenario:
    """Load a scenario by name (``configs/scenarios/NAME.toml``) or by path.

    Parameters
    ----------
    name_or_path : str
        A shipped scenario's name (``"paper"``) or a ``.toml`` file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ConfigError
        If the file is absent or not TOML, or a key is missing, unknown or bad.
    """
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = default_config_path(f"scenarios/{name_or_path}.toml")
    return parse_scenario(load_toml(path), str(path))
