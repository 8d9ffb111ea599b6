"""The plant config loader: shipped file valid; missing, unknown and bad keys named."""

import math
import tomllib

import pytest

from sitl_plant.config import ConfigError, load_plant_config, parse_plant_config

from ..conftest import CONFIGS  # noqa: TID252


def shipped():
    return tomllib.loads((CONFIGS / "plant.toml").read_text())


def test_shipped_config_has_both_loadings_and_the_book_limits(plant_config):
    assert plant_config.loading_name == "standard"
    assert plant_config.loadings["standard"].mass_kg == pytest.approx(9295.48, abs=0.01)
    assert plant_config.loadings["paper"].xcg_frac_cbar == 0.25
    assert plant_config.elevator.limit_rad == pytest.approx(math.radians(25.0))
    assert plant_config.aileron.rate_limit_rad_s == pytest.approx(math.radians(80.0))
    assert plant_config.rudder.limit_rad == pytest.approx(math.radians(30.0))
    assert plant_config.step_us == 1000
    assert not plant_config.uncertainty.coefficient_scaling


def test_missing_key_is_named():
    data = shipped()
    del data["actuators"]["aileron"]["rate_limit_deg_s"]
    with pytest.raises(
        ConfigError,
        match=r"plant\.toml: missing key 'actuators\.aileron\."
        r"rate_limit_deg_s'",
    ):
        parse_plant_config(data, "plant.toml")


def test_unknown_key_is_named():
    data = shipped()
    data["uncertainty"]["coefficient_scalling"] = True
    with pytest.raises(ConfigError, match=r"unknown key 'uncertainty\.coefficient_scalling'"):
        parse_plant_config(data, "plant.toml")


def test_unknown_top_level_key_is_named():
    data = shipped()
    data["extra"] = 1
    with pytest.raises(ConfigError, match=r"unknown key 'extra'"):
        parse_plant_config(data, "plant.toml")


@pytest.mark.parametrize(
    ("section", "key", "value", "why"),
    [
        ("environment", "atmosphere", "mars", "not one of"),
        ("integration", "step_us", 5, "outside"),
        ("geometry", "span_m", "wide", "expected float"),
        ("uncertainty", "moment_disturbance", 1, "expected bool"),
    ],
)
def test_bad_values_are_named(section, key, value, why):
    data = shipped()
    data[section][key] = value
    with pytest.raises(ConfigError, match=rf"'{section}\.{key}'.*{why}"):
        parse_plant_config(data, "plant.toml")


def test_loading_must_name_a_defined_loading():
    data = shipped()
    data["loading"] = "heavy"
    with pytest.raises(ConfigError, match="'loading'.*heavy"):
        parse_plant_config(data, "plant.toml")


def test_missing_file_and_bad_toml_are_named(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_plant_config(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("loading = \n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_plant_config(bad)
