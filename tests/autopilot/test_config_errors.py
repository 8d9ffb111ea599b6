"""Out-of-range values of configs/autopilot.toml: one line naming the file and the dotted key.

Every range check (the dataclasses' own and the loader's) is hit once through
``load_autopilot_config`` with one override of the shipped config. The message must be
``<file>: '<dotted.key>' <what is wrong, in the key's units>, got <value>``; degree keys
show their range in degrees. The dataclasses, built without the loader, name the field.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from autopilot import config as config_module
from autopilot.config import load_autopilot_config
from autopilot.control.actuator_model import ActuatorModelParams
from autopilot.control.gains import (
    BaselineGains,
    CommandFilterGains,
    FieldError,
    NdoGains,
    NtdGains,
    SurfaceLimits,
)
from autopilot.estimation.types import EkfParams
from simlink.config import ConfigError

AUTOPILOT_TOML = Path(__file__).resolve().parents[2] / "configs" / "autopilot.toml"

#: (dotted key, out-of-range value, a fragment the message must also hold)
CASES = [
    # top level (loader checks)
    ("controller", "pid", "must be 'tsmc' or 'baseline', got 'pid'"),
    ("control_rate_hz", 20, "must be in [50, 1000] Hz, got 20"),
    ("telemetry_rate_hz", 0, "must be in [1, 250] Hz, got 0"),
    # OnboardModelParams (every loading is checked, not only the chosen one)
    ("onboard_model.loadings.standard.mass_kg", 100, "must be in (5000, 20000) kg, got 100"),
    ("onboard_model.loadings.paper.mass_kg", 30000, "(5000, 20000) kg, got 30000"),
    ("onboard_model.loadings.standard.xcg_frac_mac", 0.5, "must be in (0.2, 0.45), got 0.5"),
    ("onboard_model.inertia.ixx_kg_m2", 0, "must be > 0 kg m^2, got 0"),
    ("onboard_model.inertia.iyy_kg_m2", -1.0, "must be > 0 kg m^2, got -1"),
    ("onboard_model.inertia.izz_kg_m2", 0, "must be > 0 kg m^2, got 0"),
    ("onboard_model.inertia.ixz_kg_m2", 40000, "positive-definite inertia matrix), got 40000"),
    # CommandFilterGains
    ("control.command_filter.natural_frequency_rad_s", 60, "must be in (0, 50] rad/s, got 60"),
    ("control.command_filter.damping_ratio", 1.0, "must be in (0, 1)"),
    # NtdGains
    ("control.ntd.gamma", -5, "must be in (0, 10000], got -5"),
    ("control.ntd.delta", 2, "must be in (0, 1], got 2"),
    ("control.ntd.substeps", 0, "must be in [1, 64], got 0"),
    ("control.ntd.damping_ratio", 3, "must be in [0, 2], got 3"),
    # NdoGains
    ("control.ndo.outer_gain_1_s", 0.25, "must be > 0.25 1/s (paper: L1 > I/4), got 0.25"),
    ("control.ndo.inner_gain_1_s", 0, "must be > 0 1/s, got 0"),
    # SurfaceLimits: keys in degrees, the (0, 0.6] rad range shown in degrees
    ("control.limits.elevator_deg", 40, "must be in (0, 34.37] deg, got 40"),
    ("control.limits.aileron_deg", 0, "must be in (0, 34.37] deg, got 0"),
    ("control.limits.rudder_deg", -30.0, "must be in (0, 34.37] deg, got -30"),
    # TsmcGains: vector keys name the element and its axis
    ("control.tsmc.k1", [10.0, 1.0, 10.0], "element 1 (beta) must be > 1 (stability"),
    ("control.tsmc.k2", [5.0, 5.0, 0.0], "element 2 (r) must be > 0, got 0"),
    ("control.tsmc.k3", [-0.1, 0.1, 0.1], "element 0 (p) must be > 0, got -0.1"),
    ("control.tsmc.surface_coefficient", [0.5, math.inf, 0.5], "element 1 (q) must be > 0"),
    ("control.tsmc.rho1", 10, "must be a positive odd integer, got 10"),
    ("control.tsmc.rho2", -7, "must be a positive odd integer, got -7"),
    ("control.tsmc.rho1", 15, "must be in (7, 14) with rho2 = 7 (1 < rho1/rho2 < 2), got 15"),
    ("control.tsmc.e2dot_source", "both", "must be 'model' or 'measured', got 'both'"),
    ("control.tsmc.e2dot_filter_tau_s", 0, "must be > 0 s, got 0"),
    ("control.tsmc.rate_anti_windup_margin", 0.5, "must be >= 1 or inf"),
    # BaselineGains: k1 > 1 as the TSMC's (stability condition k1 > I), k2 > 0
    ("control.baseline.k1", [0.5, 10.0, 10.0], "element 0 (alpha) must be > 1 (stability"),
    ("control.baseline.k1", [10.0, 10.0, 1.0], "element 2 (phi) must be > 1"),
    ("control.baseline.k2", [0, 0, 0], "element 0 (p) must be > 0, got 0"),
    # ActuatorModelParams: the rate vector comes from three scalar deg/s keys
    ("actuator_model.bandwidth_rad_s", 300, "must be in (0, 200] rad/s, got 300"),
    ("actuator_model.elevator_rate_limit_deg_s", 0, "must be > 0 deg/s or inf"),
    ("actuator_model.rudder_rate_limit_deg_s", -120, "must be > 0 deg/s or inf"),
    # EkfParams (the sigmas and walks: all of them below, in test_every_estimator_key_...)
    ("estimator.gravity_m_s2", 9.5, "must be in [9.7, 9.9] m/s^2, got 9.5"),
    ("estimator.earth_field_ned_gauss", [0.01, 0.0, 0.0], "norm in (0.1, 1) gauss"),
    ("estimator.gate_probability", 1.0, "must be in (0.5, 1), got 1"),
    ("estimator.history_length", 4, "must be in [8, 4096], got 4"),
    ("estimator.measurement.vane_time_constant_s", 1.0, "must be in [0, 0.5] s, got 1"),
    ("estimator.measurement.vane_sigma_deg", 0, "must be > 0 deg, got 0"),
    ("estimator.process.gyro_noise_density_deg_s_rt_hz", -1, "> 0 deg/s/sqrt(Hz), got -1"),
    ("estimator.process.gyro_bias_walk_deg_s_rt_s", -1, ">= 0 deg/s/sqrt(s), got -1"),
    ("estimator.initial.gyro_bias_sigma_deg_s", 0, "must be > 0 deg/s, got 0"),
    ("estimator.measurement.baro_temperature_sigma_k", -0.2, "must be >= 0, got -0.2"),
    ("estimator.measurement.pitot_sigma_pa", math.nan, "must be > 0, got nan"),
    # failsafe and envelope (loader checks)
    ("failsafe.sensor_hold_s", 0, "must be in (0, 600] s, got 0"),
    ("failsafe.gcs_hold_s", 700, "must be in (0, 600] s, got 700"),
    ("failsafe.sensor_wings_level_s", 0.4, "(0.5, 600] s (above 'failsafe.sensor_hold_s')"),
    ("failsafe.gcs_wings_level_s", 5.0, "(5, 600] s (above 'failsafe.gcs_hold_s'), got 5"),
    ("envelope.alpha_max_deg", 50, "must be in (0, 45] deg, got 50"),
    ("envelope.beta_max_deg", 0, "must be in (0, 30] deg, got 0"),
    ("envelope.phi_max_deg", 181, "must be in (0, 180] deg, got 181"),
]


def _error(overrides: dict[str, object]) -> str:
    with pytest.raises(ConfigError) as exc:
        load_autopilot_config(AUTOPILOT_TOML, overrides=overrides)
    message = str(exc.value)
    assert "\n" not in message, message
    return message


@pytest.mark.parametrize(("key", "value", "fragment"), CASES, ids=[f"{k}={v}" for k, v, _ in CASES])
def test_out_of_range_value_names_the_file_and_the_dotted_key(key, value, fragment):
    # WHEN the shipped config is loaded with one value out of its range
    message = _error({key: value})
    # THEN one line: the file, the exact dotted key, what is wrong (with the range)
    assert message.startswith(f"{AUTOPILOT_TOML}: '{key}' "), message
    assert fragment in message, message
    if "_deg" in key:  # a degree key's range is in degrees
        assert " deg" in message, message


def _file_error(tmp_path, edit) -> tuple[Path, str]:
    """The error of a copy of the shipped file with one text edit."""
    path = tmp_path / "autopilot.toml"
    path.write_text(edit(AUTOPILOT_TOML.read_text()))
    with pytest.raises(ConfigError) as exc:
        load_autopilot_config(path)
    return path, str(exc.value)


def test_a_missing_key_is_named_exactly(tmp_path):
    # GIVEN the shipped file without [control.ntd] gamma
    path, message = _file_error(
        tmp_path,
        lambda text: "\n".join(
            line for line in text.splitlines() if not line.startswith("gamma =")
        ),
    )
    # THEN one line: the file, the dotted key, "is missing"
    assert message == f"{path}: 'control.ntd.gamma' is missing"


def test_an_unknown_key_is_named_exactly_with_the_keys_the_table_takes(tmp_path):
    # GIVEN the shipped file with a misspelt key in [control.ndo]
    path, message = _file_error(
        tmp_path, lambda text: text.replace("[control.ndo]\n", "[control.ndo]\nouter_gain = 1\n")
    )
    # THEN the file, the dotted key, and what the table takes
    assert message == (
        f"{path}: 'control.ndo.outer_gain' is not a known key (the table takes: "
        "inner_gain_1_s, outer_gain_1_s)"
    )


@pytest.mark.parametrize(
    ("key", "value", "why"),
    [
        ("control_rate_hz", "fast", "must be a number, got 'fast'"),
        ("control.ntd.substeps", 4.5, "must be an integer, got 4.5"),
        ("control.tsmc.k2", "abc", "must be a list of 3 numbers, got 'abc'"),
        ("control.limits.elevator_deg", True, "must be a number, got True"),
    ],
)
def test_a_wrong_type_is_named_exactly(key, value, why):
    assert _error({key: value}) == f"{AUTOPILOT_TOML}: '{key}' {why}"


def test_an_out_of_range_value_is_named_exactly():
    assert _error({"control.ntd.gamma": -5}) == (
        f"{AUTOPILOT_TOML}: 'control.ntd.gamma' must be in (0, 10000], got -5"
    )
    assert _error({"envelope.phi_max_deg": 181}) == (
        f"{AUTOPILOT_TOML}: 'envelope.phi_max_deg' must be in (0, 180] deg, got 181"
    )


def test_every_estimator_sigma_and_walk_names_its_key():
    # GIVEN every [estimator] key with a "> 0" or ">= 0" range
    ranged = {
        "gravity_m_s2",
        "earth_field_ned_gauss",
        "gate_probability",
        "history_length",
        "vane_time_constant_s",
    }
    for field, (part, key) in config_module._ESTIMATOR_KEYS.items():
        if field in ranged:
            continue
        dotted = ".".join(p for p in ("estimator", part, key) if p)
        # WHEN it is set negative THEN the error names exactly that key, in its units
        message = _error({dotted: -1})
        assert message.startswith(f"{AUTOPILOT_TOML}: '{dotted}' must be >"), message
        assert message.endswith(", got -1"), message
        assert (" deg" in message) == ("_deg" in key), message


def test_estimator_key_table_covers_every_ekf_field():
    fields = {f.name for f in dataclasses.fields(EkfParams) if f.init}
    assert set(config_module._ESTIMATOR_KEYS) == fields


def test_the_ntd_sub_step_check_names_its_keys():
    message = _error({"control.ntd.gamma": 1e4, "control.ntd.delta": 1e-3})
    assert message.startswith(
        f"{AUTOPILOT_TOML}: 'control.ntd.gamma' = 10000 with "
        f"'control.ntd.delta' = 0.001 is too stiff for "
        f"'control.ntd.substeps' = 4 at 'control_rate_hz' = 250"
    )
    assert "h sqrt(gamma/delta) = 3.16 must be < 1" in message


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("control.tsmc.k2", [1, "a", 3]),
        ("control.tsmc.k2", [1, 2]),
        ("control.baseline.k1", [True, 10, 10]),
        ("estimator.earth_field_ned_gauss", 0.5),
    ],
)
def test_mistyped_vector_names_the_key(key, value):
    message = _error({key: value})
    assert message.startswith(f"{AUTOPILOT_TOML}: '{key}' must be a list of 3 numbers, got ")


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("control.ntd.substeps", 4.5),
        ("control.tsmc.rho1", 11.0),
        ("control.tsmc.rho2", "7"),
        ("estimator.history_length", 64.5),
    ],
)
def test_non_integer_names_the_key(key, value):
    message = _error({key: value})
    assert message.startswith(f"{AUTOPILOT_TOML}: '{key}' must be an integer, got ")


def test_a_baseline_k1_above_one_loads():
    cfg = load_autopilot_config(AUTOPILOT_TOML, overrides={"control.baseline.k1": [1.01, 2.0, 3.0]})
    np.testing.assert_array_equal(cfg.baseline.k1, [1.01, 2.0, 3.0])


# ------------------------------------------------- the dataclasses alone name the field
def test_dataclasses_built_outside_the_loader_name_the_field(ap_config):
    tsmc = ap_config.tsmc
    cases = [
        (
            lambda: NtdGains(gamma=-5.0, delta=0.01, substeps=4),
            "gamma must be in (0, 10000], got -5",
            "gamma",
            None,
        ),
        (
            lambda: SurfaceLimits(0.7, 0.3, 0.3),
            "elevator_rad must be in (0, 0.6] rad, got 0.7",
            "elevator_rad",
            None,
        ),
        (
            lambda: CommandFilterGains(4.0, 1.5),
            "damping_ratio must be in (0, 1) (the underdamped form), got 1.5",
            "damping_ratio",
            None,
        ),
        (
            lambda: NdoGains(0.1, 5.0),
            "outer_gain_1_s must be > 0.25 1/s (paper: L1 > I/4), got 0.1",
            "outer_gain_1_s",
            None,
        ),
        (
            lambda: BaselineGains(
                np.array([10.0, 1.0, 10.0]),
                np.full(3, 5.0),
                tsmc.command_filter,
                tsmc.ntd,
                tsmc.ndo,
                tsmc.limits,
            ),
            "k1 element 1 (beta) must be > 1 (stability condition k1 > I), got 1",
            "k1",
            1,
        ),
        (
            lambda: ActuatorModelParams(20.2, tsmc.limits, np.array([1.0, 0.0, 1.0])),
            "rate_limits_rad_s element 1 (aileron) must be > 0 rad/s or inf",
            "rate_limits_rad_s",
            1,
        ),
        (
            lambda: dataclasses.replace(ap_config.estimator, vane_sigma_rad=-0.1),
            "vane_sigma_rad must be > 0, got -0.1",
            "vane_sigma_rad",
            None,
        ),
    ]
    for build, message, field, index in cases:
        with pytest.raises(FieldError) as exc:
            build()
        assert str(exc.value).startswith(message), str(exc.value)
        assert (exc.value.field, exc.value.index) == (field, index)
        assert isinstance(exc.value, ConfigError)


def test_inf_is_allowed_only_where_it_means_off(ap_config):
    # rate limits and the anti-windup margin take inf ("off"); a gain does not
    tsmc = ap_config.tsmc
    params = ActuatorModelParams(20.2, tsmc.limits, np.full(3, math.inf))
    assert np.all(np.isinf(params.rate_saturation_gap_rad))
    assert dataclasses.replace(tsmc, rate_anti_windup_margin=math.inf).packed is not None
    with pytest.raises(FieldError, match=r"^k2 element 0 \(p\) must be > 0, got inf"):
        dataclasses.replace(tsmc, k2=np.array([math.inf, 5.0, 5.0]))
