"""Noise helpers: white-noise sigma, random-walk growth, quantisation.

Sampling bounds used here (N independent Gaussian samples of std sigma):
- sample mean: standard error sigma/sqrt(N); 4 standard errors is a 6e-5 two-sided tail.
- sample std: standard error ~ sigma/sqrt(2(N-1)) = 0.5 % of sigma at N = 20 000, so a
  3 % band is 6 standard errors (tail ~ 2e-9).
- a variance estimated from M zero-mean samples is sigma^2 chi2(M)/M; the band used is
  the chi-square quantiles at 1e-6 and 1 - 1e-6.
The seeds are fixed, so the tests are deterministic; the bounds say why they are not tuned.
"""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from sitl_plant.sensors.noise import (
    quantise,
    random_walk_step,
    white_noise_sigma,
)

N = 20_000


def chi2_band(m):
    """Bounds on (estimated variance / true variance) from m zero-mean samples."""
    return chi2.ppf(1e-6, m) / m, chi2.ppf(1.0 - 1e-6, m) / m


def test_noise_density_gives_sigma_over_root_dt():
    # GIVEN 0.01 unit/sqrt(Hz) sampled at 250 Hz
    # THEN the per-sample sigma is 0.01 * sqrt(250)
    assert white_noise_sigma(0.01, 0.004) == pytest.approx(0.01 * math.sqrt(250.0), rel=1e-15)


def test_random_walk_variance_grows_as_sigma_squared_times_time():
    # GIVEN 20 000 independent walks from 0, sigma_walk = 0.02 /sqrt(s), dt = 4 ms
    rng = np.random.default_rng(5)
    sigma_walk, dt_s, steps = 0.02, 0.004, 500
    bias = np.zeros(N)
    # WHEN each walks for T = 2 s
    for _ in range(steps):
        bias = random_walk_step(bias, sigma_walk, dt_s, rng.standard_normal(N))
    # THEN the variance across walks is sigma_walk^2 T within the chi-square band
    low, high = chi2_band(N)
    ratio = np.mean(bias**2) / (sigma_walk**2 * steps * dt_s)
    assert low < ratio < high


def test_random_walk_step_is_exact_arithmetic():
    # GIVEN a bias of 1, sigma_walk 0.5, dt 0.04 s and a draw of 2
    # THEN the step adds 0.5 * 0.2 * 2 = 0.2
    assert random_walk_step(1.0, 0.5, 0.04, 2.0) == pytest.approx(1.2, abs=1e-15)
    assert random_walk_step(1.0, 0.0, 0.04, 2.0) == 1.0


def test_quantise_rounds_to_the_nearest_lsb_and_zero_resolution_is_identity():
    values = np.array([0.24, 0.26, -0.26, 1.0])
    np.testing.assert_allclose(quantise(values, 0.5), [0.0, 0.5, -0.5, 1.0], atol=0)
    assert quantise(0.123456, 0.0) == 0.123456
    assert quantise(7.3, 2.0) == 8.0
