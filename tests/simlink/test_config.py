"""The shared strict reader: its one error format, overrides, and finding the shipped files."""

import math

import pytest

from simlink.config import (
    ConfigError,
    Table,
    apply_overrides,
    default_config_path,
    load_toml,
    parse_overrides,
    show_value,
    unit_of_key,
)

F = "f.toml"


def _why(action):
    with pytest.raises(ConfigError) as exc:
        action()
    return str(exc.value)


# ------------------------------------------------------------------ the one format
def test_a_missing_key():
    table = Table({"a": {}}, F).sub("a")
    assert _why(lambda: table.number("span_m")) == "f.toml: 'a.span_m' is missing"


def test_an_unknown_key_lists_what_the_table_takes():
    table = Table({"span_m": 1.0, "mass_kg": 2.0, "spn_m": 3}, F)
    table.number("span_m")
    table.number("mass_kg")
    assert _why(table.finish) == (
        "f.toml: 'spn_m' is not a known key (the table takes: mass_kg, span_m)"
    )


@pytest.mark.parametrize(
    ("read", "value", "why"),
    [
        (lambda t: t.number("k"), "1", "must be a number, got '1'"),
        (lambda t: t.number("k"), True, "must be a number, got True"),
        (lambda t: t.integer("k"), 4.0, "must be an integer, got 4.0"),
        (lambda t: t.boolean("k"), 1, "must be true or false, got 1"),
        (lambda t: t.text("k"), 1, "must be a string, got 1"),
        (lambda t: t.choice("k", ("a", "b")), "c", "must be 'a' or 'b', got 'c'"),
        (lambda t: t.vector("k", 3), [1, 2], "must be a list of 3 numbers, got [1, 2]"),
        (lambda t: t.vector("k", 2), [1, "x"], "must be a list of 2 numbers, got [1, 'x']"),
        (lambda t: t.sub("k"), 3, "must be a table, got 3"),
        (lambda t: t.tables("k"), [], "must be one or more [[k]] tables, got []"),
    ],
)
def test_a_wrong_type(read, value, why):
    table = Table({"k": value}, F, "top")
    assert _why(lambda: read(table)) == f"f.toml: 'top.k' {why}"


@pytest.mark.parametrize(
    ("key", "value", "low", "high", "why"),
    [
        ("limit_deg", 100, 0.1, 90.0, "must be in [0.1, 90] deg, got 100"),
        ("rate_limit_deg_s", 0.5, 1.0, 2000.0, "must be in [1, 2000] deg/s, got 0.5"),
        ("ixx_kg_m2", -1.0, 0.0, None, "must be >= 0 kg m^2, got -1"),
        ("coefficient_amplitude", 1.0, None, 0.99, "must be <= 0.99, got 1"),
        ("step_us", math.inf, 100, 10000, "must be in [100, 10000] us, got inf"),
        ("rate_hz", math.nan, 0.1, 1e4, "must be in [0.1, 10000] Hz, got nan"),
    ],
)
def test_out_of_range_names_the_range_in_the_keys_unit(key, value, low, high, why):
    table = Table({key: value}, F, "t")
    assert _why(lambda: table.number(key, low, high)) == f"f.toml: 't.{key}' {why}"


def test_without_a_range_any_number_passes():
    table = Table({"x": math.inf, "y": 3}, F)
    assert table.number("x") == math.inf
    assert table.number("y") == 3.0 and isinstance(table.number("y"), float)


def test_a_vector_element_out_of_range_is_named():
    table = Table({"lever_arm_b_m": [0.0, 30.0, 0.0]}, F, "imu")
    assert _why(lambda: table.vector("lever_arm_b_m", 3, -20.0, 20.0)) == (
        "f.toml: 'imu.lever_arm_b_m' element 1 must be in [-20, 20] m, got 30"
    )


def test_an_array_of_tables_is_named_by_index():
    top = Table({"segment": [{"a": 1}, {"b": 2}]}, F)
    first, second = top.tables("segment")
    assert first.number("a") == 1.0
    assert _why(lambda: second.number("a")) == "f.toml: 'segment[1].a' is missing"


def test_units_from_key_names():
    cases = {
        "span_m": "m",
        "wing_area_m2": "m^2",
        "gravity_m_s2": "m/s^2",
        "engine_momentum_kg_m2_s": "kg m^2/s",
        "angle_random_walk_deg_sqrt_h": "deg/sqrt(h)",
        "bias_walk_deg_h_sqrt_h": "deg/h/sqrt(h)",
        "gyro_noise_density_deg_s_rt_hz": "deg/s/sqrt(Hz)",
        "disturbance_amplitude_nm": "N m",
        "temperature_noise_sigma_k": "K",
        "xcg_frac_cbar": "",
        "seed": "",
    }
    assert {k: unit_of_key(k) for k in cases} == cases


def test_show_value_prints_numbers_exactly():
    assert [show_value(v) for v in (40.0, 0.25, 7, True, "x")] == ["40", "0.25", "7", "True", "'x'"]


# ------------------------------------------------------------------ files
def test_absent_and_malformed_files(tmp_path):
    assert _why(lambda: load_toml(tmp_path / "none.toml")) == (
        f"{tmp_path / 'none.toml'}: no such config file"
    )
    bad = tmp_path / "bad.toml"
    bad.write_text("a = \n")
    assert _why(lambda: load_toml(bad)).startswith(f"{bad}: not valid TOML: ")


def test_shipped_configs_are_found(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("autopilot.toml", "plant.toml", "sensors.toml", "scenarios/paper.toml"):
        assert default_config_path(name).is_file()


# ------------------------------------------------------------------ overrides
def test_parse_overrides_reads_values_as_toml_else_text():
    assert parse_overrides(["a.b=1", " c = [1, 2.5] ", "d=hello", "e='x y'", "f=true"]) == {
        "a.b": 1,
        "c": [1, 2.5],
        "d": "hello",
        "e": "x y",
        "f": True,
    }


@pytest.mark.parametrize("item", ["nokey", "=3"])
def test_parse_overrides_refuses_an_item_without_a_key(item):
    assert _why(lambda: parse_overrides([item])) == f"--set {item!r}: expected dotted.key=value"


def test_apply_overrides_replaces_existing_keys_in_a_copy():
    data = {"a": {"b": {"c": 1}}, "x": 2}
    out = apply_overrides(data, {"a.b.c": 5, "x": 3}, F)
    assert out == {"a": {"b": {"c": 5}}, "x": 3}
    assert data == {"a": {"b": {"c": 1}}, "x": 2}


@pytest.mark.parametrize("dotted", ["a.b.d", "a.z.c", "x.y", "nope"])
def test_apply_overrides_refuses_a_key_the_file_lacks(dotted):
    data = {"a": {"b": {"c": 1}}, "x": 2}
    assert _why(lambda: apply_overrides(data, {dotted: 0}, F)) == (
        f"f.toml: '{dotted}' is not a key of the file (an override replaces one)"
    )
