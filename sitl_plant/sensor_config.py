"""Load ``configs/sensors.toml`` into the sensor suite's frozen parameter records.

Unknown, missing, mistyped and out-of-range keys are errors, one line
``<file>: '<dotted.key>' <why, with the unit>`` (:mod:`simlink.config`). The file's
datasheet units (deg/sqrt(h), deg/h, mg, deg, Hz, s) are converted here, once, into the SI
records of :mod:`sitl_plant.sensors`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from simlink.config import (
    ConfigError,
    Table,
    apply_overrides,
    default_config_path,
    load_toml,
    show_value,
)
from simlink.wire import STANDARD_GRAVITY_M_S2
from sitl_plant.messages import FloatArray
from sitl_plant.sensors.air_data import BaroParams, PitotParams, VaneParams
from sitl_plant.sensors.gps import GpsParams
from sitl_plant.sensors.imu import ImuParams
from sitl_plant.sensors.magnetometer import MagParams
from sitl_plant.sensors.suite import SensorParams
from sitl_plant.units import DEG_TO_RAD

_SQRT_H_PER_SQRT_S = 60.0  # sqrt(3600 s / 1 h)
_S_PER_H = 3600.0
_MG_TO_M_S2 = STANDARD_GRAVITY_M_S2 * 1e-3  # 1 mg in m/s^2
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


def _vector3(table: Table, key: str, low: float, high: float) -> FloatArray:
    return np.array(table.vector(key, 3, low, high), dtype=np.float64)


def _period_us(table: Table, frame_us: int | None = None) -> int:
    """The sample period of a ``rate_hz`` key, checked against the frame period."""
    rate_hz = table.number("rate_hz", 0.1, 10000.0)
    period = 1e6 / rate_hz
    if abs(period - round(period)) > 1e-6:
        raise table.error(
            "rate_hz",
            f"must give a period of a whole number of microseconds, got {show_value(rate_hz)}"
            f" Hz (period 1e6/{show_value(rate_hz)} = {period} us)",
        )
    if frame_us is not None and round(period) % frame_us:
        raise table.error(
            "rate_hz",
            f"must give a period that is a multiple of the IMU period {frame_us} us, got "
            f"{show_value(rate_hz)} Hz (period {round(period)} us)",
        )
    return round(period)


def _imu(t: Table) -> ImuParams:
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
        table.finish()
    return params


def _mag(t: Table, frame_us: int) -> MagParams:
    params = MagParams(
        _period_us(t, frame_us),
        _vector3(t, "earth_field_ned_gauss", -1.0, 1.0),
        t.number("noise_sigma_gauss", 0.0, 0.1),
        t.number("turn_on_bias_sigma_gauss", 0.0, 0.5),
    )
    t.finish()
    return params


def _baro(t: Table, frame_us: int) -> BaroParams:
    params = BaroParams(
        _period_us(t, frame_us),
        t.number("pressure_noise_sigma_pa", 0.0, 1000.0),
        t.number("pressure_bias_sigma_pa", 0.0, 5000.0),
        t.number("temperature_noise_sigma_k", 0.0, 10.0),
    )
    t.finish()
    return params


def _pitot(t: Table, frame_us: int) -> PitotParams:
    params = PitotParams(
        _period_us(t, frame_us),
        t.number("noise_sigma_pa", 0.0, 1000.0),
        t.number("bias_sigma_pa", 0.0, 1000.0),
    )
    t.finish()
    return params


def _vanes(t: Table, frame_us: int) -> VaneParams:
    params = VaneParams(
        _period_us(t, frame_us),
        t.number("time_constant_s", 0.0, 1.0),
        t.number("noise_sigma_deg", 0.0, 5.0) * DEG_TO_RAD,
        t.number("bias_sigma_deg", 0.0, 10.0) * DEG_TO_RAD,
    )
    t.finish()
    return params


def _gps(t: Table, frame_us: int) -> GpsParams:
    params = GpsParams(
        _period_us(t, frame_us),
        round(t.number("latency_s", 0.0, 2.0) * 1e6),
        t.number("position_horizontal_sigma_m", 0.0, 100.0),
        t.number("position_vertical_sigma_m", 0.0, 100.0),
        t.number("velocity_horizontal_sigma_m_s", 0.0, 10.0),
        t.number("velocity_vertical_sigma_m_s", 0.0, 10.0),
    )
    t.finish()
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
    top = Table(data, source)
    seed = top.integer("seed", 0, _MAX_SEED)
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
    top.finish()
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
    data = load_toml(file)
    if overrides:
        data = apply_overrides(data, overrides, str(file))
    return parse_sensor_config(data, str(file))
