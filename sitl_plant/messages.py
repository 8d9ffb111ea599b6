"""Boundary types of the plant: what goes into a step and what comes out of it.

The sensor samples a frame carries (:class:`SensorFrame` and its samples) are the plant
link's content, defined once in :mod:`simlink.samples` and named here with the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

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
from sitl_plant.dynamics import state_layout as sl

FloatArray = npt.NDArray[np.float64]


class InvalidCommandError(ValueError):
    """A control input that is NaN or infinite; it names the input."""


@dataclass(frozen=True, slots=True)
class ActuatorCommand:
    """Surface and throttle commands (book signs: +elevator trailing edge down)."""

    elevator_rad: float  #: commanded elevator, rad
    aileron_rad: float  #: commanded aileron, rad
    rudder_rad: float  #: commanded rudder, rad
    throttle_frac: float  #: throttle, 0-1

    def validated_array(self) -> FloatArray:
        """The command as a (N_COMMANDS,) array, after checking every input is finite.

        Raises
        ------
        InvalidCommandError
            If any input is NaN or infinite; the message names it.
        """
        values = (self.elevator_rad, self.aileron_rad, self.rudder_rad, self.throttle_frac)
        isfinite = math.isfinite
        if not (
            isfinite(values[0])
            and isfinite(values[1])
            and isfinite(values[2])
            and isfinite(values[3])
        ):
            for f, value in zip(fields(self), values, strict=True):
                if not isfinite(value):
                    raise InvalidCommandError(f"actuator command {f.name} is {value}; rejected")
        return np.array(values, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class PlantState:
    """The integrated state of the aircraft at ``time_us``.

    ``x`` is the packed working vector (layout in :mod:`sitl_plant.dynamics.state_layout`);
    read it through the named properties.
    """

    time_us: int  #: simulated time since the plant started, us
    x: FloatArray  #: (N_STATES,) packed state
    envelope_exceeded: bool = False  #: latched: alpha or beta has left the tables' range

    @property
    def quaternion_bn(self) -> FloatArray:
        """Attitude quaternion body->NED ``[w, x, y, z]``, (4,)."""
        return self.x[sl.QW : sl.QZ + 1].copy()

    @property
    def velocity_b_m_s(self) -> FloatArray:
        """Velocity relative to the air in body FRD, m/s, (3,)."""
        return self.x[sl.U : sl.W + 1].copy()

    @property
    def omega_b_rad_s(self) -> FloatArray:
        """Body angular rates (p, q, r), rad/s, (3,)."""
        return self.x[sl.P : sl.R + 1].copy()

    @property
    def position_ned_m(self) -> FloatArray:
        """Position north, east, down from the origin, m, (3,)."""
        return self.x[sl.NORTH : sl.DOWN + 1].copy()

    @property
    def power_pct(self) -> float:
        """Engine power level, percent."""
        return float(self.x[sl.POWER])

    @property
    def surfaces_rad(self) -> FloatArray:
        """Actual (elevator, aileron, rudder) deflections, rad, (3,)."""
        return self.x[sl.ELEVATOR : sl.RUDDER + 1].copy()

    @property
    def time_s(self) -> float:
        """Simulated time, s."""
        return self.time_us * 1e-6


@dataclass(frozen=True, slots=True)
class PlantOutputs:
    """What the state shows an observer: flow and Euler angles, rates, air data, loads."""

    time_us: int  #: simulated time, us
    alpha_rad: float  #: angle of attack, rad
    beta_rad: float  #: sideslip, rad
    phi_rad: float  #: roll, rad
    theta_rad: float  #: pitch, rad
    psi_rad: float  #: yaw, rad
    p_rad_s: float  #: body roll rate, rad/s
    q_rad_s: float  #: body pitch rate, rad/s
    r_rad_s: float  #: body yaw rate, rad/s
    airspeed_m_s: float  #: true airspeed, m/s
    altitude_m: float  #: altitude above the origin's sea level, m
    qbar_pa: float  #: dynamic pressure, Pa
    mach: float  #: Mach number
    density_kg_m3: float  #: air density, kg/m^3
    static_pressure_pa: float  #: static pressure, Pa
    specific_force_b_m_s2: FloatArray  #: (3,) (aero + thrust)/m, body FRD, m/s^2
    load_factor_normal_g: float  #: -Z/(m g), g (1 in level flight)
    load_factor_lateral_g: float  #: Y/(m g), g
    in_envelope: bool  #: alpha in -10..45 deg and |beta| <= 30 deg


# ---------------------------------------------------------------- sensors
@dataclass(frozen=True, slots=True)
class SensorTruth:
    """The physical quantities the sensors measure at one instant (all SI, true values).

    Built by the plant's runtime from the integrated state; the sensor cores add the
    errors. The plant flies in still air, so the air-relative and inertial velocities agree.
    """

    time_us: int  #: simulated time, us
    quaternion_bn: FloatArray  #: (4,) body->NED attitude [w, x, y, z]
    omega_b_rad_s: FloatArray  #: (3,) body rates p, q, r, rad/s, FRD
    omega_dot_b_rad_s2: FloatArray  #: (3,) body angular acceleration, rad/s^2, FRD
    specific_force_b_m_s2: FloatArray  #: (3,) (aero + thrust)/m at the c.g., m/s^2, FRD
    position_ned_m: FloatArray  #: (3,) position from the origin, m, NED
    velocity_ned_m_s: FloatArray  #: (3,) inertial velocity, m/s, NED
    static_pressure_pa: float  #: ambient static pressure, Pa
    temperature_k: float  #: ambient temperature, K
    mach: float  #: Mach number
    airspeed_m_s: float  #: true airspeed, m/s
    alpha_rad: float  #: angle of attack, rad
    beta_rad: float  #: sideslip, rad


__all__ = [
    "ActuatorCommand",
    "BaroSample",
    "GpsSample",
    "ImuSample",
    "InvalidCommandError",
    "MagSample",
    "PitotSample",
    "PlantOutputs",
    "PlantState",
    "SensorFrame",
    "SensorTruth",
    "VaneSample",
]
