"""Noise building blocks: white noise, bias random walk, Gauss-Markov bias, quantisation.

The step functions take standard-normal draws ``z`` as an argument instead of a
generator, so the caller decides the order in which random numbers are drawn (and so
the same seed gives the same samples). All functions work element-wise on floats or
arrays of any shape.

References
----------
IEEE Std 952-1997, Annex C: angle/velocity random walk and rate random walk.
Maybeck, *Stochastic Models, Estimation and Control*, vol. 1, sec. 4.11: first-order
Gauss-Markov process and its exact discretisation.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Value = TypeVar("Value", float, FloatArray)


def draw_white_noise(rng: np.random.Generator, sigma: float, size: int) -> FloatArray:
    """Draw ``size`` independent zero-mean Gaussian samples.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the random numbers (advanced by ``size`` normal draws).
    sigma : float
        Standard deviation of each sample, in the unit of the quantity, >= 0.
    size : int
        Number of samples.

    Returns
    -------
    FloatArray
        (size,) samples.
    """
    return sigma * rng.standard_normal(size)


def white_noise_sigma(noise_density: float, sample_period_s: float) -> float:
    """Per-sample standard deviation of band-limited white noise of a given density.

    Parameters
    ----------
    noise_density : float
        One-sided noise density, unit/sqrt(Hz) (for a gyro, rad/s/sqrt(Hz) = rad/sqrt(s),
        the angle random walk), >= 0.
    sample_period_s : float
        Sample period, s, > 0.

    Returns
    -------
    float
        sigma = density / sqrt(dt), in the unit of the quantity.
    """
    return noise_density / math.sqrt(sample_period_s)


def random_walk_step(bias: Value, sigma_walk: float, dt_s: float, z: Value) -> Value:
    """Advance a random-walk bias by one step: ``bias + sigma_walk * sqrt(dt) * z``.

    Parameters
    ----------
    bias : float or FloatArray
        Bias before the step.
    sigma_walk : float
        Random-walk intensity, bias unit/sqrt(s) (rate random walk for a gyro), >= 0.
    dt_s : float
        Step, s, >= 0.
    z : float or FloatArray
        Standard-normal draws, same shape as ``bias``.

    Returns
    -------
    float or FloatArray
        The bias after the step; its variance grows by ``sigma_walk**2 * dt_s``.
    """
    return bias + (sigma_walk * math.sqrt(dt_s)) * z


def gauss_markov_step(bias: Value, sigma_ss: float, tau_s: float, dt_s: float, z: Value) -> Value:
    """Advance a first-order Gauss-Markov bias by one step (exact discretisation).

    Parameters
    ----------
    bias : float or FloatArray
        Bias before the step.
    sigma_ss : float
        Steady-state standard deviation, bias unit, >= 0.
    tau_s : float
        Correlation time, s, > 0.
    dt_s : float
        Step, s, >= 0.
    z : float or FloatArray
        Standard-normal draws, same shape as ``bias``.

    Returns
    -------
    float or FloatArray
        ``phi * bias + sigma_ss * sqrt(1 - phi**2) * z`` with ``phi = exp(-dt/tau)``
        (Maybeck eq. 4-115), so a stationary bias stays at variance ``sigma_ss**2``.
    """
    phi = math.exp(-dt_s / tau_s)
    return phi * bias + (sigma_ss * math.sqrt(-math.expm1(-2.0 * dt_s / tau_s))) * z


def quantise(value: Value, resolution: float) -> Value:
    """Round to the nearest multiple of a resolution (one LSB); 0 leaves it unchanged.

    Parameters
    ----------
    value : float or FloatArray
        Quantity to quantise.
    resolution : float
        Size of one least-significant bit, in the unit of ``value``, >= 0.

    Returns
    -------
    float or FloatArray
        ``resolution * round(value / resolution)`` (ties to even), or ``value`` if the
        resolution is 0.
    """
    if resolution <= 0.0:
        return value
    return resolution * np.round(value / resolution)  # type: ignore[no-any-return]
