"""Magnetometer: the earth field rotated into body axes, plus bias."""

import math

import numpy as np

from sitl_plant.sensors.magnetometer import (
    MAG_DRAWS,
    rotate_ned_to_body,
    sample_magnetometer,
)

from .conftest import make_truth

FIELD_NED = np.array([0.21, 0.0, 0.43])


def test_level_north_reads_the_ned_field_exactly(quiet_params):
    # GIVEN a level aircraft heading north and a quiet magnetometer
    truth = make_truth(time_us=40_000, quaternion_bn=np.array([1.0, 0.0, 0.0, 0.0]))
    # WHEN it is read
    sample = sample_magnetometer(truth, np.zeros(3), quiet_params.mag, np.ones(MAG_DRAWS))
    # THEN body axes coincide with NED
    assert sample.time_us == 40_000
    np.testing.assert_array_equal(sample.field_b_gauss, quiet_params.mag.earth_field_ned_gauss)


def test_yaw_90_deg_east_hand_computed(quiet_params):
    # GIVEN heading east (yaw +90 deg): body x points east, body y points south
    half = math.radians(90.0) / 2
    quaternion = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
    # WHEN the NED field (0.21 N, 0 E, 0.43 D) is seen in body axes
    field_b = rotate_ned_to_body(quaternion, FIELD_NED)
    # THEN x_b = east = 0, y_b = -north = -0.21, z_b = down = 0.43
    np.testing.assert_allclose(field_b, [0.0, -0.21, 0.43], rtol=0, atol=1e-15)


def test_rotation_is_the_transpose_of_body_to_ned():
    # GIVEN a general attitude (roll 20, pitch -10, yaw 130 deg, 3-2-1)
    phi, theta, psi = np.radians([20.0, -10.0, 130.0])
    cph, sph, cth, sth, cps, sps = (
        np.cos(phi / 2),
        np.sin(phi / 2),
        np.cos(theta / 2),
        np.sin(theta / 2),
        np.cos(psi / 2),
        np.sin(psi / 2),
    )
    q = np.array(
        [
            cph * cth * cps + sph * sth * sps,
            sph * cth * cps - cph * sth * sps,
            cph * sth * cps + sph * cth * sps,
            cph * cth * sps - sph * sth * cps,
        ]
    )
    # AND the body->NED matrix built from Euler angles, independently of the quaternion
    rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    ry = np.array(
        [[np.cos(theta), 0, np.sin(theta)], [0, 1, 0], [-np.sin(theta), 0, np.cos(theta)]]
    )
    rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    r_bn = rz @ ry @ rx
    # THEN the field in body axes is R^T field_ned
    np.testing.assert_allclose(
        rotate_ned_to_body(q, FIELD_NED), r_bn.T @ FIELD_NED, rtol=0, atol=1e-15
    )


def test_bias_adds_to_the_reading(quiet_params):
    bias = np.array([0.001, -0.002, 0.003])
    truth = make_truth(quaternion_bn=np.array([1.0, 0.0, 0.0, 0.0]))
    sample = sample_magnetometer(truth, bias, quiet_params.mag, np.zeros(MAG_DRAWS))
    np.testing.assert_array_equal(sample.field_b_gauss, FIELD_NED + bias)
