"""The [estimator] section of configs/autopilot.toml: loads into EkfParams, strictly."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from scipy.stats import chi2

from autopilot.config import load_autopilot_config
from autopilot.estimation.types import EkfParams
from simlink.config import ConfigError

AUTOPILOT_TOML = Path(__file__).resolve().parents[3] / "configs" / "autopilot.toml"


def test_estimator_section_loads_in_si(ekf_params):
    """GIVEN the shipped config WHEN loaded THEN [estimator] is an EkfParams in SI, with the
    degree keys converted once and the NIS gates the 99.9 % chi-square quantiles."""
    assert isinstance(ekf_params, EkfParams)
    assert ekf_params.vane_sigma_rad == pytest.approx(math.radians(0.1))
    assert ekf_params.gyro_noise_density_rad_s_rt_hz * math.sqrt(250.0) == pytest.approx(
        math.radians(0.03), rel=0.01
    )
    assert ekf_params.accel_noise_density_m_s2_rt_hz * math.sqrt(250.0) == pytest.approx(
        0.01, rel=0.01
    )
    assert list(ekf_params.earth_field_ned_gauss) == [0.21, 0.0, 0.43]
    assert ekf_params.gates_nis[3] == pytest.approx(chi2.ppf(0.999, 3))
    assert ekf_params.gps_position_vertical_sigma_m == 1.0


def test_unknown_estimator_key_names_file_and_key(tmp_path):
    """GIVEN an extra key in [estimator.measurement] WHEN loaded THEN ConfigError names it."""
    text = AUTOPILOT_TOML.read_text().replace(
        "[estimator.measurement]\n", "[estimator.measurement]\nvane_bias_deg = 1\n"
    )
    path = tmp_path / "ap.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"ap\.toml.*estimator\.measurement\.vane_bias_deg"):
        load_autopilot_config(path)


def test_missing_estimator_key_names_file_and_key(tmp_path):
    """GIVEN [estimator.measurement] without pitot_sigma_pa WHEN loaded THEN ConfigError."""
    lines = [
        ln for ln in AUTOPILOT_TOML.read_text().splitlines() if not ln.startswith("pitot_sigma_pa")
    ]
    path = tmp_path / "ap.toml"
    path.write_text("\n".join(lines))
    with pytest.raises(ConfigError, match=r"ap\.toml.*estimator\.measurement\.pitot_sigma_pa"):
        load_autopilot_config(path)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("estimator.measurement.mag_sigma_gauss", -0.002, "mag_sigma_gauss"),
        ("estimator.gate_probability", 1.5, "gate_probability"),
        ("estimator.history_length", 2.5, "history_length"),
        ("estimator.measurement.vane_time_constant_s", 1.0, "vane_time_constant_s"),
        ("estimator.earth_field_ned_gauss", [0.2, 0.0], "earth_field_ned_gauss"),
    ],
)
def test_out_of_range_estimator_value_is_an_error(key, value, message):
    """GIVEN a bad value WHEN loaded THEN ConfigError naming the file and the key."""
    with pytest.raises(ConfigError, match=rf"autopilot\.toml.*{message}"):
        load_autopilot_config(AUTOPILOT_TOML, overrides={key: value})
