"""The plant config loader: shipped file valid; missing, unknown and bad keys named."""

import math
import tomllib

import pytest

from simlink.config import ConfigError
from sitl_plant.config import load_plant_config, parse_plant_config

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


def _error(data):
    with pytest.raises(ConfigError) as exc:
        parse_plant_config(data, "plant.toml")
    return str(exc.value)


def test_missing_key_is_named():
    data = shipped()
    del data["actuators"]["aileron"]["rate_limit_deg_s"]
    assert _error(data) == "plant.toml: 'actuators.aileron.rate_limit_deg_s' is missing"


def test_unknown_key_is_named():
    data = shipped()
    data["uncertainty"]["coefficient_scalling"] = True
    assert _error(data) == (
        "plant.toml: 'uncertainty.coefficient_scalling' is not a known key (the table takes: "
        "coefficient_amplitude, coefficient_omega_rad_s, coefficient_scaling, "
        "disturbance_amplitude_nm, disturbance_omega_rad_s, moment_disturbance)"
    )


def test_unknown_top_level_key_is_named():
    data = shipped()
    data["extra"] = 1
    assert _error(data).startswith("plant.toml: 'extra' is not a known key (the table takes: ")


@pytest.mark.parametrize(
    ("section", "key", "value", "why"),
    [
        ("environment", "atmosphere", "mars", "must be 'stevens_lewis' or 'isa1976', got 'mars'"),
        ("integration", "step_us", 5, "must be in [100, 10000] us, got 5"),
        ("integration", "step_us", 1000.0, "must be an integer, got 1000.0"),
        ("geometry", "span_m", "wide", "must be a number, got 'wide'"),
        ("geometry", "span_m", 200, "must be in [1, 100] m, got 200"),
        ("geometry", "span_m", float("nan"), "must be in [1, 100] m, got nan"),
        ("inertia", "ixx_kg_m2", -1.0, "must be in [0, 10000000] kg m^2, got -1"),
        ("environment", "gravity_m_s2", 11, "must be in [9, 10.5] m/s^2, got 11"),
        ("uncertainty", "moment_disturbance", 1, "must be true or false, got 1"),
        (
            "uncertainty",
            "disturbance_amplitude_nm",
            [1.0, 2.0],
            "must be a list of 3 numbers (roll, pitch, yaw), got [1.0, 2.0]",
        ),
        ("uncertainty", "coefficient_omega_rad_s", -1, "must be in [0, 1000] rad/s, got -1"),
    ],
)
def test_bad_values_are_named(section, key, value, why):
    data = shipped()
    data[section][key] = value
    assert _error(data) == f"plant.toml: '{section}.{key}' {why}"


def test_a_servo_limit_out_of_range_names_the_nested_key_in_degrees():
    data = shipped()
    data["actuators"]["elevator"]["limit_deg"] = 100
    assert _error(data) == (
        "plant.toml: 'actuators.elevator.limit_deg' must be in [0.1, 90] deg, got 100"
    )


def test_a_table_that_is_not_a_table_is_named():
    data = shipped()
    data["geometry"] = 3
    assert _error(data) == "plant.toml: 'geometry' must be a table, got 3"


def test_loading_must_name_a_defined_loading():
    data = shipped()
    data["loading"] = "heavy"
    assert _error(data) == (
        "plant.toml: 'loading' must name one of the [loadings] ['paper', 'standard'], got 'heavy'"
    )


def test_missing_file_and_bad_toml_are_named(tmp_path):
    with pytest.raises(ConfigError) as exc:
        load_plant_config(tmp_path / "absent.toml")
    assert str(exc.value) == f"{tmp_path / 'absent.toml'}: no such config file"
    bad = tmp_path / "bad.toml"
    bad.write_text("loading = \n")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_plant_config(bad)
