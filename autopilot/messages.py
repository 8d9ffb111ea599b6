"""Boundary types of the flight computer: sensor samples in, estimate, target, surfaces out.

These are the autopilot's own definitions. The plant has its own (``sitl_plant.messages``):
the two processes share only MAVLink, and the codecs in ``*/mavlink/codec.py`` are the one
place the wire format is turned into these types. SI units and rad throughout; body axes
FRD, earth axes NED, quaternions body->NED ``[w, x, y, z]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


# ---------------------------------------------------------------- sensor samples
@dataclass(frozen=True, slots=True)
class ImuSample:
    """One IMU reading."""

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
    """One barometer reading."""

    time_us: int  #: time the sample was taken, us
    static_pressure_pa: float  #: measured static pressure, Pa
    temperature_k: float  #: measured air temperature, K


@dataclass(frozen=True, slots=True)
class PitotSample:
    """One differential-pressure (impact pressure q_c) reading."""

    time_us: int  #: time the sample was taken, us
    differential_pressure_pa: float  #: measured impact pressure, Pa


@dataclass(frozen=True, slots=True)
class VaneSample:
    """One reading of the alpha and beta vanes."""

    time_us: int  #: time the sample was taken, us
    alpha_rad: float  #: measured angle of attack, rad
    beta_rad: float  #: measured sideslip, rad


@dataclass(frozen=True, slots=True)
class GpsSample:
    """One GPS fix in the autopilot's local frame (origin: home, down = -altitude MSL)."""

    time_us: int  #: time the fix is valid for (older than its arrival by the latency), us
    position_ned_m: FloatArray  #: (3,) position, m, NED; down = -altitude above MSL
    velocity_ned_m_s: FloatArray  #: (3,) velocity, m/s, NED


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """The samples that arrived with one sensor frame; only ``imu`` is always present."""

    time_us: int  #: time of the frame, us
    imu: ImuSample
    mag: MagSample | None = None
    baro: BaroSample | None = None
    pitot: PitotSample | None = None
    vanes: VaneSample | None = None
    gps: GpsSample | None = None


# ---------------------------------------------------------------- estimate
@dataclass(frozen=True, slots=True)
class StateEstimate:
    """What the estimator gives the controller, with the variances of its own belief."""

    time_us: int  #: time of the estimate, us
    alpha_rad: float  #: angle of attack, rad
    beta_rad: float  #: sideslip, rad
    phi_rad: float  #: roll, rad
    theta_rad: float  #: pitch, rad
    psi_rad: float  #: yaw, rad
    omega_b_rad_s: FloatArray  #: (3,) bias-corrected body rates p, q, r, rad/s
    airspeed_m_s: float  #: true airspeed, m/s
    altitude_m: float  #: altitude above MSL, m
    qbar_pa: float  #: dynamic pressure, Pa
    variance: FloatArray  #: (11,) variances of the fields above in order alpha..qbar (SI^2)
    healthy: bool = True  #: False if the estimate cannot be trusted (not initialised, NaN)


# ---------------------------------------------------------------- commands
@dataclass(frozen=True, slots=True)
class AttitudeTarget:
    """The ground station's target y_d for the attitude loop."""

    alpha_rad: float  #: angle-of-attack target, rad
    beta_rad: float  #: sideslip target, rad
    phi_rad: float  #: roll target, rad


@dataclass(frozen=True, slots=True)
class SurfaceCommand:
    """The flight computer's output for one control step (book signs)."""

    time_us: int  #: time_us of the sensor frame this answers
    elevator_rad: float  #: commanded elevator, rad (+ trailing edge down)
    aileron_rad: float  #: commanded aileron, rad
    rudder_rad: float  #: commanded rudder, rad
    throttle_frac: float  #: throttle, 0..1
