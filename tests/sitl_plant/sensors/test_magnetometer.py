"""Magnetometer: the earth field rotated into body axes, plus bias.

The reference rotation is built here from Euler angles (3-2-1, body to NED), independently
of the quaternion the kernel reads.
"""

import dataclasses
import math

import numpy as np

from .conftest import draws, frame_with_draws, make_truth, switch_on

FIELD_NED = np.array([0.21, 0.0, 0.43])


def with_field(params):
    return dataclasses.replace(
        params, mag=dataclasses.replace(params.mag, earth_field_ned_gauss=FIELD_NED)
    )


def read_mag(params, quaternion_bn, time_us=0, fill=0.0, **state_changes):
    """The magnetometer sample of one kernel frame at switch-on, every draw ``fill``."""
    truth = make_truth(time_us=time_us, quaternion_bn=quaternion_bn)
    state = switch_on(truth, params, **state_changes)
    _, frame = frame_with_draws(state, truth, params, draws(state, time_us, fill=fill))
    return frame.mag


def test_level_north_reads_the_ned_field_exactly(quiet_params):
    # GIVEN a level aircraft heading north and a quiet magnetometer, every draw 1
    params = with_field(quiet_params)
    # WHEN it is read
    sample = read_mag(params, np.array([1.0, 0.0, 0.0, 0.0]), time_us=40_000, fill=1.0)
    # THEN body axes coincide with NED
    assert sample.time_us == 40_000
    np.testing.assert_array_equal(sample.field_b_gauss, FIELD_NED)


def test_yaw_90_deg_east_hand_computed(quiet_params):
    # GIVEN heading east (yaw +90 deg): body x points east, body y points south
    half = math.radians(90.0) / 2
    quaternion = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
    # WHEN the NED field (0.21 N, 0 E, 0.43 D) is seen in body axes
    field_b = read_mag(with_field(quiet_params), quaternion).field_b_gauss
    # THEN x_b = east = 0, y_b = -north = -0.21, z_b = down = 0.43
    np.testing.assert_allclose(field_b, [0.0, -0.21, 0.43], rtol=0, atol=1e-15)


def test_rotation_is_the_transpose_of_body_to_ned(quiet_params):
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
    # WHEN a quiet magnetometer is read at that attitude, in the shipped field and in one
    # with a declination (an east component)
    for field_ned in (FIELD_NED, np.array([0.2, -0.06, 0.43])):
        params = dataclasses.replace(
            quiet_params, mag=dataclasses.replace(quiet_params.mag, earth_field_ned_gauss=field_ned)
        )
        field_b = read_mag(params, q).field_b_gauss
        # THEN the field in body axes is R^T field_ned
        np.testing.assert_allclose(field_b, r_bn.T @ field_ned, rtol=0, atol=1e-15)


def test_bias_adds_to_the_reading(quiet_params):
    # GIVEN a level, north-heading magnetometer carrying a hard-iron bias
    bias = np.array([0.001, -0.002, 0.003])
    # WHEN it is read
    sample = read_mag(
        with_field(quiet_params), np.array([1.0, 0.0, 0.0, 0.0]), mag_bias_b_gauss=bias
    )
    # THEN the reading is the field plus the bias
    np.testing.assert_array_equal(sample.field_b_gauss, FIELD_NED + bias)
