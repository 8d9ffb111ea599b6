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

from sitl_plant.messages import BaroSample, FloatArray, PitotSample, SensorTruth, VaneSample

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


def impact_pressure_pa(static_pressure_pa: float, mach: float) -> float:
    """Impact pressure a pitot tube measures, ``q_c = p_t - p_s`` (gamma = 1.4).

    Parameters
    ----------
    static_pressure_pa : float
        Ambient static pressure p_s, Pa, > 0.
    mach : float
        Free-stream Mach number, >= 0.

    Returns
    -------
    float
        q_c, Pa: ``p_s ((1 + 0.2 M^2)^3.5 - 1)`` for M <= 1 (Anderson eq. 3.30); for
        M > 1 the total pressure behind the normal shock,
        ``p_s (1.2 M^2)^3.5 (6 / (7 M^2 - 1))^2.5 - p_s`` (Anderson eq. 8.80).
    """
    m2 = mach * mach
    if m2 <= 1.0:
        return static_pressure_pa * ((1.0 + 0.2 * m2) ** 3.5 - 1.0)  # type: ignore[no-any-return]  # numpy scalar arithmetic is untyped
    return static_pressure_pa * ((1.2 * m2) ** 3.5 * (6.0 / (7.0 * m2 - 1.0)) ** 2.5 - 1.0)  # type: ignore[no-any-return]  # numpy scalar arithmetic is untyped


def sample_barometer(
    truth: SensorTruth, bias_pa: float, params: BaroParams, z: FloatArray
) -> BaroSample:
    """One barometer reading.

    Parameters
    ----------
    truth : SensorTruth
        True static pressure and temperature at the sample time.
    bias_pa : float
        Pressure bias, Pa.
    params : BaroParams
        Error model.
    z : FloatArray
        (BARO_DRAWS,) standard-normal draws: pressure, temperature.

    Returns
    -------
    BaroSample
        The reading, taken at ``truth.time_us``.
    """
    z_pressure, z_temperature = z.tolist()
    return BaroSample(
        truth.time_us,
        truth.static_pressure_pa + bias_pa + params.pressure_noise_sigma_pa * z_pressure,
        truth.temperature_k + params.temperature_noise_sigma_k * z_temperature,
    )


def sample_pitot(
    truth: SensorTruth, bias_pa: float, params: PitotParams, z: FloatArray
) -> PitotSample:
    """One differential-pressure reading.

    Parameters
    ----------
    truth : SensorTruth
        True static pressure and Mach at the sample time.
    bias_pa : float
        Zero-offset bias, Pa.
    params : PitotParams
        Error model.
    z : FloatArray
        (PITOT_DRAWS,) standard-normal draw.

    Returns
    -------
    PitotSample
        The reading, taken at ``truth.time_us``.
    """
    q_c = impact_pressure_pa(truth.static_pressure_pa, truth.mach)
    return PitotSample(truth.time_us, q_c + bias_pa + params.noise_sigma_pa * float(z[0]))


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
        The gain k of :func:`step_vane_lag`, in [0, 1].
    """
    if time_constant_s <= 0.0:
        return 1.0
    return -math.expm1(-dt_s / time_constant_s)


def step_vane_lag(lag_rad: float, true_angle_rad: float, gain: float) -> float:
    """Advance a vane's lag by one step with the true angle held over the step.

    Parameters
    ----------
    lag_rad : float
        Vane angle now, rad.
    true_angle_rad : float
        True flow angle now, held over the step, rad.
    gain : float
        From :func:`vane_lag_gain`.

    Returns
    -------
    float
        Vane angle one step later, rad. Written ``x + k (u - x)`` so a vane that sits at
        the true angle stays there exactly.
    """
    return lag_rad + gain * (true_angle_rad - lag_rad)


def sample_vanes(
    time_us: int,
    lagged_rad: tuple[float, float],
    bias_rad: tuple[float, float],
    params: VaneParams,
    z: FloatArray,
) -> VaneSample:
    """One reading of the alpha and beta vanes.

    Parameters
    ----------
    time_us : int
        Sample time, us.
    lagged_rad : tuple of float
        Vane angles (alpha, beta) from the lag, rad.
    bias_rad : tuple of float
        Vane biases (alpha, beta), rad.
    params : VaneParams
        Error model.
    z : FloatArray
        (VANE_DRAWS,) standard-normal draws: alpha, beta.

    Returns
    -------
    VaneSample
        The reading.
    """
    z_alpha, z_beta = z.tolist()
    sigma = params.noise_sigma_rad
    return VaneSample(
        time_us,
        lagged_rad[0] + bias_rad[0] + sigma * z_alpha,
        lagged_rad[1] + bias_rad[1] + sigma * z_beta,
    )
