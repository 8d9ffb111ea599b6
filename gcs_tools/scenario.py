"""Scenario files (``configs/scenarios/*.toml``): the trim to start from and the target schedule.

Targets are alpha, beta, phi in degrees in the file and radians past the loader. A value
of ``"trim"`` holds the trimmed value of that angle.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


class ScenarioError(ValueError):
    """A scenario file is missing a key, has an unknown one, or a bad value."""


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


def _take(table: dict[str, Any], key: str, kind: type, where: str) -> Any:
    if key not in table:
        raise ScenarioError(f"{where}: missing key '{key}'")
    value = table[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise ScenarioError(f"{where}: key '{key}': expected {kind.__name__}, got {value!r}")
    return value


def _no_extra(table: dict[str, Any], known: set[str], where: str) -> None:
    extra = sorted(set(table) - known)
    if extra:
        raise ScenarioError(f"{where}: unknown key '{extra[0]}'")


def _angle(seg: dict[str, Any], key: str, where: str) -> float | None:
    value = seg.get(key)
    if value == "trim":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{where}: key '{key}': expected degrees or \"trim\", got {value!r}")
    return math.radians(value)


def parse_scenario(data: dict[str, Any], source: str) -> Scenario:
    """Validate parsed TOML into a :class:`Scenario` (errors name the file and key)."""
    _no_extra(data, {"name", "duration_s", "trim", "uncertainty", "segment"}, source)
    trim = _take(data, "trim", dict, source)
    unc = _take(data, "uncertainty", dict, source)
    _no_extra(
        trim,
        {"airspeed_m_s", "altitude_m", "plant_loading", "autopilot_loading"},
        f"{source} [trim]",
    )
    _no_extra(unc, {"coefficient_scaling", "moment_disturbance"}, f"{source} [uncertainty]")
    segments = []
    for k, seg in enumerate(_take(data, "segment", list, source)):
        where = f"{source} [[segment]] #{k + 1}"
        _no_extra(seg, {"start_s", "alpha_deg", "beta_deg", "phi_deg"}, where)
        for key in ("alpha_deg", "beta_deg", "phi_deg"):
            if key not in seg:
                raise ScenarioError(f"{where}: missing key '{key}'")
        segments.append(
            Segment(
                _take(seg, "start_s", float, where),
                _angle(seg, "alpha_deg", where),
                _angle(seg, "beta_deg", where),
                _angle(seg, "phi_deg", where),
            )
        )
    if not segments or segments[0].start_s != 0.0:
        raise ScenarioError(f"{source}: the first [[segment]] must start at start_s = 0")
    if any(b.start_s <= a.start_s for a, b in zip(segments, segments[1:], strict=False)):
        raise ScenarioError(f"{source}: [[segment]] start_s must increase")
    duration = _take(data, "duration_s", float, source)
    if not duration > 0.0:
        raise ScenarioError(f"{source}: key 'duration_s' must be > 0")
    return Scenario(
        source,
        _take(data, "name", str, source),
        duration,
        _take(trim, "airspeed_m_s", float, f"{source} [trim]"),
        _take(trim, "altitude_m", float, f"{source} [trim]"),
        _take(trim, "plant_loading", str, f"{source} [trim]"),
        _take(trim, "autopilot_loading", str, f"{source} [trim]"),
        _take(unc, "coefficient_scaling", bool, f"{source} [uncertainty]"),
        _take(unc, "moment_disturbance", bool, f"{source} [uncertainty]"),
        tuple(segments),
    )


def load_scenario(name_or_path: str) -> Scenario:
    """Load a scenario by name (``configs/scenarios/NAME.toml``) or by path."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        from sitl_plant.config import default_config_path

        path = default_config_path(f"scenarios/{name_or_path}.toml")
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return parse_scenario(data, str(path))
