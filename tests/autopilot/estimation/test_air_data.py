"""Air-data relations of the estimator: ISA altitude, impact pressure and its inverse."""

from __future__ import annotations

import math

import pytest
from ekf_truth import impact_pressure, isa

from autopilot.estimation.air_data import (
    air_density_kg_m3,
    airspeed_from_impact_pressure,
    baro_altitude_m,
    impact_pressure_air_data_variance,
    impact_pressure_pa,
    isa_pressure_temperature,
)


@pytest.mark.parametrize("altitude_m", [0.0, 1000.0, 4000.0, 10000.0])
def test_baro_altitude_inverts_the_isa_troposphere(altitude_m):
    """GIVEN the ISA static pressure at an altitude WHEN converted THEN the altitude comes
    back to 1 mm, and dh/dp is -1/(rho g)."""
    p_pa, t_k = isa(altitude_m)
    h, dh_dp = baro_altitude_m(float(p_pa))
    assert h == pytest.approx(altitude_m, abs=1e-3)
    assert dh_dp == pytest.approx(
        -1.0 / (float(p_pa) / (287.05287 * float(t_k)) * 9.80665), rel=1e-9
    )
    assert isa_pressure_temperature(altitude_m)[0] == pytest.approx(float(p_pa), rel=1e-6)


def test_published_isa_pressure_at_4000_m():
    """GIVEN 4000 m WHEN the ISA pressure is computed THEN it is the tabulated 61 640 Pa."""
    assert isa_pressure_temperature(4000.0)[0] == pytest.approx(61640.0, rel=2e-4)


@pytest.mark.parametrize("airspeed_m_s", [50.0, 200.0, 300.0, 330.0, 400.0, 600.0])
def test_impact_pressure_derivative_and_inverse(airspeed_m_s):
    """GIVEN an airspeed (sub- and supersonic at 4000 m) WHEN q_c is computed THEN its
    derivative matches central differences and the inverse returns the airspeed."""
    p_pa, t_k = isa_pressure_temperature(4000.0)
    q_c, dq_dv = impact_pressure_pa(airspeed_m_s, p_pa, t_k)
    step = 1e-4
    numeric = (
        impact_pressure_pa(airspeed_m_s + step, p_pa, t_k)[0]
        - impact_pressure_pa(airspeed_m_s - step, p_pa, t_k)[0]
    ) / (2 * step)
    assert dq_dv == pytest.approx(numeric, rel=1e-7)
    assert airspeed_from_impact_pressure(q_c, p_pa, t_k) == pytest.approx(airspeed_m_s, rel=1e-10)


def test_subsonic_impact_pressure_is_the_isentropic_relation():
    """GIVEN 200 m/s at 4000 m WHEN q_c is computed THEN it is p((1 + 0.2 M^2)^3.5 - 1)."""
    p_pa, t_k = isa_pressure_temperature(4000.0)
    assert impact_pressure_pa(200.0, p_pa, t_k)[0] == pytest.approx(
        impact_pressure(200.0, p_pa, t_k), rel=1e-12
    )


def test_impact_pressure_is_smooth_through_mach_one():
    """GIVEN speeds just below and above Mach 1 WHEN q_c and dq/dV are computed THEN both
    are continuous (Rayleigh and isentropic branches meet)."""
    t_k = 250.0
    sound = math.sqrt(1.4 * 287.05287 * t_k)
    below = impact_pressure_pa(sound * (1 - 1e-9), 50000.0, t_k)
    above = impact_pressure_pa(sound * (1 + 1e-9), 50000.0, t_k)
    assert below[0] == pytest.approx(above[0], rel=1e-7)
    assert below[1] == pytest.approx(above[1], rel=1e-6)
    assert air_density_kg_m3(101325.0, 288.15) == pytest.approx(1.225, rel=1e-4)


def test_air_data_variance_of_the_pitot_prediction():
    """GIVEN 200 m/s at 4000 m WHEN the baro noise is propagated into the predicted q_c
    THEN its derivatives match central differences and 0.2 K gives ~15 Pa."""
    p_pa, t_k = isa_pressure_temperature(4000.0)
    dp, dt = 1e-2, 1e-4
    dq_dp = (
        impact_pressure_pa(200.0, p_pa + dp, t_k)[0] - impact_pressure_pa(200.0, p_pa - dp, t_k)[0]
    ) / (2 * dp)
    dq_dt = (
        impact_pressure_pa(200.0, p_pa, t_k + dt)[0] - impact_pressure_pa(200.0, p_pa, t_k - dt)[0]
    ) / (2 * dt)
    var = impact_pressure_air_data_variance(200.0, p_pa, t_k, 2.0, 0.2)
    assert var == pytest.approx((2.0 * dq_dp) ** 2 + (0.2 * dq_dt) ** 2, rel=1e-6)
    assert 12.0 < math.sqrt(var) < 18.0
