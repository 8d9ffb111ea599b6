"""The sensor config loader: shipped file valid and converted; bad keys named with the file."""

import math
import shutil
import tomllib

import numpy as np
import pytest

from sitl_plant.config import ConfigError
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


def test_unknown_key_is_named_with_the_file():
    data = shipped()
    data["imu"]["gyro"]["bias_wlak_deg_h_sqrt_h"] = 0.1
    with pytest.raises(
        ConfigError,
        match=r"sensors\.toml: unknown key "
        r"'imu\.gyro\.bias_wlak_deg_h_sqrt_h'",
    ):
        parse_sensor_config(data, SOURCE)


def test_missing_key_is_named_with_the_file():
    data = shipped()
    del data["gps"]["latency_s"]
    with pytest.raises(ConfigError, match=r"sensors\.toml: missing key 'gps\.latency_s'"):
        parse_sensor_config(data, SOURCE)


def test_negative_sigma_is_named_with_the_file():
    data = shipped()
    data["baro"]["pressure_noise_sigma_pa"] = -2.0
    with pytest.raises(
        ConfigError,
        match=r"sensors\.toml: key 'baro\.pressure_noise_sigma_pa'"
        r": -2\.0 outside",
    ):
        parse_sensor_config(data, SOURCE)


@pytest.mark.parametrize(
    ("section", "key", "value", "why"),
    [
        ("mag", "rate_hz", 60.0, "not a whole number of microseconds"),
        ("mag", "rate_hz", 40.0, "not a multiple of the IMU period 4000 us"),
        ("gps", "rate_hz", 0.0, "outside"),
        ("vanes", "noise_sigma_deg", "0.1", "expected float"),
        ("mag", "earth_field_ned_gauss", [0.2, 0.4], "expected 3 numbers"),
        ("imu", "lever_arm_b_m", [0.0, 0.0, 100.0], "outside"),
        ("imu.gyro", "turn_on_bias_sigma_deg_h", True, "expected float"),
    ],
)
def test_bad_values_are_named(section, key, value, why):
    data = shipped()
    table = data
    for part in section.split("."):
        table = table[part]
    table[key] = value
    with pytest.raises(ConfigError, match=rf"'{section}\.{key}'.*{why}"):
        parse_sensor_config(data, SOURCE)


def test_seed_must_be_a_non_negative_integer():
    for bad, why in ((-1, "outside"), (1.5, "expected int")):
        data = shipped()
        data["seed"] = bad
        with pytest.raises(ConfigError, match=rf"'seed'.*{why}"):
            parse_sensor_config(data, SOURCE)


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
    with pytest.raises(ConfigError, match=r"sensors\.toml: override 'gps\.latency': no such"):
        load_sensor_config(path, {"gps.latency": 0.2})


def test_missing_file_and_bad_toml_are_named(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_sensor_config(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = \n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_sensor_config(bad)


def test_the_plant_config_module_loads_the_sensor_config_too(tmp_path):
    # GIVEN the loader reached through sitl_plant.config, as the plant's command line does
    from sitl_plant import config

    path = tmp_path / "sensors.toml"
    shutil.copy(CONFIGS / "sensors.toml", path)
    # THEN it gives the same config, with the frame period of the IMU
    loaded = config.load_sensor_config(path, {"imu.rate_hz": 500.0})
    assert loaded.frame_period_us == 2000
    assert loaded.params.imu.period_us == 2000
