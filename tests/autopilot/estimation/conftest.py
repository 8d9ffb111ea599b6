"""Fixtures of the EKF tests: the shipped estimator parameters; the truth helper on the path."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

# The truth trajectory and sensor synthesis (ekf_truth.py) live beside the tests.
sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def ekf_params(ap_config):
    return ap_config.estimator
