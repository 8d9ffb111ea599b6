"""Load ``configs/sensors.toml`` into the sensor suite's frozen parameter records.

Unknown, missing, mistyped and out-of-range keys are errors that name the file and the
dotted key. The file's datasheet units (deg/sqrt(h), deg/h, mg, deg, Hz, s) are converted
here, once, into the SI records of :mod:`sitl_plant.sensors`.
"""

from __future__ import annotations

import argparse
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sitl_plant.config import ConfigError, _Table, apply_overrides, default_config_path
from sitl_plant.messages import FloatArray
from sitl_plant.sensors.air_data import BaroParams, PitotParams, VaneParams
from sitl_plant.sensors.gps import GpsParams
from sitl_plant.sensors.imu import ImuParams
from sitl_plant.sensors.magnetometer import MagParams
from sitl_plant.sensors.suite import SensorParams
from sitl_plant.units import DEG_TO_RAD

_SQRT_H_PER_SQRT_S = 60.0  # sqrt(3600 s / 1 h)
_S_PER_H = 3600.0
_MG_TO_M_S2 = 9.80665e-3  # 1 mg in m/s^2 (standard gravity)
_MAX_SEED = 2**63 - 1


def seed_argument(text: str) -> int:
    """Type of a ``--seed`` option for argparse: an integer >= 0.

    The noise generator takes no other; the plant's and f16-sitl's command lines share it.
    """
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError("must be an integer >= 0")
    return value


@dataclass(frozen=True, slots=True)
class SensorConfig:
    """The validated contents of ``configs/sensors.toml``."""

    source: str  #: file the config was read from
    seed: int  #: seed of the noise generator, >= 0
    params: SensorParams  #: parameters of every sensor, SI

    @property
    def frame_period_us(self) -> int:
        """Sensor-frame period (the IMU's), us."""
        return self.params.imu.period_us


def _vector3(table: _Table, key: str, low: float, high: float) -> FloatArray:
    value = table.take(key, list)
    if len(value) != 3 or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        raise table.error(key, f"expected 3 numbers, got {value!r}")
    if not all(low <= v <= high and math.isfinite(v) for v in value):
        raise table.error(key, f"{value} outside [{low}, {high}]")
    return np.array(value, dtype=np.float64)


def _period_us(table: _Table, frame_us: int | None = None) -> int:
    """The sample period of a ``rate_hz`` key, checked against the frame period."""
    rate_hz = table.number("rate_hz", 0.1, 10000.0)
    period = 1e6 / rate_hz
    if abs(period - round(period)) > 1e-6:
        raise table.error(
            "rate_hz", f"1e6/{rate_hz} = {period} us is not a whole number of microseconds"
        )
    if frame_us is not None and round(period) % frame_us:
        raise table.error(
            "rate_hz",
            f"period {round(period)} us is not a multiple of the IMU period {frame_us} us",
        )
    return round(period)


def _imu(t: _Table) -> ImuParams:
    gyro, accel = t.sub("gyro"), t.sub("accel")
    params = ImuParams(
        period_us=_period_us(t),
        lever_arm_b_m=_vector3(t, "lever_arm_b_m", -20.0, 20.0),
        gyro_noise_density_rad_s_sqrt_hz=gyro.number("angle_random_walk_deg_sqrt_h", 0.0, 10.0)
        * DEG_TO_RAD
        / _SQRT_H_PER_SQRT_S,
        gyro_bias_sigma_rad_s=gyro.number("turn_on_bias_sigma_deg_h", 0.0, 36000.0)
        * DEG_TO_RAD
        / _S_PER_H,
        gyro_bias_walk_rad_s_sqrt_s=gyro.number("bias_walk_deg_h_sqrt_h", 0.0, 1000.0)
        * DEG_TO_RAD
        / _S_PER_H
        / _SQRT_H_PER_SQRT_S,
        gyro_resolution_rad_s=gyro.number("resolution_deg_s", 0.0, 1.0) * DEG_TO_RAD,
        accel_noise_density_m_s2_sqrt_hz=accel.number("velocity_random_walk_m_s_sqrt_h", 0.0, 10.0)
        / _SQRT_H_PER_SQRT_S,
        accel_bias_sigma_m_s2=accel.number("turn_on_bias_sigma_mg", 0.0, 1000.0) * _MG_TO_M_S2,
        accel_bias_walk_m_s2_sqrt_s=accel.number("bias_walk_mg_sqrt_h", 0.0, 100.0)
        * _MG_TO_M_S2
        / _SQRT_H_PER_SQRT_S,
        accel_resolution_m_s2=accel.number("resolution_m_s2", 0.0, 1.0),
    )
    for table in (gyro, accel, t):
        table.done()
    return params


