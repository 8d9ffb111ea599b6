"""The sensor suite: its state, its parameters, and one frame of samples per call.

Each call of :func:`sample_sensors` is one frame, at the IMU rate: the IMU is read every
frame, every other sensor when the frame time reaches its next-due time (which then moves
on by exactly one period, so the schedule never drifts). Random numbers are drawn in a
fixed order, one generator call per frame: IMU, then magnetometer, barometer, pitot,
vanes and GPS, each only if due. So the same seed gives the same samples bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sitl_plant.messages import FloatArray, GpsSample, SensorFrame, SensorTruth
from sitl_plant.sensors.air_data import (
    BARO_DRAWS,
    PITOT_DRAWS,
    VANE_DRAWS,
    BaroParams,
    PitotParams,
    VaneParams,
    sample_barometer,
    sample_pitot,
    sample_vanes,
    step_vane_lag,
    vane_lag_gain,
)
from sitl_plant.sensors.gps import GPS_DRAWS, GpsParams, deliver_gps_fix, take_gps_fix
from sitl_plant.sensors.imu import IMU_DRAWS, ImuParams, sample_imu
from sitl_plant.sensors.magnetometer import MAG_DRAWS, MagParams, sample_magnetometer

#: Normal draws of :func:`initial_sensor_state`, in order: gyro bias (3), accel bias (3),
#: magnetometer bias (3), barometer bias, pitot bias, vane biases (alpha, beta).
INITIAL_DRAWS = 13


@dataclass(frozen=True, slots=True)
class SensorParams:
    """Parameters of every sensor of the suite, one record per sensor."""

    imu: ImuParams  #: gyros and accelerometers; their period is the frame period
    mag: MagParams  #: magnetometer
    baro: BaroParams  #: static pressure and temperature
    pitot: PitotParams  #: impact pressure
    vanes: VaneParams  #: alpha and beta vanes
    gps: GpsParams  #: GPS receiver

    def __post_init__(self) -> None:
        frame_us = self.imu.period_us
        for name in ("mag", "baro", "pitot", "vanes", "gps"):
            period_us = getattr(self, name).period_us
            if period_us % frame_us:
                raise ValueError(
                    f"{name} period {period_us} us is not a multiple of the "
                    f"IMU period {frame_us} us"
                )


@dataclass(frozen=True, slots=True)
class SensorSuiteState:
    """What the suite remembers between frames: biases, vane lags, fixes in flight, schedule."""

    gyro_bias_b_rad_s: FloatArray  #: (3,) gyro bias, rad/s, body FRD
    accel_bias_b_m_s2: FloatArray  #: (3,) accelerometer bias, m/s^2, body FRD
    mag_bias_b_gauss: FloatArray  #: (3,) magnetometer bias, gauss, body FRD
    baro_bias_pa: float  #: static-pressure bias, Pa
    pitot_bias_pa: float  #: impact-pressure bias, Pa
    vane_bias_alpha_rad: float  #: alpha-vane bias, rad
    vane_bias_beta_rad: float  #: beta-vane bias, rad
    vane_lag_alpha_rad: float  #: alpha-vane angle (lag output) at the next frame, rad
    vane_lag_beta_rad: float  #: beta-vane angle (lag output) at the next frame, rad
    gps_pending: tuple[GpsSample, ...]  #: fixes taken, not yet delivered, oldest first
    next_mag_us: int  #: time the next magnetometer sample is due, us
    next_baro_us: int  #: time the next barometer sample is due, us
    next_pitot_us: int  #: time the next pitot sample is due, us
    next_vanes_us: int  #: time the next vane sample is due, us
    next_gps_us: int  #: time the next GPS fix is due to be taken, us


def initial_sensor_state(
    truth: SensorTruth, params: SensorParams, rng: np.random.Generator
) -> SensorSuiteState:
    """The suite at switch-on: biases drawn, vanes at the true angles, every sensor due.

    Parameters
    ----------
    truth : SensorTruth
        True quantities at switch-on; every sensor is first due at ``truth.time_us``.
    params : SensorParams
        Parameters of the suite.
    rng : numpy.random.Generator
        Source of the turn-on biases (:data:`INITIAL_DRAWS` normal draws).

    Returns
    -------
    SensorSuiteState
        The state to pass to the first :func:`sample_sensors` call.
    """
    z = rng.standard_normal(INITIAL_DRAWS)
    z_baro, z_pitot, z_alpha, z_beta = z[9:13].tolist()
    t = truth.time_us
    vane_sigma = params.vanes.bias_sigma_rad
    return SensorSuiteState(
        gyro_bias_b_rad_s=params.imu.gyro_bias_sigma_rad_s * z[0:3],
        accel_bias_b_m_s2=params.imu.accel_bias_sigma_m_s2 * z[3:6],
        mag_bias_b_gauss=params.mag.bias_sigma_gauss * z[6:9],
        baro_bias_pa=params.baro.pressure_bias_sigma_pa * z_baro,
        pitot_bias_pa=params.pitot.bias_sigma_pa * z_pitot,
        vane_bias_alpha_rad=vane_sigma * z_alpha,
        vane_bias_beta_rad=vane_sigma * z_beta,
        vane_lag_alpha_rad=truth.alpha_rad,
        vane_lag_beta_rad=truth.beta_rad,
        gps_pending=(),
        next_mag_us=t,
        next_baro_us=t,
        next_pitot_us=t,
        next_vanes_us=t,
        next_gps_us=t,
    )


def sample_sensors(
    state: SensorSuiteState, truth: SensorTruth, params: SensorParams, rng: np.random.Generator
) -> tuple[SensorSuiteState, SensorFrame]:
    """One sensor frame at ``truth.time_us``: the IMU, and every other sensor that is due.

    Parameters
    ----------
    state : SensorSuiteState
        The suite after the previous frame (or :func:`initial_sensor_state`).
    truth : SensorTruth
        True quantities now. Calls are one IMU period (``params.imu.period_us``) apart:
        the bias walks and vane lags step by that period.
    params : SensorParams
        Parameters of the suite.
    rng : numpy.random.Generator
        Source of the noise; advanced by one ``standard_normal`` call per frame.

    Returns
    -------
    SensorSuiteState
        The suite for the next frame.
    SensorFrame
        The samples of this frame; each carries the time it was taken (a GPS fix the
        time it is valid for, one latency before it arrives).
    """
    t = truth.time_us
    mag_due, baro_due = t >= state.next_mag_us, t >= state.next_baro_us
    pitot_due, vanes_due = t >= state.next_pitot_us, t >= state.next_vanes_us
    gps_due = t >= state.next_gps_us
    z = rng.standard_normal(
        IMU_DRAWS
        + MAG_DRAWS * mag_due
        + BARO_DRAWS * baro_due
        + PITOT_DRAWS * pitot_due
        + VANE_DRAWS * vanes_due
        + GPS_DRAWS * gps_due
    )
    imu, gyro_bias, accel_bias = sample_imu(
        truth, state.gyro_bias_b_rad_s, state.accel_bias_b_m_s2, params.imu, z[:IMU_DRAWS]
    )
    i = IMU_DRAWS
    mag = baro = pitot = vanes = None
    if mag_due:
        mag = sample_magnetometer(truth, state.mag_bias_b_gauss, params.mag, z[i : i + MAG_DRAWS])
        i += MAG_DRAWS
    if baro_due:
        baro = sample_barometer(truth, state.baro_bias_pa, params.baro, z[i : i + BARO_DRAWS])
        i += BARO_DRAWS
    if pitot_due:
        pitot = sample_pitot(truth, state.pitot_bias_pa, params.pitot, z[i : i + PITOT_DRAWS])
        i += PITOT_DRAWS
    if vanes_due:
        vanes = sample_vanes(
            t,
            (state.vane_lag_alpha_rad, state.vane_lag_beta_rad),
            (state.vane_bias_alpha_rad, state.vane_bias_beta_rad),
            params.vanes,
            z[i : i + VANE_DRAWS],
        )
        i += VANE_DRAWS
    pending = state.gps_pending
    if gps_due:
        pending = (*pending, take_gps_fix(truth, params.gps, z[i : i + GPS_DRAWS]))
    pending, gps = deliver_gps_fix(pending, t, params.gps.latency_us)
    gain = vane_lag_gain(params.imu.period_s, params.vanes.time_constant_s)
    next_state = SensorSuiteState(
        gyro_bias,
        accel_bias,
        state.mag_bias_b_gauss,
        state.baro_bias_pa,
        state.pitot_bias_pa,
        state.vane_bias_alpha_rad,
        state.vane_bias_beta_rad,
        step_vane_lag(state.vane_lag_alpha_rad, truth.alpha_rad, gain),
        step_vane_lag(state.vane_lag_beta_rad, truth.beta_rad, gain),
        pending,
        state.next_mag_us + params.mag.period_us * mag_due,
        state.next_baro_us + params.baro.period_us * baro_due,
        state.next_pitot_us + params.pitot.period_us * pitot_due,
        state.next_vanes_us + params.vanes.period_us * vanes_due,
        state.next_gps_us + params.gps.period_us * gps_due,
    )
    return next_state, SensorFrame(t, imu, mag, baro, pitot, vanes, gps)
