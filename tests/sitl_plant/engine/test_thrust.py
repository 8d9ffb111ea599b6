"""Engine: throttle gearing, power lag and thrust against the book's spot values."""

import pytest

from sitl_plant.aero.tables import load_engine_tables
from sitl_plant.engine.thrust import power_rate_pct_s, throttle_gearing_pct, thrust_n
from sitl_plant.units import FT_TO_M, LBF_TO_N


@pytest.mark.parametrize(
    ("power", "h_ft", "mach", "expected_lbf"),
    [
        (0.0, 0.0, 0.0, 1060.0),
        (50.0, 0.0, 0.0, 12680.0),
        (100.0, 0.0, 0.0, 20000.0),
        (30.0, 13123.36, 0.6167, 5139.630),
        (75.0, 25000.0, 0.85, 10400.875),
        (50.0, 55000.0, 1.1, 1712.500),  # extrapolated in altitude and Mach
    ],
)
def test_thrust_matches_spot_values(power, h_ft, mach, expected_lbf):
    """GIVEN power, altitude, Mach WHEN thrust is computed in SI THEN it is the book's lbf."""
    engine = load_engine_tables()
    got_lbf = thrust_n(engine, power, h_ft * FT_TO_M, mach) / LBF_TO_N
    assert got_lbf == pytest.approx(expected_lbf, abs=2e-3)


@pytest.mark.parametrize(
    ("power", "commanded", "expected"),
    [
        (20.0, 10.0, -10.0),
        (20.0, 45.0, 25.0),
        (20.0, 80.0, 18.4),
        (60.0, 90.0, 150.0),
        (60.0, 30.0, -100.0),
        (45.0, 60.0, 15.0),
    ],
)
def test_power_lag_matches_spot_values(power, commanded, expected):
    """GIVEN actual and commanded power WHEN PDOT is evaluated THEN it is the book's rate."""
    assert power_rate_pct_s(power, commanded) == pytest.approx(expected, abs=1e-9)


def test_throttle_gearing_is_continuous_at_the_afterburner_break():
    """GIVEN TGEAR WHEN evaluated at its break and ends THEN 0 -> 0, 0.77 -> 50, 1 -> 100."""
    assert throttle_gearing_pct(0.0) == 0.0
    assert throttle_gearing_pct(0.77) == pytest.approx(50.0, abs=0.01)
    assert throttle_gearing_pct(0.7700001) == pytest.approx(50.0, abs=0.01)
    assert throttle_gearing_pct(1.0) == pytest.approx(100.0, abs=1e-9)
    assert throttle_gearing_pct(0.9) == pytest.approx(78.262, abs=1e-3)
