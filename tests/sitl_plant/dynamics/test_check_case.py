"""Stevens & Lewis Table 3.5-2: the state-derivative check case, through our SI state."""

import dataclasses
import math

import numpy as np
import pytest

from sitl_plant.config import Loading, build_model
from sitl_plant.dynamics import state_layout as sl
from sitl_plant.dynamics.quaternion import euler_from_quaternion
from sitl_plant.messages import ActuatorCommand
from sitl_plant.simulation.model import FlightCondition, derivative, state_from_condition
from sitl_plant.units import FT_TO_M, LBM_TO_KG, SLUG_TO_KG

BOOK_STATE = (500.0, 0.5, -0.2, -1.0, 1.0, -1.0, 0.7, -0.8, 0.9, 1000.0, 900.0, 10000.0, 90.0)
SURFACES_DEG = (20.0, -15.0, -20.0)
THROTTLE = 0.9
PUBLISHED = np.array(
    [
        -75.23724,
        -0.8813491,
        -0.4759990,
        2.505734,
        0.3250820,
        2.145926,
        12.62679,
        0.9649671,
        0.5809759,
        342.4439,
        -266.7707,
        248.1241,
        -58.68999,
    ]
)
BOOK_G_M_S2 = 32.17 * FT_TO_M
CHECK_MASS_KG = SLUG_TO_KG / 1.57e-3


def condition_from_book(x13, surfaces_deg):
    """The book's state (ft, rad, percent) as a FlightCondition (SI)."""
    vt, alpha, beta, phi, theta, psi, p, q, r, pn, pe, h, power = x13
    return FlightCondition(
        vt * FT_TO_M,
        alpha,
        beta,
        phi,
        theta,
        psi,
        (p, q, r),
        (pn * FT_TO_M, pe * FT_TO_M, -h * FT_TO_M),
        power,
        tuple(math.radians(s) for s in surfaces_deg),
    )


def book_derivative(x, xd):
    """Our packed state and derivative as the book's 13 derivatives (ft/s, rad/s, %/s).

    The Euler-angle rates are taken from the quaternion derivative by a central difference
    of the Euler angles along it, so the kinematics are checked independently of any
    Euler-rate formula.
    """
    u, v, w = x[sl.U : sl.W + 1]
    ud, vd, wd = xd[sl.U : sl.W + 1]
    vt = math.sqrt(u * u + v * v + w * w)
    vt_dot = (u * ud + v * vd + w * wd) / vt
    alpha_dot = (u * wd - w * ud) / (u * u + w * w)
    beta_dot = (vt * vd - v * vt_dot) * math.cos(math.asin(v / vt)) / (u * u + w * w)
    h = 1e-6
    q, qd = x[sl.QW : sl.QZ + 1], xd[sl.QW : sl.QZ + 1]
    euler_dot = (
        np.array(euler_from_quaternion(*(q + h * qd)))
        - np.array(euler_from_quaternion(*(q - h * qd)))
    ) / (2 * h)
    return np.array(
        [
            vt_dot / FT_TO_M,
            alpha_dot,
            beta_dot,
            *euler_dot,
            *xd[sl.P : sl.R + 1],
            xd[sl.NORTH] / FT_TO_M,
            xd[sl.EAST] / FT_TO_M,
            -xd[sl.DOWN] / FT_TO_M,
            xd[sl.POWER],
        ]
    )


def book_rel_error(config):
    model = build_model(config)
    state = state_from_condition(condition_from_book(BOOK_STATE, SURFACES_DEG))
    command = ActuatorCommand(*(math.radians(s) for s in SURFACES_DEG), THROTTLE)
    xd = book_derivative(state.x, derivative(state, command, model))
    return np.abs(xd - PUBLISHED) / np.abs(PUBLISHED)


def check_config(plant_config, mass_kg, coefficients):
    return dataclasses.replace(
        plant_config,
        loadings={"check": Loading(mass_kg, 0.4)},
        loading_name="check",
        gravity_m_s2=BOOK_G_M_S2,
        inertia_coefficients=coefficients,
        atmosphere="stevens_lewis",
    )


def test_rounded_inertia_coefficients_reproduce_every_published_derivative(plant_config):
    """GIVEN the book's rounded c1..c9 and 1/m = 1.57e-3 WHEN the derivative is converted
    back to the book's 13 states THEN each matches Table 3.5-2 to 4e-7 relative."""
    err = book_rel_error(check_config(plant_config, CHECK_MASS_KG, "book_rounded"))
    assert err.max() < 4e-7, err


@pytest.mark.parametrize("mass_kg", [CHECK_MASS_KG, 20500.0 * LBM_TO_KG])
def test_exact_inertia_matches_every_published_derivative_to_5e_4(plant_config, mass_kg):
    """GIVEN exact inertia and either book mass WHEN converted back THEN within 5e-4."""
    err = book_rel_error(check_config(plant_config, mass_kg, "exact"))
    assert err.max() < 5e-4, err


def test_shipped_config_matches_within_5e_4_with_book_gravity(plant_config):
    """GIVEN the shipped inertia (its coefficient setting as shipped) THEN within 5e-4."""
    config = dataclasses.replace(
        check_config(plant_config, CHECK_MASS_KG, "exact"),
        inertia_coefficients=plant_config.inertia_coefficients,
    )
    assert book_rel_error(config).max() < 5e-4
