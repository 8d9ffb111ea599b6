"""Boundary types of the flight computer: sensor samples in, estimate, target, surfaces out.

The estimate, the target and the surface command are the autopilot's own. The sensor
samples are the plant link's content, defined once in :mod:`simlink.samples` (the plant
produces them, the codec in ``autopilot/mavlink/codec/`` decodes them from the wire) and
named here with the rest. SI units and rad throughout; body axes
FRD, earth axes NED, quaternions body->NED ``[w, x, y, z]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from simlink.samples import (
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    VaneSample,
)

FloatArray = npt.NDArray[np.float64]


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


__all__ = [
    "AttitudeTarget",
    "BaroSample",
    "GpsSample",
    "ImuSample",
    "MagSample",
    "PitotSample",
    "SensorFrame",
    "StateEstimate",
    "SurfaceCommand",
    "VaneSample",
]
