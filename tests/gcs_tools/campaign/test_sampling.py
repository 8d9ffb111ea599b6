"""Sampling: grid size, Latin hypercube strata, Sobol balance, integer dimensions."""

import numpy as np

from gcs_tools.campaign.sampling import draw, unit_points
from gcs_tools.campaign.spec import Dimension


def test_grid_is_the_product_of_the_levels_with_the_bounds_included():
    dims = [Dimension("a", 0.0, 1.0, "-", 3), Dimension("b", 10.0, 20.0, "-", 4)]
    values = draw(dims, "grid", 0, 0)
    assert len(values) == 12
    assert sorted({v["a"] for v in values}) == [0.0, 0.5, 1.0]
    assert min(v["b"] for v in values) == 10.0 and max(v["b"] for v in values) == 20.0


def test_latin_hypercube_has_one_point_per_stratum_in_every_dimension():
    n = 17
    points = unit_points("lhs", 4, n, seed=3)
    for j in range(4):
        strata = np.floor(points[:, j] * n).astype(int)
        assert sorted(strata) == list(range(n))


def test_sobol_of_a_power_of_two_is_balanced_on_every_dyadic_interval():
    points = unit_points("sobol", 3, 64, seed=5)
    for j in range(3):
        for k in (2, 4, 8):  # (t, m, s)-net: each 1/k interval holds 64/k points
            counts = np.bincount(np.floor(points[:, j] * k).astype(int), minlength=k)
            assert list(counts) == [64 // k] * k


def test_monte_carlo_is_seeded_and_integers_cover_their_range_inclusively():
    dims = [Dimension("sensor.seed", 1, 3, "-", None, True)]
    a, b = draw(dims, "monte_carlo", 300, 9), draw(dims, "monte_carlo", 300, 9)
    assert a == b
    assert {v["sensor.seed"] for v in a} == {1, 2, 3}
