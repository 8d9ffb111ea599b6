"""Table lookups against the spot values computed from the book's interpolation rules."""

import math

import pytest

from sitl_plant.aero.tables import interp1, interp2, load_aero_tables

D = math.radians


@pytest.fixture(scope="module")
def t():
    return load_aero_tables()


def lookup(t, name, alpha_deg, other_deg):
    table = getattr(t, name)
    if name in ("cx", "cm"):
        return interp2(
            table, t.alpha0_rad, t.dalpha_rad, t.el0_rad, t.del_rad, D(alpha_deg), D(other_deg)
        )
    if name in ("cl", "cn"):
        return interp2(
            table,
            t.alpha0_rad,
            t.dalpha_rad,
            t.absbeta0_rad,
            t.dabsbeta_rad,
            D(alpha_deg),
            D(other_deg),
        )
    return interp2(
        table, t.alpha0_rad, t.dalpha_rad, t.beta0_rad, t.dbeta_rad, D(alpha_deg), D(other_deg)
    )


@pytest.mark.parametrize(
    ("name", "alpha_deg", "other_deg", "expected"),
    [
        ("cx", 7.3, -3.0, 0.008425),
        ("cx", 47.0, 25.0, 0.033150),  # extrapolated in both axes
        ("cm", -12.0, 10.0, -0.164067),  # extrapolated in alpha
        ("cl", 28.6479, 11.4592, -0.024116),
        ("cn", 12.0, 33.0, 0.099680),  # extrapolated in |beta|
        ("dlda", 17.0, -25.0, -0.061700),
        ("dndr", 44.0, 35.0, -0.012900),  # extrapolated
    ],
)
def test_two_dimensional_lookups_match_published_spot_values(
    t, name, alpha_deg, other_deg, expected
):
    """GIVEN the book tables WHEN looked up (in rad) THEN the spot value holds to 1e-6."""
    assert lookup(t, name, alpha_deg, other_deg) == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize(
    ("alpha_deg", "expected"), [(-12.0, 0.9816), (2.5, -0.258), (47.0, -2.2214)]
)
def test_cz_table_interpolates_and_extrapolates(t, alpha_deg, expected):
    """GIVEN CZ(alpha) WHEN queried inside and beyond both ends THEN it extrapolates linearly."""
    assert interp1(t.cz, t.alpha0_rad, t.dalpha_rad, D(alpha_deg)) == pytest.approx(
        expected, abs=1e-6
    )


def test_grid_points_return_the_table_entries(t):
    """GIVEN a breakpoint WHEN looked up THEN the printed entry comes back exactly."""
    assert lookup(t, "cm", 25.0, -24.0) == pytest.approx(0.238, abs=1e-12)
    assert lookup(t, "cm", 40.0, -24.0) == pytest.approx(0.198, abs=1e-12)


def test_morelli_damping_variant_changes_only_the_two_misprints():
    """GIVEN both DAMP variants WHEN compared THEN only Cmq(-5 deg) and CYp(45 deg) differ."""
    book, fixed = load_aero_tables("book"), load_aero_tables("morelli_corrected")
    diff = book.damp != fixed.damp
    assert diff.sum() == 2
    assert fixed.damp[6, 1] == -5.40 and book.damp[6, 1] == -0.54
    assert fixed.damp[2, 11] == -0.227 and book.damp[2, 11] == -2.27


def test_unknown_damping_variant_is_named():
    with pytest.raises(ValueError, match="damping_variant"):
        load_aero_tables("typo")
