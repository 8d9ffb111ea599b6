"""Noise building blocks: white-noise sigma, bias random walk, quantisation.

The random-walk step takes standard-normal draws ``z`` as an argument instead of a
generator, so the caller decides the order in which random numbers are drawn (and so
the same seed gives the same samples). All functions work element-wise on floats or
arrays of any shape.

References
----------
IEEE Std 952-1997, Annex C: angle/velocity random walk and rate random walk.
"""

from __future__ import annotations

import math
from typing import TypeVar

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Value = TypeVar("Value", float, FloatArray)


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
