"""Fixtures of the autopilot tests: the shipped autopilot config and its parts."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from autopilot.control.layout import ControlInput

# Test helpers (the Morelli truth plant) live beside the tests that use them.
sys.path.insert(0, str(Path(__file__).resolve().parent / "control"))

AUTOPILOT_TOML = Path(__file__).resolve().parents[2] / "configs" / "autopilot.toml"


@pytest.fixture(scope="session")
def ap_config():
    return load_autopilot_config(AUTOPILOT_TOML)


@pytest.fixture(scope="session")
def onboard_model(ap_config):
    return ap_config.onboard_model


@pytest.fixture()
def cruise_input():
    """A generic flight condition near 200 m/s, 4000 m, slightly asymmetric.

    A :class:`ControlInput` record; ``layout.pack_input(*record)`` is the kernels' vector.
    """
    return ControlInput(
        x1=np.radians([4.0, 2.0, 10.0]),
        theta=math.radians(5.0),
        psi=0.3,
        x2=np.array([0.1, 0.05, -0.04]),
        airspeed=200.0,
        qbar=16_410.0,
        throttle=0.24,
        target=np.array([math.radians(4.0), 0.0, 0.0]),
        surfaces=np.radians([-3.0, 2.0, -1.5]),
    )
