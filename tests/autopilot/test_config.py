"""Autopilot config loader: strict keys, degree conversion."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from simlink.config import ConfigError

AUTOPILOT_TOML = Path(__file__).resolve().parents[2] / "configs" / "autopilot.toml"


def test_shipped_config_loads_and_converts_degrees(ap_config):
    """GIVEN configs/autopilot.toml WHEN loaded THEN limits are in rad (25 deg elevator)."""
    assert math.isclose(ap_config.tsmc.limits.elevator_rad, math.radians(25.0))
    assert math.isclose(ap_config.actuator_model.rate_limits_rad_s[0], math.radians(60.0))
    assert ap_config.control_step_s == pytest.approx(0.004)


def test_unknown_key_names_file_and_key(tmp_path):
    """GIVEN an extra key WHEN loaded THEN ConfigError names the file and the dotted key."""
    text = AUTOPILOT_TOML.read_text().replace("[control.ntd]\n", "[control.ntd]\nfoo = 1\n")
    path = tmp_path / "ap.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"ap\.toml.*control\.ntd\.foo"):
        load_autopilot_config(path)


def test_missing_key_names_file_and_key(tmp_path):
    """GIVEN a removed key WHEN loaded THEN ConfigError names the file and the key."""
    lines = [ln for ln in AUTOPILOT_TOML.read_text().splitlines() if not ln.startswith("gamma =")]
    path = tmp_path / "ap.toml"
    path.write_text("\n".join(lines))
    with pytest.raises(ConfigError, match=r"ap\.toml.*control\.ntd\.gamma"):
        load_autopilot_config(path)


def test_even_rho_is_rejected(tmp_path):
    """GIVEN an even rho1 WHEN loaded THEN ConfigError naming 'control.tsmc.rho1' (odd)."""
    with pytest.raises(
        ConfigError,
        match=r"autopilot\.toml: 'control\.tsmc\.rho1' must be a "
        r"positive odd integer, got 10$",
    ):
        load_autopilot_config(AUTOPILOT_TOML, overrides={"control.tsmc.rho1": 10})


def test_ntd_the_sub_step_cannot_resolve_is_refused():
    """GIVEN gamma = 1e4, delta = 1e-3, 4 sub-steps at 250 Hz (h sqrt(gamma/delta) = 3.2)
    WHEN loaded THEN ConfigError names the NTD keys; at h w just below 1 it loads."""
    with pytest.raises(ConfigError, match=r"autopilot\.toml: 'control\.ntd\.gamma'.*3\.16"):
        load_autopilot_config(
            AUTOPILOT_TOML, overrides={"control.ntd.gamma": 1e4, "control.ntd.delta": 1e-3}
        )
    # h w = 0.99: sqrt(gamma/delta) = 0.99 * 250 * 4 = 990 rad/s
    delta = 200.0 / 990.0**2
    cfg = load_autopilot_config(AUTOPILOT_TOML, overrides={"control.ntd.delta": delta})
    assert cfg.tsmc.ntd.delta == delta


def test_rate_anti_windup_gap_comes_from_the_actuator_model(ap_config):
    """GIVEN the shipped config THEN the TSMC's rate gap is margin * rate / bandwidth per
    surface (60, 80, 120 deg/s over 20.2 rad/s)."""
    from autopilot.control.layout import GN_RATE_GAP

    expected = ap_config.tsmc.rate_anti_windup_margin * np.radians([60.0, 80.0, 120.0]) / 20.2
    np.testing.assert_allclose(ap_config.tsmc.packed[GN_RATE_GAP], expected, rtol=1e-12)
    assert ap_config.tsmc.rate_anti_windup_margin >= 1.0
