"""The NIS gates: chi-squared quantiles equal to scipy.stats's to the last bit.

The filter computes them without importing ``scipy.stats`` (a second of start-up); the
gates, and so every rejection, must not move by a bit.
"""

import numpy as np
import pytest
from scipy.stats import chi2

from autopilot.estimation.types import chi2_quantile


@pytest.mark.parametrize("dof", range(1, 7))
def test_the_quantile_is_scipy_stats_bit_for_bit(dof: int):
    # GIVEN probabilities across the gate range (0.5, 1), the defaults' among them
    rng = np.random.default_rng(dof)
    probabilities = [
        0.5 + 1e-12,
        0.9,
        0.99,
        0.999,
        0.9999,
        1.0 - 1e-12,
        *rng.uniform(0.5, 1.0, 200),
    ]
    for p in probabilities:
        # WHEN the gate quantile is computed THEN it equals chi2.ppf exactly
        assert chi2_quantile(float(p), dof) == float(chi2.ppf(float(p), dof)), (p, dof)


def test_published_values():
    # GIVEN the 99 % points of chi-squared (any table: 6.635 for 1 dof, 11.345 for 3)
    # THEN the quantile matches them to the table's digits
    assert chi2_quantile(0.99, 1) == pytest.approx(6.6349, abs=1e-4)
    assert chi2_quantile(0.99, 3) == pytest.approx(11.3449, abs=1e-4)
