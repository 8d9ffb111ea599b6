"""Fixtures of the flight-law tests: a TSMC flight engaged on the EKF in a 50-degree turn.

The truth trajectory and sensor synthesis of the EKF tests (``ekf_truth.py``) supply the
frames, noise free; the flight law flies them open loop (the truth does not respond to the
commands), which is all a test of one step's bookkeeping needs.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from autopilot.config import flight_law
from autopilot.estimation.ekf import KnownState, state_from_known
from autopilot.flight.step import FlightLaw, FlightOutput, FlightState, flight_step
from autopilot.messages import AttitudeTarget, SensorFrame

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "estimation"))

from ekf_truth import SensorNoise, flight, known_start, make_frames  # noqa: E402

TURN_STEP = 500  #: frame index 2.0 s into the flight: bank at its 50-degree peak
TARGET = AttitudeTarget(math.radians(6.0), 0.0, math.radians(50.0))


@dataclass(frozen=True)
class Flight:
    """A flight flown up to (not including) frame ``k``."""

    law: FlightLaw
    start: KnownState  #: the truth at frame 0, where the EKF starts
    frames: list[SensorFrame]
    state: FlightState  #: after frame k - 1
    last: FlightOutput  #: output of frame k - 1
    k: int  #: next frame to fly
    target: AttitudeTarget = TARGET  #: the target flown throughout


@pytest.fixture(scope="session")
def turn_sensors() -> tuple[KnownState, list[SensorFrame]]:
    truth = flight(2.4)
    return known_start(truth), make_frames(truth, SensorNoise.zero(), seed=0)


def fly(law: FlightLaw, sensors: tuple[KnownState, list[SensorFrame]], until: int) -> Flight:
    """Engage at frame 1 (EKF started at the truth of frame 0) and fly up to ``until``."""
    start, frames = sensors
    est = state_from_known(start, law.estimator, frames[0].imu)
    state = FlightState.start(est, np.radians([-3.0, 0.0, 0.0]), 0.24)
    out = None
    for k in range(1, until):
        state, out = flight_step(state, frames[k], TARGET, law)
    assert out is not None and out.estimate.healthy and state.controller is not None
    return Flight(law, start, frames, state, out, until)


@pytest.fixture(scope="session")
def tsmc_law(ap_config) -> FlightLaw:
    return flight_law(ap_config, "tsmc")


@pytest.fixture(scope="session")
def baseline_law(ap_config) -> FlightLaw:
    return flight_law(ap_config, "baseline")


@pytest.fixture(scope="session")
def turn(tsmc_law, turn_sensors) -> Flight:
    """The TSMC engaged and flown to the 50-degree bank."""
    return fly(tsmc_law, turn_sensors, TURN_STEP)


@pytest.fixture(scope="session")
def engaged(tsmc_law, turn_sensors) -> Flight:
    """The TSMC just engaged (at frame 1)."""
    return fly(tsmc_law, turn_sensors, 2)