def _mag(t: _Table, frame_us: int) -> MagParams:
    params = MagParams(
        _period_us(t, frame_us),
        _vector3(t, "earth_field_ned_gauss", -1.0, 1.0),
        t.number("noise_sigma_gauss", 0.0, 0.1),
        t.number("turn_on_bias_sigma_gauss", 0.0, 0.5),
    )
    t.done()
    return params


def _baro(t: _Table, frame_us: int) -> BaroParams:
    params = BaroParams(
        _period_us(t, frame_us),
        t.number("pressure_noise_sigma_pa", 0.0, 1000.0),
        t.number("pressure_bias_sigma_pa", 0.0, 5000.0),
        t.number("temperature_noise_sigma_k", 0.0, 10.0),
    )
    t.done()
    return params


def _pitot(t: _Table, frame_us: int) -> PitotParams:
    params = PitotParams(
        _period_us(t, frame_us),
        t.number("noise_sigma_pa", 0.0, 1000.0),
        t.number("bias_sigma_pa", 0.0, 1000.0),
    )
    t.done()
    return params


def _vanes(t: _Table, frame_us: int) -> VaneParams:
    params = VaneParams(
        _period_us(t, frame_us),
        t.number("time_constant_s", 0.0, 1.0),
        t.number("noise_sigma_deg", 0.0, 5.0) * DEG_TO_RAD,
        t.number("bias_sigma_deg", 0.0, 10.0) * DEG_TO_RAD,
    )
    t.done()
    return params


def _gps(t: _Table, frame_us: int) -> GpsParams:
    params = GpsParams(
        _period_us(t, frame_us),
        round(t.number("latency_s", 0.0, 2.0) * 1e6),
        t.number("position_horizontal_sigma_m", 0.0, 100.0),
        t.number("position_vertical_sigma_m", 0.0, 100.0),
        t.number("velocity_horizontal_sigma_m_s", 0.0, 10.0),
        t.number("velocity_vertical_sigma_m_s", 0.0, 10.0),
    )
    t.done()
    return params


def parse_sensor_config(data: dict[str, Any], source: str) -> SensorConfig:
    """Validate parsed TOML into a :class:`SensorConfig`.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    source : str
        Where it came from (named in errors).

    Returns
    -------
    SensorConfig
        The validated config, in SI.

    Raises
    ------
    ConfigError
        On a missing, unknown, mistyped or out-of-range key (the message names file and
        dotted key).
    """
    top = _Table(data, Path(source))
    seed = top.take("seed", int)
    if not 0 <= seed <= _MAX_SEED:
        raise top.error("seed", f"{seed} outside [0, {_MAX_SEED}]")
    imu = _imu(top.sub("imu"))
    frame_us = imu.period_us
    try:
        params = SensorParams(
            imu,
            _mag(top.sub("mag"), frame_us),
            _baro(top.sub("baro"), frame_us),
            _pitot(top.sub("pitot"), frame_us),
            _vanes(top.sub("vanes"), frame_us),
            _gps(top.sub("gps"), frame_us),
        )
    except ValueError as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{source}: {exc}") from None
    top.done()
    return SensorConfig(source, seed, params)


def load_sensor_config(
    path: str | Path | None = None, overrides: dict[str, Any] | None = None
) -> SensorConfig:
    """Read and validate a sensor config (default: the shipped ``configs/sensors.toml``).

    Parameters
    ----------
    path : str or Path, optional
        The file.
    overrides : dict, optional
        Dotted key -> value replacing keys of the file before validation, e.g.
        ``{"gps.latency_s": 0.2}``.

    Returns
    -------
    SensorConfig
        The validated config.

    Raises
    ------
    ConfigError
        If the file is absent or not TOML, an override names a key the file lacks, or a
        key is missing, unknown, mistyped or out of range.
    """
    file = Path(path) if path is not None else default_config_path("sensors.toml")
    try:
        data = tomllib.loads(file.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{file}: no such config file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file}: not valid TOML: {exc}") from None
    if overrides:
        data = apply_overrides(data, overrides, str(file))
    return parse_sensor_config(data, str(file))
