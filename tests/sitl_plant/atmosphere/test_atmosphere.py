"""Atmospheres: the book's ADC against its spot values, ISA 1976 against the standard."""

import pytest

from sitl_plant.atmosphere.adc import isa1976_atmosphere, stevens_lewis_atmosphere
from sitl_plant.units import FT_TO_M, SLUG_FT3_TO_KG_M3


@pytest.mark.parametrize(
    ("h_m", "rho_slug_ft3"),
    [
        (0.0, 2.377000e-3),
        (4000.0, 1.592191e-3),
        (35000 * FT_TO_M, 7.382906e-4),
        (40000 * FT_TO_M, 6.058800e-4),
    ],
)
def test_adc_density_matches_spot_values(h_m, rho_slug_ft3):
    rho = stevens_lewis_atmosphere(h_m)[0] / SLUG_FT3_TO_KG_M3
    assert rho == pytest.approx(rho_slug_ft3, rel=2e-6)


def test_adc_at_4000_m_density_and_sound_speed():
    rho, a, _, _ = stevens_lewis_atmosphere(4000.0)
    assert rho == pytest.approx(0.8206, abs=1e-4)
    assert a == pytest.approx(324.3, abs=0.1)


@pytest.mark.parametrize(
    ("h_m", "t_k", "p_pa", "rho"),
    [
        (0.0, 288.15, 101325.0, 1.2250),
        (5000.0, 255.68, 54048.0, 0.73643),
        (10000.0, 223.25, 26500.0, 0.41351),
        (15000.0, 216.65, 12111.0, 0.19476),
        (20000.0, 216.65, 5529.3, 0.088910),
    ],
)
def test_isa1976_matches_the_standard_table(h_m, t_k, p_pa, rho):
    """GIVEN geometric altitudes WHEN ISA 1976 is evaluated THEN the standard's table holds."""
    got_rho, _, got_p, got_t = isa1976_atmosphere(h_m)
    assert got_t == pytest.approx(t_k, abs=0.01)
    assert got_p == pytest.approx(p_pa, rel=2e-4)
    assert got_rho == pytest.approx(rho, rel=2e-4)


def test_isa_at_4000_m_differs_from_adc_in_the_fourth_digit():
    rho, a, _, _ = isa1976_atmosphere(4000.0)
    assert rho == pytest.approx(0.8194, abs=1e-4)
    assert a == pytest.approx(324.6, abs=0.1)
