"""Fixtures of the autopilot tests: the shipped autopilot config and its parts."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from autopilot.config import load_autopilot_config
from autopilot.control.types import ControllerInput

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
    """A generic flight condition near 200 m/s, 4000 m, slightly asymmetric."""
    return ControllerInput(
        alpha_rad=math.radians(4.0),
        beta_rad=math.radians(2.0),
        phi_rad=math.radians(10.0),
        theta_rad=math.radians(5.0),
        psi_rad=0.3,
        p_rad_s=0.1,
        q_rad_s=0.05,
        r_rad_s=-0.04,
        airspeed_m_s=200.0,
        dynamic_pressure_pa=16_410.0,
        throttle_frac=0.24,
        alpha_target_rad=math.radians(4.0),
        beta_target_rad=0.0,
        phi_target_rad=0.0,
        elevator_rad=math.radians(-3.0),
        aileron_rad=math.radians(2.0),
        rudder_rad=math.radians(-1.5),
    )
