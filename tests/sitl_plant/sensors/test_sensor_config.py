"""The sensor config loader: shipped file valid and converted; bad keys named with the file."""

import math
import shutil
import tomllib

import numpy as np
import pytest

from simlink.config import ConfigError
from sitl_plant.sensor_config import load_sensor_config, parse_sensor_config

from ...conftest import CONFIGS  # noqa: TID252

SOURCE = str(CONFIGS / "sensors.toml")


def shipped():
    return tomllib.loads((CONFIGS / "sensors.toml").read_text())


def test_shipped_config_loads_in_si(sensor_config):
    # GIVEN the shipped configs/sensors.toml
    p = sensor_config.params
    # THEN the seed, periods and converted units are as the file states
    assert sensor_config.seed == 1
    assert (
        p.imu.period_us,
        p.mag.period_us,
        p.baro.period_us,
        p.pitot.period_us,
        p.vanes.period_us,
        p.gps.period_us,
    ) == (4000, 20_000, 20_000, 20_000, 20_000, 100_000)
    assert p.gps.latency_us == 100_000
    assert p.imu.gyro_bias_sigma_rad_s == pytest.approx(math.radians(3.0) / 3600, rel=1e-15)
    assert p.imu.gyro_noise_density_rad_s_sqrt_hz == pytest.approx(math.radians(0.12) / 60)
    assert p.imu.accel_bias_sigma_m_s2 == pytest.approx(9.80665e-3, rel=1e-15)
    assert p.vanes.noise_sigma_rad == pytest.approx(math.radians(0.1), rel=1e-15)
    np.testing.assert_array_equal(p.mag.earth_field_ned_gauss, [0.21, 0.0, 0.43])
    np.testing.assert_array_equal(p.imu.lever_arm_b_m, [0.0, 0.0, 0.0])
    # AND the per-sample sigmas are those the file's comments promise
    assert math.degrees(p.imu.gyro_sigma_rad_s) == pytest.approx(0.032, abs=5e-4)
    assert p.imu.accel_sigma_m_s2 == pytest.approx(0.011, abs=5e-4)


def test_default_path_is_the_shipped_file(monkeypatch):
    monkeypatch.chdir(CONFIGS.parent)
    assert load_sensor_config().source.endswith("sensors.toml")


def _error(data):
    with pytest.raises(ConfigError) as exc:
        parse_sensor_config(data, SOURCE)
    return str(exc.value)


def test_unknown_key_is_named_with_the_file():
    data = shipped()
    data["imu"]["gyro"]["bias_wlak_deg_h_sqrt_h"] = 0.1
    assert _error(data) == (
        f"{SOURCE}: 'imu.gyro.bias_wlak_deg_h_sqrt_h' is not a known key (the table takes: "
        "angle_random_walk_deg_sqrt_h, bias_walk_deg_h_sqrt_h, resolution_deg_s, "
        "turn_on_bias_sigma_deg_h)"
    )


def test_missing_key_is_named_with_the_file():
    data = shipped()
    del data["gps"]["latency_s"]
    assert _error(data) == f"{SOURCE}: 'gps.latency_s' is missing"


def test_negative_sigma_is_named_with_the_file():
    data = shipped()
    data["baro"]["pressure_noise_sigma_pa"] = -2.0
    assert (
        _error(data) == f"{SOURCE}: 'baro.pressure_noise_sigma_pa' must be in [0, 1000] Pa, got -2"
    )


@pytest.mark.parametrize(
    ("section", "key", "value", "why"),
    [
        (
            "mag",
            "rate_hz",
            60.0,
            "must give a period of a whole number of microseconds, got 60 Hz "
            "(period 1e6/60 = 16666.666666666668 us)",
        ),
        (
            "mag",
            "rate_hz",
            40.0,
            "must give a period that is a multiple of the IMU period 4000 us, got 40 Hz "
            "(period 25000 us)",
        ),
        ("gps", "rate_hz", 0.0, "must be in [0.1, 10000] Hz, got 0"),
        ("gps", "latency_s", 3, "must be in [0, 2] s, got 3"),
        ("vanes", "noise_sigma_deg", "0.1", "must be a number, got '0.1'"),
        ("vanes", "noise_sigma_deg", 6, "must be in [0, 5] deg, got 6"),
        ("mag", "earth_field_ned_gauss", [0.2, 0.4], "must be a list of 3 numbers, got [0.2, 0.4]"),
        ("imu", "lever_arm_b_m", [0.0, 0.0, 100.0], "element 2 must be in [-20, 20] m, got 100"),
        ("imu.gyro", "turn_on_bias_sigma_deg_h", True, "must be a number, got True"),
        ("imu.gyro", "angle_random_walk_deg_sqrt_h", 11, "must be in [0, 10] deg/sqrt(h), got 11"),
        ("imu.accel", "turn_on_bias_sigma_mg", 2000, "must be in [0, 1000] mg, got 2000"),
    ],
)
def test_bad_values_are_named(section, key, value, why):
    data = shipped()
    table = data
    for part in section.split("."):
        table = table[part]
    table[key] = value
    assert _error(data) == f"{SOURCE}: '{section}.{key}' {why}"


def test_seed_must_be_a_non_negative_integer():
    for bad, why in (
        (-1, "must be in [0, 9223372036854775807], got -1"),
        (1.5, "must be an integer, got 1.5"),
    ):
        data = shipped()
        data["seed"] = bad
        assert _error(data) == f"{SOURCE}: 'seed' {why}"


def test_an_override_applies_and_an_unknown_override_is_named(tmp_path):
    # GIVEN a copy of the shipped file
    path = tmp_path / "sensors.toml"
    shutil.copy(CONFIGS / "sensors.toml", path)
    # WHEN it is loaded with overrides
    config = load_sensor_config(
        path, {"gps.latency_s": 0.2, "imu.gyro.resolution_deg_s": 0.01, "seed": 7}
    )
    # THEN they replace the file's values, converted like the file's
    assert config.seed == 7
    assert config.params.gps.latency_us == 200_000
    assert config.params.imu.gyro_resolution_rad_s == pytest.approx(math.radians(0.01))
    with pytest.raises(ConfigError) as exc:
        load_sensor_config(path, {"gps.latency": 0.2})
    assert str(exc.value) == (
        f"{path}: 'gps.latency' is not a key of the file (an override replaces one)"
    )


def test_missing_file_and_bad_toml_are_named(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_sensor_config(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = \n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_sensor_config(bad)


def test_an_override_of_the_frame_rate_sets_the_frame_period(tmp_path):
    # GIVEN a copy of the shipped file, the IMU at 500 Hz by override
    path = tmp_path / "sensors.toml"
    shutil.copy(CONFIGS / "sensors.toml", path)
    loaded = load_sensor_config(path, {"imu.rate_hz": 500.0})
    # THEN the frame period is the IMU's, 1e6 / 500 = 2000 us
    assert loaded.frame_period_us == 2000
    assert loaded.params.imu.period_us == 2000
