"""Trim against the published and reference cases; turns and pull-ups hold when flown."""

import dataclasses
import math

import pytest

from sitl_plant.config import Loading
from sitl_plant.engine.thrust import throttle_gearing_pct
from sitl_plant.simulation.model import compute_outputs, step
from sitl_plant.trim.solver import TrimError, TrimRequest, trim
from sitl_plant.units import FT_TO_M, LBM_TO_KG


def test_standard_loading_trims_at_1_665_deg(standard_model):
    """GIVEN 1/m = 1.57e-3 slug^-1, x_cg = 0.35 WHEN trimmed at 200 m/s, 4000 m THEN alpha is
    1.665 deg, elevator -0.796 deg, throttle 0.2362, thrust 10.22 kN (reference table)."""
    r = trim(TrimRequest(200.0, 4000.0), standard_model)
    assert math.degrees(r.condition.alpha_rad) == pytest.approx(1.665, abs=0.01)
    assert math.degrees(r.command.elevator_rad) == pytest.approx(-0.796, abs=0.01)
    assert r.command.throttle_frac == pytest.approx(0.2362, abs=5e-4)
    assert r.thrust_n == pytest.approx(10220.0, abs=10.0)
    assert r.residual < 1e-9
    assert r.condition.theta_rad == pytest.approx(r.condition.alpha_rad, abs=1e-12)


def test_paper_loading_trims_at_2_650_deg(paper_model):
    """GIVEN W = 25 000 lb, x_cg = 0.25 WHEN trimmed THEN alpha 2.650 deg, elevator
    -3.239 deg, throttle 0.2830, thrust 12.84 kN."""
    r = trim(TrimRequest(200.0, 4000.0), paper_model)
    assert math.degrees(r.condition.alpha_rad) == pytest.approx(2.650, abs=0.01)
    assert math.degrees(r.command.elevator_rad) == pytest.approx(-3.239, abs=0.01)
    assert r.command.throttle_frac == pytest.approx(0.2830, abs=5e-4)
    assert r.thrust_n == pytest.approx(12840.0, abs=10.0)


def test_nesc_check_case_11_where_conventions_match(make_plant_model):
    """GIVEN NASA/NESC case 11 conventions (ISA 1976, g = 32.174 ft/s^2, W = 20 500 lbm,
    x_cg = 0.25) WHEN trimmed at 10 013 ft, 565.685 ft/s THEN alpha = theta = 2.6538 deg,
    elevator -3.2410 deg and power level 13.9019 % (the package's published trim).

    NESC commands the power level directly; at a steady trim our power level equals the
    geared throttle, so the power levels are compared.
    """
    model = make_plant_model(
        loadings={"nesc": Loading(20500.0 * LBM_TO_KG, 0.25)},
        loading_name="nesc",
        atmosphere="isa1976",
        gravity_m_s2=32.174 * FT_TO_M,
    )
    r = trim(TrimRequest(565.685 * FT_TO_M, 10013.0 * FT_TO_M), model)
    assert math.degrees(r.condition.alpha_rad) == pytest.approx(2.6538, abs=0.01)
    assert math.degrees(r.condition.theta_rad) == pytest.approx(2.6538, abs=0.01)
    assert math.degrees(r.command.elevator_rad) == pytest.approx(-3.2410, abs=0.01)
    assert throttle_gearing_pct(r.command.throttle_frac) == pytest.approx(13.9019, abs=0.01)


def test_coordinated_turn_is_held_when_flown(standard_model):
    """GIVEN a 6 deg/s coordinated level turn trim WHEN flown 5 s open loop THEN the heading
    turns at 6 deg/s, altitude holds within 1 m, sideslip stays near zero and the bank
    satisfies tan(phi) = (psi_dot V / g) / cos(alpha) (S&L eq. 3.6-5 with gamma = beta = 0)."""
    rate = math.radians(6.0)
    r = trim(TrimRequest(200.0, 4000.0, turn_rate_rad_s=rate), standard_model)
    g = standard_model.params.gravity_m_s2
    c = r.condition
    assert abs(c.beta_rad) < math.radians(0.1)
    # beta is small but not zero, so the check on phi is loose by the beta terms only.
    assert math.tan(c.phi_rad) == pytest.approx(rate * 200.0 / g / math.cos(c.alpha_rad), rel=1e-3)
    end = step(r.state(), r.command, standard_model, 5000)
    y = compute_outputs(end, r.command, standard_model)
    assert y.psi_rad == pytest.approx(5.0 * rate, abs=math.radians(0.2))
    assert y.altitude_m == pytest.approx(4000.0, abs=1.0)
    assert y.airspeed_m_s == pytest.approx(200.0, abs=0.1)
    assert y.load_factor_normal_g == pytest.approx(1.0 / math.cos(c.phi_rad), rel=0.01)


def test_pull_up_trim_has_the_centripetal_load_factor(standard_model):
    """GIVEN a 3 deg/s wings-level pull-up trim THEN the normal load factor is 1 + V q / g
    (to the thrust's share of the normal force) and the speed is momentarily steady."""
    q = math.radians(3.0)
    r = trim(TrimRequest(200.0, 4000.0, pull_up_rate_rad_s=q), standard_model)
    y = compute_outputs(r.state(), r.command, standard_model)
    g = standard_model.params.gravity_m_s2
    assert y.load_factor_normal_g == pytest.approx(1.0 + 200.0 * q / g, rel=0.01)
    assert y.q_rad_s == pytest.approx(q, abs=1e-12)
    assert r.residual < 1e-9


def test_no_trim_at_40_m_s_says_how_close_it_got(standard_model):
    with pytest.raises(TrimError, match=r"no trim at 40 m/s.*best residual"):
        trim(TrimRequest(40.0, 4000.0), standard_model)


def test_turn_and_pull_up_together_is_refused(standard_model):
    with pytest.raises(ValueError, match="not both"):
        trim(
            TrimRequest(200.0, 4000.0, turn_rate_rad_s=0.1, pull_up_rate_rad_s=0.1), standard_model
        )


def test_trim_alpha_grows_with_mass_and_forward_cg(make_plant_model, plant_config):
    """GIVEN 10 % more mass or a c.g. 0.05 cbar forward THEN alpha rises by about 0.31 deg and
    0.12 deg (reference sensitivities 0.031 deg per % mass, 0.025 deg per 0.01 cbar)."""
    base = plant_config.loading
    alpha0 = trim(TrimRequest(200.0, 4000.0), make_plant_model()).condition.alpha_rad

    def alpha_with(loading):
        model = make_plant_model(loadings={"x": loading}, loading_name="x")
        return trim(TrimRequest(200.0, 4000.0), model).condition.alpha_rad

    heavy = alpha_with(dataclasses.replace(base, mass_kg=base.mass_kg * 1.1))
    forward = alpha_with(dataclasses.replace(base, xcg_frac_cbar=0.30))
    assert math.degrees(heavy - alpha0) == pytest.approx(0.31, abs=0.04)
    assert math.degrees(forward - alpha0) == pytest.approx(0.123, abs=0.01)
