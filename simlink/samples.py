"""The content of a plant-link sensor frame, in SI units: one definition for both sides.

What the plant's sensors produce and the flight computer's codec decodes from
``HIL_SENSOR``, ``HIL_GPS`` and ``AOA_SSA``. Both processes speak these; the wire format
itself (field names, scalings, frames) stays in each side's codec. SI units and rad; body
axes FRD, earth axes NED. Every sample carries the time it was taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One IMU reading: what a strapdown accelerometer triad and gyro triad report."""

    time_us: int  #: time the sample was taken, us
    specific_force_b_m_s2: FloatArray  #: (3,) measured specific force, m/s^2, FRD
    omega_b_rad_s: FloatArray  #: (3,) measured angular rate, rad/s, FRD


@dataclass(frozen=True, slots=True)
class MagSample:
    """One magnetometer reading."""

    time_us: int  #: time the sample was taken, us
    field_b_gauss: FloatArray  #: (3,) measured magnetic field, gauss, FRD


@dataclass(frozen=True, slots=True)
class BaroSample:
    """One barometer reading (static port)."""

    time_us: int  #: time the sample was taken, us
    static_pressure_pa: float  #: measured static pressure, Pa
    temperature_k: float  #: measured air temperature, K


@dataclass(frozen=True, slots=True)
class PitotSample:
    """One differential-pressure reading (pitot minus static, impact pressure q_c)."""

    time_us: int  #: time the sample was taken, us
    differential_pressure_pa: float  #: measured impact pressure q_c, Pa


@dataclass(frozen=True, slots=True)
class VaneSample:
    """One reading of the alpha and beta vanes."""

    time_us: int  #: time the sample was taken, us
    alpha_rad: float  #: measured angle of attack, rad
    beta_rad: float  #: measured sideslip, rad


@dataclass(frozen=True, slots=True)
class GpsSample:
    """One GPS fix; ``time_us`` is when it was taken, it arrives ``latency`` later."""

    time_us: int  #: time the fix is valid for, us
    position_ned_m: FloatArray  #: (3,) measured position from the plant's origin, m, NED
    velocity_ned_m_s: FloatArray  #: (3,) measured velocity, m/s, NED


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """Everything the sensors deliver at one sensor-frame time (the IMU rate).

    The IMU is always present; every other field is ``None`` unless that sensor produced a
    new sample in this frame (each runs at its own rate; GPS fixes arrive late by their
    latency, so ``gps.time_us`` may be older than ``time_us``).
    """

    time_us: int  #: time of the frame, us
    imu: ImuSample
    mag: MagSample | None = None
    baro: BaroSample | None = None
    pitot: PitotSample | None = None
    vanes: VaneSample | None = None
    gps: GpsSample | None = None
