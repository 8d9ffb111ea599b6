"""Air-data sensors: barometer, pitot (impact pressure) and alpha/beta vanes.

- Barometer: static pressure + bias + noise; temperature + noise.
- Pitot: impact pressure ``q_c = p_t - p_s`` from static pressure and Mach (isentropic
  below Mach 1, Rayleigh pitot formula behind the normal shock above it) + bias + noise.
- Vanes: each vane follows the true angle through a first-order lag of time constant
  ``tau``, discretised exactly for an input held over each frame; the reading is the lag
  output + bias + noise. The lag runs every frame; the vane is read at its own rate.

References
----------
Anderson, *Modern Compressible Flow*, 3rd ed., eq. 3.30 (isentropic total pressure) and
eq. 8.80 (Rayleigh pitot-tube formula); gamma = 1.4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Normal draws one barometer sample takes: pressure noise, temperature noise.
BARO_DRAWS = 2
#: Normal draws one pitot sample takes: pressure noise.
PITOT_DRAWS = 1
#: Normal draws one vane sample takes: alpha noise, beta noise.
VANE_DRAWS = 2


def _validate(owner: str, period_us: int, **values: float) -> None:
    if period_us <= 0:
        raise ValueError(f"{owner} period_us must be > 0, got {period_us}")
    for name, value in values.items():
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{owner} {name} must be finite and >= 0, got {value}")


@dataclass(frozen=True, slots=True)
class BaroParams:
    """Error model of the static-pressure and temperature sensors."""

    period_us: int  #: sample period, us, a multiple of the IMU period
    pressure_noise_sigma_pa: float  #: per-sample white noise, Pa, >= 0
    pressure_bias_sigma_pa: float  #: turn-on bias sigma, Pa, >= 0
    temperature_noise_sigma_k: float  #: per-sample white noise, K, >= 0

    def __post_init__(self) -> None:
        _validate(
            "barometer",
            self.period_us,
            pressure_noise_sigma_pa=self.pressure_noise_sigma_pa,
            pressure_bias_sigma_pa=self.pressure_bias_sigma_pa,
            temperature_noise_sigma_k=self.temperature_noise_sigma_k,
        )


@dataclass(frozen=True, slots=True)
class PitotParams:
    """Error model of the differential-pressure (pitot minus static) sensor."""

    period_us: int  #: sample period, us, a multiple of the IMU period
    noise_sigma_pa: float  #: per-sample white noise, Pa, >= 0
    bias_sigma_pa: float  #: turn-on (zero-offset) bias sigma, Pa, >= 0

    def __post_init__(self) -> None:
        _validate(
            "pitot",
            self.period_us,
            noise_sigma_pa=self.noise_sigma_pa,
            bias_sigma_pa=self.bias_sigma_pa,
        )


@dataclass(frozen=True, slots=True)
class VaneParams:
    """Dynamics and error model of the alpha and beta vanes."""

    period_us: int  #: sample period, us, a multiple of the IMU period
    time_constant_s: float  #: first-order lag tau, s, >= 0 (0: no lag)
    noise_sigma_rad: float  #: per-sample white noise per vane, rad, >= 0
    bias_sigma_rad: float  #: turn-on (alignment) bias sigma per vane, rad, >= 0

    def __post_init__(self) -> None:
        _validate(
            "vane",
            self.period_us,
            time_constant_s=self.time_constant_s,
            noise_sigma_rad=self.noise_sigma_rad,
            bias_sigma_rad=self.bias_sigma_rad,
        )


def vane_lag_gain(dt_s: float, time_constant_s: float) -> float:
    """Gain ``1 - exp(-dt/tau)`` of the exactly discretised first-order lag.

    Parameters
    ----------
    dt_s : float
        Step over which the input is held, s, >= 0.
    time_constant_s : float
        Lag time constant tau, s, >= 0 (0: the output follows the input in one step).

    Returns
    -------
    float
        The gain k of the lag step ``x + k (u - x)``, in [0, 1].
    """
    if time_constant_s <= 0.0:
        return 1.0
    return -math.expm1(-dt_s / time_constant_s)
