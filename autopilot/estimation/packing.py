"""The EKF kernels' records and their flat packing, for cheap compiled calls.

A numba call that receives NamedTuples of arrays pays several microseconds per call to
type and unbox them. The per-frame entry (:func:`autopilot.estimation.fusion.fuse_frame`)
therefore takes flat float64 vectors, and rebuilds the records inside compiled code,
where that costs nothing; every kernel below it reads parameters and samples by name.
The ``PR_*`` and ``MZ_*`` layouts of :mod:`autopilot.estimation.layout` are read here
and nowhere else.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from autopilot.estimation.layout import (
    MZ_ACCEL,
    MZ_BARO_P,
    MZ_BARO_T,
    MZ_GPS_AGE,
    MZ_GPS_P,
    MZ_GPS_V,
    MZ_GYRO,
    MZ_MAG,
    MZ_PITOT,
    MZ_VANES,
    N_MEAS,
    N_PARAMS,
    N_SOURCES,
    PR_ACCEL_NOISE,
    PR_ACCEL_WALK,
    PR_BARO_BIAS_SIGMA_M,
    PR_BARO_PA,
    PR_BARO_T_SIGMA,
    PR_BARO_WALK,
    PR_FIELD,
    PR_GATE,
    PR_GPS_POS_H,
    PR_GPS_POS_V,
    PR_GPS_VEL_H,
    PR_GPS_VEL_V,
    PR_GRAVITY,
    PR_GYRO_NOISE,
    PR_GYRO_WALK,
    PR_MAG,
    PR_MAG_WALK,
    PR_PITOT_PA,
    PR_POS_RESET_SIGMA_M,
    PR_VANE,
    PR_VANE_TAU,
    PR_WIND_WALK_H,
    PR_WIND_WALK_V,
    Source,
)
from autopilot.messages import FloatArray, SensorFrame


class KernelParams(NamedTuple):
    """What the EKF kernels read of :class:`~autopilot.estimation.types.EkfParams` (SI)."""

    gravity_m_s2: float  #: gravity along NED down, m/s^2
    earth_field_ned_gauss: FloatArray  #: (3,) earth magnetic field, gauss, NED
    gyro_noise_density: float  #: gyro white noise, rad/s/sqrt(Hz)
    accel_noise_density: float  #: accelerometer white noise, m/s^2/sqrt(Hz)
    gyro_bias_walk: float  #: gyro-bias random walk, rad/s/sqrt(s)
    accel_bias_walk: float  #: accelerometer-bias random walk, m/s^2/sqrt(s)
    wind_walk_horizontal: float  #: wind random walk north/east, m/s/sqrt(s)
    wind_walk_vertical: float  #: wind random walk down, m/s/sqrt(s)
    baro_bias_walk: float  #: baro altitude-bias random walk, m/sqrt(s)
    gps_position_horizontal_sigma_m: float  #: GPS north/east noise, m
    gps_position_vertical_sigma_m: float  #: GPS down noise, m
    gps_velocity_horizontal_sigma_m_s: float  #: GPS north/east velocity noise, m/s
    gps_velocity_vertical_sigma_m_s: float  #: GPS down velocity noise, m/s
    baro_pressure_sigma_pa: float  #: static-pressure noise, Pa
    mag_sigma_gauss: float  #: magnetometer noise per axis, gauss
    pitot_sigma_pa: float  #: impact-pressure noise, Pa
    vane_sigma_rad: float  #: vane noise, rad
    gate_nis: FloatArray  #: (7,) NIS gate by measurement dimension (index = dimension)
    position_reset_sigma_m: float  #: position sigma after the first-fix reset, m
    baro_bias_reset_sigma_m: float  #: baro-bias sigma after the first-fix reset, m
    mag_bias_walk: float  #: magnetometer-bias random walk, gauss/sqrt(s)
    baro_temperature_sigma_k: float  #: baro temperature noise, K (enters the pitot's R)
    vane_time_constant_s: float  #: vane lag time constant, s


class FrameSamples(NamedTuple):
    """One sensor frame as the kernels read it (NaN where a source has no new sample)."""

    gyro_rad_s: FloatArray  #: (3,) angular rate, rad/s, FRD
    accel_m_s2: FloatArray  #: (3,) specific force, m/s^2, FRD
    mag_b_gauss: FloatArray  #: (3,) magnetic field, gauss, FRD
    baro_pressure_pa: float  #: static pressure, Pa
    baro_temperature_k: float  #: air temperature, K
    pitot_pa: float  #: impact pressure, Pa
    vanes_rad: FloatArray  #: (2,) alpha, beta, rad
    gps_position_ned_m: FloatArray  #: (3,) position, m, NED
    gps_velocity_ned_m_s: FloatArray  #: (3,) velocity, m/s, NED
    gps_age_s: float  #: frame time minus fix time, s


def pack_params(p: KernelParams) -> FloatArray:
    """Flatten :class:`KernelParams` into the layout ``PR_*``, read-only.

    Parameters
    ----------
    p : KernelParams
        What the kernels read of the filter parameters, SI.

    Returns
    -------
    numpy.ndarray
        (N_PARAMS,) the fields at their ``PR_*`` indices; not writeable.
    """
    packed = np.zeros(N_PARAMS)
    packed[PR_GRAVITY] = p.gravity_m_s2
    packed[PR_FIELD] = p.earth_field_ned_gauss
    packed[PR_GYRO_NOISE] = p.gyro_noise_density
    packed[PR_ACCEL_NOISE] = p.accel_noise_density
    packed[PR_GYRO_WALK] = p.gyro_bias_walk
    packed[PR_ACCEL_WALK] = p.accel_bias_walk
    packed[PR_WIND_WALK_H] = p.wind_walk_horizontal
    packed[PR_WIND_WALK_V] = p.wind_walk_vertical
    packed[PR_BARO_WALK] = p.baro_bias_walk
    packed[PR_GPS_POS_H] = p.gps_position_horizontal_sigma_m
    packed[PR_GPS_POS_V] = p.gps_position_vertical_sigma_m
    packed[PR_GPS_VEL_H] = p.gps_velocity_horizontal_sigma_m_s
    packed[PR_GPS_VEL_V] = p.gps_velocity_vertical_sigma_m_s
    packed[PR_BARO_PA] = p.baro_pressure_sigma_pa
    packed[PR_MAG] = p.mag_sigma_gauss
    packed[PR_PITOT_PA] = p.pitot_sigma_pa
    packed[PR_VANE] = p.vane_sigma_rad
    packed[PR_GATE] = p.gate_nis
    packed[PR_POS_RESET_SIGMA_M] = p.position_reset_sigma_m
    packed[PR_BARO_BIAS_SIGMA_M] = p.baro_bias_reset_sigma_m
    packed[PR_MAG_WALK] = p.mag_bias_walk
    packed[PR_BARO_T_SIGMA] = p.baro_temperature_sigma_k
    packed[PR_VANE_TAU] = p.vane_time_constant_s
    packed.setflags(write=False)
    return packed


@numba.njit(cache=True)
def unpack_params(a: FloatArray) -> KernelParams:
    """Rebuild :class:`KernelParams` from :func:`pack_params` output (compiled).

    Parameters
    ----------
    a : numpy.ndarray
        (N_PARAMS,) output of :func:`pack_params`.

    Returns
    -------
    KernelParams
        The record (its vector fields are copies).
    """
    return KernelParams(
        a[PR_GRAVITY],
        a[PR_FIELD].copy(),
        a[PR_GYRO_NOISE],
        a[PR_ACCEL_NOISE],
        a[PR_GYRO_WALK],
        a[PR_ACCEL_WALK],
        a[PR_WIND_WALK_H],
        a[PR_WIND_WALK_V],
        a[PR_BARO_WALK],
        a[PR_GPS_POS_H],
        a[PR_GPS_POS_V],
        a[PR_GPS_VEL_H],
        a[PR_GPS_VEL_V],
        a[PR_BARO_PA],
        a[PR_MAG],
        a[PR_PITOT_PA],
        a[PR_VANE],
        a[PR_GATE].copy(),
        a[PR_POS_RESET_SIGMA_M],
        a[PR_BARO_BIAS_SIGMA_M],
        a[PR_MAG_WALK],
        a[PR_BARO_T_SIGMA],
        a[PR_VANE_TAU],
    )


def pack_frame(frame: SensorFrame) -> tuple[FloatArray, FloatArray]:
    """Return the frame as the kernel's flat measurement vector and presence flags.

    Parameters
    ----------
    frame : SensorFrame
        One sensor frame.

    Returns
    -------
    meas, present : numpy.ndarray
        (N_MEAS,) layout ``MZ_*`` (NaN where absent); (N_SOURCES,) 1.0 where present.
    """
    meas = np.full(N_MEAS, np.nan)
    present = np.zeros(N_SOURCES)
    meas[MZ_GYRO] = frame.imu.omega_b_rad_s
    meas[MZ_ACCEL] = frame.imu.specific_force_b_m_s2
    if frame.mag is not None:
        meas[MZ_MAG] = frame.mag.field_b_gauss
        present[Source.MAG] = 1.0
    if frame.baro is not None:
        meas[MZ_BARO_P], meas[MZ_BARO_T] = (frame.baro.static_pressure_pa, frame.baro.temperature_k)
        present[Source.BARO] = 1.0
    if frame.pitot is not None:
        meas[MZ_PITOT] = frame.pitot.differential_pressure_pa
        present[Source.PITOT] = 1.0
    if frame.vanes is not None:
        meas[MZ_VANES] = (frame.vanes.alpha_rad, frame.vanes.beta_rad)
        present[Source.VANES] = 1.0
    if frame.gps is not None:
        meas[MZ_GPS_P] = frame.gps.position_ned_m
        meas[MZ_GPS_V] = frame.gps.velocity_ned_m_s
        meas[MZ_GPS_AGE] = (frame.imu.time_us - frame.gps.time_us) * 1e-6
        present[Source.GPS] = 1.0
    return meas, present


@numba.njit(cache=True)
def unpack_frame(meas: FloatArray) -> FrameSamples:
    """Rebuild :class:`FrameSamples` from :func:`pack_frame`'s vector (compiled).

    Parameters
    ----------
    meas : numpy.ndarray
        (N_MEAS,) measurement vector, layout ``MZ_*``, NaN where a sample is absent.

    Returns
    -------
    FrameSamples
        The samples by name (vector fields copied), NaN where absent.
    """
    return FrameSamples(
        meas[MZ_GYRO].copy(),
        meas[MZ_ACCEL].copy(),
        meas[MZ_MAG].copy(),
        meas[MZ_BARO_P],
        meas[MZ_BARO_T],
        meas[MZ_PITOT],
        meas[MZ_VANES].copy(),
        meas[MZ_GPS_P].copy(),
        meas[MZ_GPS_V].copy(),
        meas[MZ_GPS_AGE],
    )
