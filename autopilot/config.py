"""Load ``configs/autopilot.toml`` into frozen dataclasses (the only reader of configs/).

Unknown and missing keys are errors (``ConfigError`` naming the file and the dotted
key). Keys ending in ``_deg``/``_deg_s`` are converted to rad and rad/s here, once; no
degree value exists past this module.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from autopilot.control.actuator_model import ActuatorModelParams
from autopilot.control.types import (
    BaselineGains,
    CommandFilterGains,
    NdoGains,
    NtdGains,
    OnboardModelParams,
    SurfaceLimits,
    TsmcGains,
)
from autopilot.data import load_morelli_coefficients
from autopilot.errors import ConfigError
from autopilot.estimation.types import EkfParams
from autopilot.flight.step import FlightLaw
from autopilot.runtime.failsafe import FailsafeTimes

__all__ = ["AutopilotConfig", "ConfigError", "default_config_path", "load_autopilot_config"]


@dataclass(frozen=True, slots=True)
class AutopilotConfig:
    """Validated flight-computer configuration."""

    controller: str  #: "tsmc" or "baseline"
    control_rate_hz: float  #: control law rate, Hz, [50, 1000]
    onboard_model: OnboardModelParams
    tsmc: TsmcGains
    baseline: BaselineGains
    actuator_model: ActuatorModelParams
    estimator: EkfParams
    failsafe: FailsafeTimes  #: link-loss thresholds, s of wall-clock silence
    envelope_rad: tuple[float, float, float]  #: largest accepted |alpha|, |beta|, |phi| target
    telemetry_rate_hz: float  #: ATTITUDE, VFR_HUD, AOA_SSA, status to the GCS, Hz, [1, 250]

    @property
    def control_step_s(self) -> float:
        """Control step, s."""
        return 1.0 / self.control_rate_hz


class _Section:
    """Strict view of one TOML table: every key must be taken, no key may be left."""

    def __init__(self, data: Any, name: str, file: str) -> None:
        if not isinstance(data, dict):
            raise ConfigError(f"{file}: [{name}] must be a table")
        self._data, self._name, self._file = data, name, file
        self._taken: set[str] = set()

    def _key(self, key: str) -> str:
        return f"{self._name}.{key}" if self._name else key

    def take(self, key: str) -> Any:
        if key not in self._data:
            raise ConfigError(f"{self._file}: missing key '{self._key(key)}'")
        self._taken.add(key)
        return self._data[key]

    def number(self, key: str) -> float:
        value = self.take(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{self._file}: '{self._key(key)}' must be a number")
        return float(value)

    def vector3(self, key: str) -> np.ndarray:
        value = self.take(key)
        if not isinstance(value, list) or len(value) != 3:
            raise ConfigError(f"{self._file}: '{self._key(key)}' must be a list of 3 numbers")
        return np.array(value, dtype=np.float64)

    def sub(self, key: str) -> _Section:
        return _Section(self.take(key), self._key(key), self._file)

    def finish(self) -> None:
        unknown = sorted(set(self._data) - self._taken)
        if unknown:
            raise ConfigError(f"{self._file}: unknown key '{self._key(unknown[0])}'")

    def error(self, key: str, why: str) -> ConfigError:
        return ConfigError(f"{self._file}: '{self._key(key)}' {why}")


def _onboard_model(sec: _Section) -> OnboardModelParams:
    loading_name = sec.take("loading")
    loadings = sec.sub("loadings")
    chosen = None
    for name in list(loadings._data):
        entry = loadings.sub(name)
        values = (entry.number("mass_kg"), entry.number("xcg_frac_mac"))
        entry.finish()
        if name == loading_name:
            chosen = values
    loadings.finish()
    if chosen is None:
        raise sec.error("loading", f"names no [onboard_model.loadings.{loading_name}]")
    geo, inertia = sec.sub("geometry"), sec.sub("inertia")
    params = OnboardModelParams(
        mass_kg=chosen[0], xcg_frac_mac=chosen[1],
        ixx_kg_m2=inertia.number("ixx_kg_m2"), iyy_kg_m2=inertia.number("iyy_kg_m2"),
        izz_kg_m2=inertia.number("izz_kg_m2"), ixz_kg_m2=inertia.number("ixz_kg_m2"),
        engine_momentum_kg_m2_s=inertia.number("engine_momentum_kg_m2_s"),
        wing_area_m2=geo.number("wing_area_m2"), span_m=geo.number("span_m"),
        chord_m=geo.number("chord_m"), gravity_m_s2=sec.number("gravity_m_s2"),
        thrust_per_throttle_n=sec.number("thrust_per_throttle_n"),
        morelli_coefficients=load_morelli_coefficients())
    geo.finish()
    inertia.finish()
    sec.finish()
    return params


def _common(control: _Section) -> tuple[CommandFilterGains, NtdGains, NdoGains, SurfaceLimits]:
    cf, ntd, ndo, lim = (control.sub(k) for k in ("command_filter", "ntd", "ndo", "limits"))
    substeps = ntd.take("substeps")
    if not isinstance(substeps, int) or isinstance(substeps, bool):
        raise ntd.error("substeps", "must be an integer")
    out = (CommandFilterGains(cf.number("natural_frequency_rad_s"), cf.number("damping_ratio")),
           NtdGains(ntd.number("gamma"), ntd.number("delta"), substeps,
                    ntd.number("damping_ratio")),
           NdoGains(ndo.number("outer_gain_1_s"), ndo.number("inner_gain_1_s")),
           SurfaceLimits(math.radians(lim.number("elevator_deg")),
                         math.radians(lim.number("aileron_deg")),
                         math.radians(lim.number("rudder_deg"))))
    for sec in (cf, ntd, ndo, lim):
        sec.finish()
    return out


def _controllers(control: _Section) -> tuple[TsmcGains, BaselineGains]:
    common = _common(control)
    ts, bs = control.sub("tsmc"), control.sub("baseline")
    rho1, rho2 = ts.take("rho1"), ts.take("rho2")
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in (rho1, rho2)):
        raise ts.error("rho1", "and rho2 must be integers")
    tsmc = TsmcGains(
        k1=ts.vector3("k1"), k2=ts.vector3("k2"), k3=ts.vector3("k3"),
        surface_coefficient=ts.vector3("surface_coefficient"), rho1=rho1, rho2=rho2,
        e2dot_source=ts.take("e2dot_source"),
        e2dot_filter_tau_s=ts.number("e2dot_filter_tau_s"),
        rate_anti_windup_margin=ts.number("rate_anti_windup_margin"),
        command_filter=common[0], ntd=common[1], ndo=common[2], limits=common[3])
    baseline = BaselineGains(k1=bs.vector3("k1"), k2=bs.vector3("k2"),
                             command_filter=common[0], ntd=common[1], ndo=common[2],
                             limits=common[3])
    ts.finish()
    bs.finish()
    control.finish()
    return tsmc, baseline


def _check_ntd_step(ntd: NtdGains, control_rate_hz: float) -> None:
    """Refuse an NTD whose boundary-layer spring the sub-step cannot resolve.

    Inside the boundary layer the NTD is an oscillator at sqrt(gamma/delta); its
    semi-implicit Euler sub-step h = 1 / (rate substeps) is stable below h w = 2 and
    accurate below 1 (at h w = 3.2 it runs a limit cycle of |x2c'| ~ 17 rad/s^2).
    """
    h_w = math.sqrt(ntd.gamma / ntd.delta) / (control_rate_hz * ntd.substeps)
    if h_w >= 1.0:
        raise ConfigError(
            f"'control.ntd.gamma' / 'control.ntd.delta' / 'control.ntd.substeps': the "
            f"sub-step cannot resolve the boundary layer: h sqrt(gamma/delta) = {h_w:.2f} "
            f">= 1 at control_rate_hz = {control_rate_hz:g} (raise substeps or delta)")


def _actuator_model(sec: _Section, limits: SurfaceLimits) -> ActuatorModelParams:
    rates = np.radians([sec.number(f"{s}_rate_limit_deg_s")
                        for s in ("elevator", "aileron", "rudder")])
    params = ActuatorModelParams(sec.number("bandwidth_rad_s"), limits, rates)
    sec.finish()
    return params


def _estimator(sec: _Section) -> EkfParams:
    proc, meas, init = sec.sub("process"), sec.sub("measurement"), sec.sub("initial")
    history = sec.take("history_length")
    if not isinstance(history, int) or isinstance(history, bool):
        raise sec.error("history_length", "must be an integer")
    deg = math.radians
    params = EkfParams(
        gravity_m_s2=sec.number("gravity_m_s2"),
        earth_field_ned_gauss=sec.vector3("earth_field_ned_gauss"),
        gyro_noise_density_rad_s_rt_hz=deg(proc.number("gyro_noise_density_deg_s_rt_hz")),
        accel_noise_density_m_s2_rt_hz=proc.number("accel_noise_density_m_s2_rt_hz"),
        gyro_bias_walk_rad_s_rt_s=deg(proc.number("gyro_bias_walk_deg_s_rt_s")),
        accel_bias_walk_m_s2_rt_s=proc.number("accel_bias_walk_m_s2_rt_s"),
        wind_walk_horizontal_m_s_rt_s=proc.number("wind_walk_horizontal_m_s_rt_s"),
        wind_walk_vertical_m_s_rt_s=proc.number("wind_walk_vertical_m_s_rt_s"),
        baro_bias_walk_m_rt_s=proc.number("baro_bias_walk_m_rt_s"),
        mag_bias_walk_gauss_rt_s=proc.number("mag_bias_walk_gauss_rt_s"),
        gps_position_horizontal_sigma_m=meas.number("gps_position_horizontal_sigma_m"),
        gps_position_vertical_sigma_m=meas.number("gps_position_vertical_sigma_m"),
        gps_velocity_horizontal_sigma_m_s=meas.number("gps_velocity_horizontal_sigma_m_s"),
        gps_velocity_vertical_sigma_m_s=meas.number("gps_velocity_vertical_sigma_m_s"),
        baro_pressure_sigma_pa=meas.number("baro_pressure_sigma_pa"),
        baro_temperature_sigma_k=meas.number("baro_temperature_sigma_k"),
        mag_sigma_gauss=meas.number("mag_sigma_gauss"),
        pitot_sigma_pa=meas.number("pitot_sigma_pa"),
        vane_sigma_rad=deg(meas.number("vane_sigma_deg")),
        vane_time_constant_s=meas.number("vane_time_constant_s"),
        gate_probability=sec.number("gate_probability"),
        history_length=history,
        initial_tilt_sigma_rad=deg(init.number("tilt_sigma_deg")),
        initial_heading_sigma_rad=deg(init.number("heading_sigma_deg")),
        initial_velocity_sigma_m_s=init.number("velocity_sigma_m_s"),
        initial_position_sigma_m=init.number("position_sigma_m"),
        initial_gyro_bias_sigma_rad_s=deg(init.number("gyro_bias_sigma_deg_s")),
        initial_accel_bias_sigma_m_s2=init.number("accel_bias_sigma_m_s2"),
        initial_wind_sigma_m_s=init.number("wind_sigma_m_s"),
        initial_baro_bias_sigma_m=init.number("baro_bias_sigma_m"),
        initial_mag_bias_sigma_gauss=init.number("mag_bias_sigma_gauss"),
        steady_specific_force_error_m_s2=init.number("steady_specific_force_error_m_s2"),
        steady_rate_rad_s=deg(init.number("steady_rate_deg_s")))
    for part in (proc, meas, init, sec):
        part.finish()
    return params


def default_config_path(name: str = "autopilot.toml") -> Path:
    """Find a shipped config: ``./configs``, the source checkout, then the installed copy.

    Parameters
    ----------
    name : str
        File name inside ``configs/``.

    Returns
    -------
    Path
        The first existing candidate (the ``./configs`` one if none exists).
    """
    candidates = [Path.cwd() / "configs" / name,
                  Path(__file__).resolve().parent.parent / "configs" / name,
                  Path(sys.prefix) / "share" / "f16-tsmc-sitl" / "configs" / name]
    return next((c for c in candidates if c.is_file()), candidates[0])


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any], file: str) -> dict[str, Any]:
    """A copy of parsed TOML with dotted keys replaced (``{"a.b.c": 1}``).

    Parameters
    ----------
    data : dict
        Parsed TOML.
    overrides : dict
        Dotted key -> new value. The key must already exist in the file.
    file : str
        The file's name, for errors.

    Returns
    -------
    dict
        The updated copy (``data`` is not changed).

    Raises
    ------
    ConfigError
        If an override names a key the file does not have.
    """
    result = copy.deepcopy(data)
    for dotted, value in overrides.items():
        *parents, leaf = dotted.split(".")
        table = result
        for part in parents:
            table = table.get(part) if isinstance(table, dict) else None
            if not isinstance(table, dict):
                raise ConfigError(f"{file}: override '{dotted}': no table '{part}'")
        if leaf not in table:
            raise ConfigError(f"{file}: override '{dotted}': no such key")
        table[leaf] = value
    return result


def load_autopilot_config(path: Path | str | None = None,
                          overrides: dict[str, Any] | None = None) -> AutopilotConfig:
    """Read and validate the autopilot configuration.

    Parameters
    ----------
    path : pathlib.Path or str, optional
        TOML file; default ``configs/autopilot.toml`` of the checkout.
    overrides : dict, optional
        Dotted key -> value replacing keys of the file before validation.

    Returns
    -------
    AutopilotConfig
        Frozen, validated configuration in SI units.

    Raises
    ------
    ConfigError
        On a missing, unknown, mistyped or out-of-range key (message names file and key).
    """
    file = Path(path) if path is not None else default_config_path()
    try:
        with file.open("rb") as handle:
            data = tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{file}: {exc}") from exc
    if overrides:
        data = apply_overrides(data, overrides, str(file))
    try:
        root = _Section(data, "", str(file))
        controller = root.take("controller")
        if controller not in ("tsmc", "baseline"):
            raise root.error("controller", "must be 'tsmc' or 'baseline'")
        rate = root.number("control_rate_hz")
        if not 50 <= rate <= 1000:
            raise root.error("control_rate_hz", "must be in [50, 1000] Hz")
        model = _onboard_model(root.sub("onboard_model"))
        tsmc, baseline = _controllers(root.sub("control"))
        _check_ntd_step(tsmc.ntd, rate)
        actuators = _actuator_model(root.sub("actuator_model"), tsmc.limits)
        tsmc = dataclasses.replace(tsmc, servo_rate_gap_rad=actuators.rate_saturation_gap_rad)
        estimator = _estimator(root.sub("estimator"))
        failsafe, envelope = _failsafe(root.sub("failsafe")), _envelope(root.sub("envelope"))
        telemetry_hz = root.number("telemetry_rate_hz")
        if not 1 <= telemetry_hz <= 250:
            raise root.error("telemetry_rate_hz", "must be in [1, 250] Hz")
        root.finish()
    except ConfigError as exc:
        if str(file) in str(exc):
            raise
        raise ConfigError(f"{file}: {exc}") from exc
    return AutopilotConfig(controller, rate, model, tsmc, baseline, actuators, estimator,
                           failsafe, envelope, telemetry_hz)


def _failsafe(sec: _Section) -> FailsafeTimes:
    values = {k: sec.number(k) for k in ("sensor_hold_s", "sensor_wings_level_s",
                                          "gcs_hold_s", "gcs_wings_level_s")}
    sec.finish()
    for key, value in values.items():
        if not 0 < value <= 600:
            raise sec.error(key, "must be in (0, 600] s")
    if values["sensor_wings_level_s"] <= values["sensor_hold_s"]:
        raise sec.error("sensor_wings_level_s", "must exceed sensor_hold_s")
    if values["gcs_wings_level_s"] <= values["gcs_hold_s"]:
        raise sec.error("gcs_wings_level_s", "must exceed gcs_hold_s")
    return FailsafeTimes(**values)


def _envelope(sec: _Section) -> tuple[float, float, float]:
    limits = []
    for key, high in (("alpha_max_deg", 45.0), ("beta_max_deg", 30.0), ("phi_max_deg", 180.0)):
        value = sec.number(key)
        if not 0 < value <= high:
            raise sec.error(key, f"must be in (0, {high:g}] deg")
        limits.append(math.radians(value))
    sec.finish()
    return (limits[0], limits[1], limits[2])


def flight_law(config: AutopilotConfig, controller: str | None = None) -> FlightLaw:
    """The flight law a config describes.

    Parameters
    ----------
    config : AutopilotConfig
        A loaded config.
    controller : str, optional
        "tsmc", "baseline" (or its alias "backstepping"); default: the config's choice.

    Returns
    -------
    FlightLaw
        Controller, its packed gains, the onboard models and the EKF parameters.
    """
    name = controller or config.controller
    name = "baseline" if name == "backstepping" else name
    gains = config.tsmc.packed if name == "tsmc" else config.baseline.packed
    return FlightLaw(name, gains, config.onboard_model.packed,
                     config.onboard_model.morelli_coefficients, config.actuator_model.packed,
                     config.control_step_s, config.estimator)


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``KEY=VALUE`` command-line pairs into overrides (a value is read as TOML, else text).

    Raises
    ------
    ConfigError
        If an item has no ``=`` or no key.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected dotted.key=value")
        try:
            out[key.strip()] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = text.strip()
    return out
