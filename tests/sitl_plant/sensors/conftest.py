"""Fixtures of the sensor tests: the shipped sensor parameters, a quiet suite, a truth.

The tests drive the production path: :func:`~sitl_plant.sensors.suite.sample_sensors`
with a seeded generator, or, where a test needs to choose the standard-normal draws of a
frame, the compiled kernel itself (:func:`frame_with_draws`) on draws laid out by
:func:`draws` in the order the suite documents.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sitl_plant.messages import SensorFrame, SensorTruth
from sitl_plant.sensors import compiled as sc
from sitl_plant.sensors.suite import (
    SensorParams,
    SensorSuiteState,
    initial_sensor_state,
    pack_sensors,
    samples_of,
    sensor_constants,
    truth_vectors,
    unpack_sensors,
)

from ...conftest import CONFIGS  # noqa: TID252

FRAME_US = 4000  # the shipped IMU period (250 Hz)


@pytest.fixture(scope="session")
def sensor_config():
    from sitl_plant.sensor_config import load_sensor_config

    return load_sensor_config(CONFIGS / "sensors.toml")


@pytest.fixture(scope="session")
def shipped_params(sensor_config) -> SensorParams:
    return sensor_config.params


def silence(params: SensorParams) -> SensorParams:
    """The same suite with every noise, bias and bias walk set to zero."""
    r = dataclasses.replace
    return r(
        params,
        imu=r(
            params.imu,
            gyro_noise_density_rad_s_sqrt_hz=0.0,
            gyro_bias_sigma_rad_s=0.0,
            gyro_bias_walk_rad_s_sqrt_s=0.0,
            accel_noise_density_m_s2_sqrt_hz=0.0,
            accel_bias_sigma_m_s2=0.0,
            accel_bias_walk_m_s2_sqrt_s=0.0,
        ),
        mag=r(params.mag, noise_sigma_gauss=0.0, bias_sigma_gauss=0.0),
        baro=r(
            params.baro,
            pressure_noise_sigma_pa=0.0,
            pressure_bias_sigma_pa=0.0,
            temperature_noise_sigma_k=0.0,
        ),
        pitot=r(params.pitot, noise_sigma_pa=0.0, bias_sigma_pa=0.0),
        vanes=r(params.vanes, noise_sigma_rad=0.0, bias_sigma_rad=0.0),
        gps=r(
            params.gps,
            position_horizontal_sigma_m=0.0,
            position_vertical_sigma_m=0.0,
            velocity_horizontal_sigma_m_s=0.0,
            velocity_vertical_sigma_m_s=0.0,
        ),
    )


@pytest.fixture(scope="session")
def quiet_params(shipped_params) -> SensorParams:
    return silence(shipped_params)


def make_truth(time_us: int = 0, **changes) -> SensorTruth:
    """A cruise-like truth (4000 m, Mach 0.6, banked and pitching), fields replaceable."""
    half_yaw, half_pitch = np.radians(30.0) / 2, np.radians(3.0) / 2
    quaternion = np.array(
        [
            np.cos(half_yaw) * np.cos(half_pitch),
            -np.sin(half_yaw) * np.sin(half_pitch),
            np.cos(half_yaw) * np.sin(half_pitch),
            np.sin(half_yaw) * np.cos(half_pitch),
        ]
    )
    values = dict(
        time_us=time_us,
        quaternion_bn=quaternion,
        omega_b_rad_s=np.array([0.05, -0.02, 0.01]),
        omega_dot_b_rad_s2=np.array([0.3, 0.1, -0.2]),
        specific_force_b_m_s2=np.array([0.8, 0.1, -9.9]),
        position_ned_m=np.array([1200.0, -300.0, -4000.0]),
        velocity_ned_m_s=np.array([173.0, 100.0, -2.0]),
        static_pressure_pa=61640.2,
        temperature_k=262.15,
        mach=0.6,
        airspeed_m_s=194.8,
        alpha_rad=0.046,
        beta_rad=-0.003,
    )
    values.update(changes)
    return SensorTruth(**values)


#: Standard-normal draws each sensor takes in a frame, in the order the suite documents:
#: the IMU every frame (gyro noise 3, accel noise 3, gyro walk 3, accel walk 3), then the
#: magnetometer (3), barometer (pressure, temperature), pitot (1), vanes (alpha, beta) and
#: GPS (position N, E, D, velocity N, E, D), each only if due. Written out here, not taken
#: from the code, so a kernel that takes other draws fails the cursor check below.
DRAWS = {"imu": 12, "mag": 3, "baro": 2, "pitot": 1, "vanes": 2, "gps": 6}


def switch_on(truth: SensorTruth, params: SensorParams, **changes) -> SensorSuiteState:
    """The suite switched on at ``truth`` (every sensor due), with state fields replaced."""
    state = initial_sensor_state(truth, params, np.random.default_rng(0))
    return dataclasses.replace(state, **changes)


def due_sensors(state: SensorSuiteState, time_us: int) -> list[str]:
    """The sensors that sample in the frame at ``time_us``, in draw order."""
    next_us = {
        "mag": state.next_mag_us,
        "baro": state.next_baro_us,
        "pitot": state.next_pitot_us,
        "vanes": state.next_vanes_us,
        "gps": state.next_gps_us,
    }
    return ["imu"] + [name for name, t in next_us.items() if time_us >= t]


def draws(state: SensorSuiteState, time_us: int, fill: float = 0.0, **chosen) -> np.ndarray:
    """The draws ``z`` of the frame at ``time_us``: ``fill``, but the chosen sensors' own.

    ``chosen`` maps a sensor name of :data:`DRAWS` to its draws; each must be due.
    """
    due = due_sensors(state, time_us)
    assert set(chosen) <= set(due), (chosen.keys(), due)
    parts = []
    for name in due:
        z = np.asarray(chosen.get(name, np.full(DRAWS[name], fill)), dtype=float)
        assert z.shape == (DRAWS[name],), (name, z.shape)
        parts.append(z)
    return np.concatenate(parts)


def frame_with_draws(
    state: SensorSuiteState, truth: SensorTruth, params: SensorParams, z: np.ndarray
) -> tuple[SensorSuiteState, SensorFrame]:
    """One frame of the compiled kernel at ``truth.time_us`` on the draws ``z``.

    As :func:`~sitl_plant.sensors.suite.sample_sensors`, but the test chooses the draws;
    it also checks the kernel took exactly ``len(z)`` of them.
    """
    packed = pack_sensors(state)
    x, tr = truth_vectors(truth)
    t = truth.time_us
    s, ok = sc.sample_packed(
        t, x, tr, packed, np.asarray(z, dtype=float), *sensor_constants(params)
    )
    assert ok, "GPS ring overflowed"
    assert packed.cursor[sc.CUR_DRAW] == len(z), (int(packed.cursor[sc.CUR_DRAW]), len(z))
    return unpack_sensors(packed), samples_of(t, s)
