"""Package data of the autopilot (the onboard aerodynamic model's coefficients).

This module is the only place that reads ``autopilot/data``; the cores receive the
numbers as arrays.
"""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import numpy.typing as npt

#: Letters of Morelli (1998) Table 3, in the row order of the coefficient matrix.
MORELLI_LETTERS: str = "abcdefghijklmnopqrs"
#: Columns of the coefficient matrix (the longest letter, r, has 10 terms).
MORELLI_MAX_TERMS: int = 10


def load_morelli_coefficients() -> npt.NDArray[np.float64]:
    """Load the Morelli (1998) polynomial coefficients shipped with the package.

    Returns
    -------
    numpy.ndarray
        (19, 10) float64 matrix; row ``i`` holds the coefficients of letter
        ``MORELLI_LETTERS[i]`` in the term order of ``morelli.json``, zero padded.
        Dimensionless per radian powers (inputs in rad, rates non-dimensional).

    References
    ----------
    E. A. Morelli, "Global Nonlinear Parametric Modeling with Application to F-16
    Aerodynamics", Proc. ACC 1998, pp. 997-1001, Tables 2-3.
    """
    text = resources.files("autopilot.data").joinpath("morelli.json").read_text("utf-8")
    table = json.loads(text)["coefficients"]
    coef = np.zeros((len(MORELLI_LETTERS), MORELLI_MAX_TERMS))
    for row, letter in enumerate(MORELLI_LETTERS):
        values = table[letter]["values"]
        coef[row, : len(values)] = values
    coef.setflags(write=False)
    return coef
