"""Parameter protocol: ranges, the conditions between values, and sets in flight."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from autopilot.control.actuator_model import actuator_kernel
from autopilot.control.disturbance_observer import retune_observers
from autopilot.control.layout import gains_view, output_view, state_view
from autopilot.errors import ConfigError
from autopilot.flight.parameters import (
    PARAMS,
    ParamError,
    param_index,
    param_value,
    set_param,
)
from autopilot.flight.step import flight_step, retune_state

#: observer -> (its gain scale, its state z, its estimate M_hat) as record field names
OBSERVERS = {"NDO_L1": ("l1", "z1", "m1_hat"), "NDO_L2": ("l2", "z2", "m2_hat")}


def _cubic(x: np.ndarray) -> np.ndarray:
    """x + x^3/3: the observer shape p(x) = c (x + x^3/3) per unit gain scale."""
    return x + x**3 / 3.0


def _x(estimate, name: str) -> np.ndarray:
    """The observer's channel state in an estimate: x1 (outer) or x2 (inner)."""
    if name == "NDO_L1":
        return np.array([estimate.alpha_rad, estimate.beta_rad, estimate.phi_rad])
    return np.array(estimate.omega_b_rad_s)


# ---------------------------------------------------------------- 1: observer gains in flight
@pytest.mark.parametrize(("name", "value"), [("NDO_L1", 3.0), ("NDO_L2", 8.0), ("NDO_L2", 2.0)])
def test_observer_gain_change_keeps_the_disturbance_estimate(turn, name, value):
    """GIVEN the TSMC engaged in a turn at phi = 50 deg
    WHEN an observer's gain scale c is set between two steps
    THEN at the last input's x the estimate M_hat = z + c (x + x^3/3) is the same with
    the old c and the shifted z as with the new c (to 1e-12), and the other observer is
    untouched."""
    gain, z, _ = OBSERVERS[name]
    law = set_param(turn.law, name, value)
    c_old = float(getattr(gains_view(turn.law.gains), gain))
    c_new = float(getattr(gains_view(law.gains), gain))
    assert (c_old, c_new) == ((2.0 if name == "NDO_L1" else 5.0), value)
    x = _x(turn.last.estimate, name)
    before = turn.state.controller.copy()
    after = retune_state(turn.state, law)
    np.testing.assert_array_equal(turn.state.controller, before)  # pure: input untouched
    z_before, z_after = state_view(before), state_view(after.controller)
    m_before = getattr(z_before, z) + c_old * _cubic(x)
    m_after = getattr(z_after, z) + c_new * _cubic(x)
    assert np.abs(m_after - m_before).max() <= 1e-12
    assert np.abs(m_after - m_before).max() < 1e-9 * np.abs((c_new - c_old) * _cubic(x)).max()
    other = "z2" if z == "z1" else "z1"
    np.testing.assert_array_equal(getattr(z_after, other), getattr(z_before, other))
    assert after.controller_gains is law.gains


@pytest.mark.parametrize(("name", "value"), [("NDO_L1", 3.0), ("NDO_L2", 8.0)])
def test_observer_gain_set_in_flight_moves_neither_estimate_nor_surfaces(turn, name, value):
    """GIVEN the TSMC engaged in a turn at phi = 50 deg
    WHEN the next frame is flown with the observer gain scale set from c to c' (and,
    for comparison, with c kept, and with c' but the observer not shifted)
    THEN unshifted, M_hat jumps by (c' - c)(x + x^3/3) at this step's x (the reviewer's
    62 deg/s of roll-rate command for NDO_L1 2 -> 3); shifted it differs from the c-kept
    step only by (c' - c)(q(x_k) - q(x_k-1)), q = x + x^3/3, and the surface command
    moves less than a tenth of the unshifted command's step."""
    _, _, m_out = OBSERVERS[name]
    law = set_param(turn.law, name, value)
    dc = value - (2.0 if name == "NDO_L1" else 5.0)
    frame = turn.frames[turn.k]
    _, kept = flight_step(turn.state, frame, turn.target, turn.law)
    _, shifted = flight_step(turn.state, frame, turn.target, law)
    unshifted_state = dataclasses.replace(turn.state, controller_gains=law.gains)
    _, unshifted = flight_step(unshifted_state, frame, turn.target, law)
    x_now, x_last = _x(kept.estimate, name), _x(turn.last.estimate, name)
    kept_d, shifted_d, unshifted_d = (
        output_view(o.diagnostics) for o in (kept, shifted, unshifted)
    )
    np.testing.assert_allclose(
        getattr(unshifted_d, m_out) - getattr(kept_d, m_out),
        dc * _cubic(x_now),
        rtol=0,
        atol=1e-12,
    )
    np.testing.assert_allclose(
        getattr(shifted_d, m_out) - getattr(kept_d, m_out),
        dc * (_cubic(x_now) - _cubic(x_last)),
        rtol=0,
        atol=1e-12,
    )
    if name == "NDO_L1":  # the roll-rate virtual command the reviewer saw jump by 62 deg/s
        jump = unshifted_d.x2c_bar - kept_d.x2c_bar
        assert abs(math.degrees(jump[0])) > 50.0
        still = shifted_d.x2c_bar - kept_d.x2c_bar
        assert np.abs(np.degrees(still)).max() < 0.1
    step_unshifted = np.abs(unshifted_d.command - kept_d.command)
    step_shifted = np.abs(shifted_d.command - kept_d.command)
    assert math.degrees(step_unshifted.max()) > 1.0
    assert step_shifted.max() < 0.1 * step_unshifted.max()


def test_a_set_that_is_no_observer_gain_leaves_the_controller_state(turn):
    """GIVEN the engaged TSMC WHEN k2 or the observer gain itself is set to its current
    value THEN retune_state returns the controller state bit for bit (only the gains it
    belongs to are updated)."""
    for name, value in (("CTL_K2_P", 6.0), ("NDO_L1", 2.0), ("NDO_L2", 5.0)):
        law = set_param(turn.law, name, value)
        after = retune_state(turn.state, law)
        np.testing.assert_array_equal(after.controller, turn.state.controller)
        assert after.controller_gains is law.gains


# ---------------------------------------------------------------- 2: surface limits
@pytest.mark.parametrize(
    ("name", "axis", "deg", "command_deg"),
    [("LIM_AIL_DEG", 1, 15.0, 21.0), ("LIM_ELEV_DEG", 0, 30.0, 28.0)],
)
def test_surface_limit_moves_the_onboard_actuator_model_too(tsmc_law, name, axis, deg, command_deg):
    """GIVEN the shipped limits (elevator 25, aileron 21.5, rudder 30 deg)
    WHEN one surface's LIM_* is set (aileron lowered to 15, elevator raised to 30 deg)
    and the onboard actuator model is driven for 2 s by a command inside the old limit
    but beyond the new one (aileron 21), or beyond the old but inside the new (elevator 28)
    THEN the controller's limit and the model's position limit are both the new value,
    the modelled surface settles at min(command, new limit), and the lag corner and the
    rate limits (20.2 rad/s; 60, 80, 120 deg/s) are unchanged."""
    law = set_param(tsmc_law, name, deg)
    assert gains_view(law.gains).limits[axis] == math.radians(deg)
    np.testing.assert_array_equal(law.actuator[1:4][axis], math.radians(deg))
    others = [i for i in range(3) if i != axis]
    np.testing.assert_array_equal(law.actuator[1:4][others], tsmc_law.actuator[1:4][others])
    assert law.actuator[0] == 20.2
    np.testing.assert_allclose(law.actuator[4:7], np.radians([60.0, 80.0, 120.0]), rtol=1e-15)
    surfaces, cmd = np.zeros(3), np.zeros(3)
    cmd[axis] = math.radians(command_deg)
    for _ in range(500):
        surfaces = actuator_kernel(surfaces, cmd, law.dt_s, law.actuator)
    assert math.degrees(surfaces[axis]) == pytest.approx(min(command_deg, deg), abs=1e-6)


# ---------------------------------------------------------------- 3: NTD step size
def test_ntd_gains_the_substep_cannot_resolve_are_refused(tsmc_law):
    """GIVEN 250 Hz with 4 NTD sub-steps (h = 1 ms) and NTD_DELTA = 1e-3
    WHEN NTD_GAMMA = 1e4 is set (h sqrt(gamma/delta) = 3.16, a limit cycle)
    THEN it is refused with the ratio in the reason and the law is unchanged; gamma 900
    (h sqrt(gamma/delta) = 0.95) is accepted."""
    assert tsmc_law.dt_s == 0.004 and gains_view(tsmc_law.gains).ntd_substeps == 4
    law = set_param(tsmc_law, "NTD_DELTA", 1e-3)
    with pytest.raises(ParamError, match=r"NTD_GAMMA = 10000 refused: h sqrt\(g/d\) = 3.16"):
        set_param(law, "NTD_GAMMA", 1e4)
    assert gains_view(set_param(law, "NTD_GAMMA", 900.0).gains).ntd_gamma == 900.0


def test_ntd_refusal_is_at_the_analytic_threshold(tsmc_law):
    """GIVEN a control period of 1/256 s with 4 sub-steps, h = 2^-10 s (binary exact)
    WHEN gamma is set with delta = 2^-10, and delta with gamma = 200
    THEN the threshold h sqrt(gamma/delta) = 1 is gamma = delta / h^2 = 1024 and
    delta = gamma h^2 = 200 * 2^-20: exactly there the set is refused, just inside it
    is accepted (gamma 1023, delta 200 * 2^-20 * (1 + 2^-20))."""
    h = 2.0**-10
    law = set_param(dataclasses.replace(tsmc_law, dt_s=1.0 / 256.0), "NTD_DELTA", 2.0**-10)
    assert law.dt_s / gains_view(law.gains).ntd_substeps == h
    assert gains_view(law.gains).ntd_gamma == 200.0
    with pytest.raises(ParamError, match="refused"):
        set_param(law, "NTD_GAMMA", 2.0**-10 / h**2)
    assert gains_view(set_param(law, "NTD_GAMMA", 1023.0).gains).ntd_gamma == 1023.0
    delta_limit = 200.0 * h**2
    with pytest.raises(ParamError, match="refused"):
        set_param(law, "NTD_DELTA", delta_limit)
    inside = delta_limit * (1.0 + 2.0**-20)
    assert gains_view(set_param(law, "NTD_DELTA", inside).gains).ntd_delta == inside


# ---------------------------------------------------------------- 4: the paper's conditions
@pytest.mark.parametrize(
    ("name", "bound", "above"),
    [
        ("CTL_K1_AOA", 1.0, 1.0 + 1e-6),
        ("CTL_K1_ROLL", 1.0, 1.5),
        ("CTL_K2_P", 0.0, 1e-6),
        ("CTL_K2_R", 0.0, 0.5),
        ("TSMC_K3_Q", 0.0, 1e-6),
    ],
)
def test_paper_conditions_are_strict(tsmc_law, name, bound, above):
    """GIVEN the paper's conditions k1 > 1, k2 > 0, k3 > 0
    WHEN a gain is set to its bound and to just above it
    THEN the bound is refused (the reason shows the open range) and above is accepted."""
    with pytest.raises(ParamError, match=rf"{name} = {bound:g} refused: > {bound:g} "):
        set_param(tsmc_law, name, bound)
    law = set_param(tsmc_law, name, above)
    assert param_value(law, param_index(name)) == above


def test_upper_bounds_stay_inclusive(tsmc_law):
    """GIVEN NTD_DELTA in (0, 1] and LIM_* in (0, 0.6 rad] WHEN set to the bound and just
    beyond THEN the bound is accepted and beyond refused."""
    assert param_value(set_param(tsmc_law, "NTD_DELTA", 1.0), param_index("NTD_DELTA")) == 1.0
    with pytest.raises(ParamError):
        set_param(tsmc_law, "NTD_DELTA", 1.0 + 1e-12)
    deg = math.degrees(0.6) * (1 - 1e-12)
    assert param_value(set_param(tsmc_law, "LIM_AIL_DEG", deg), param_index("LIM_AIL_DEG")) == (
        pytest.approx(deg, rel=1e-15)
    )
    with pytest.raises(ParamError, match=r"LIM_AIL_DEG = 34.4 refused: in \(0, 34.37\] deg"):
        set_param(tsmc_law, "LIM_AIL_DEG", 34.4)


#: Per parameter: (a value just outside the config's range, what the config file holds
#: there), in exchanged units. The values come from the documented ranges of
#: configs/autopilot.toml, not from the code: k1 > 1, k2 > 0, k3 > 0, a > 0,
#: NTD gamma (0, 1e4], delta (0, 1], L1 > 0.25, L2 > 0, wn (0, 50], zeta (0, 1),
#: limits (0, 0.6 rad] (34.377 deg).
JUST_OUTSIDE = {
    "CTL_K1": (1.0,),
    "CTL_K2": (0.0,),
    "TSMC_K3": (0.0,),
    "TSMC_A": (0.0,),
    "NTD_GAMMA": (0.0, 1e4 * (1 + 1e-9)),
    "NTD_DELTA": (0.0, 1.0 + 1e-9),
    "NDO_L1": (0.25,),
    "NDO_L2": (0.0,),
    "CF_WN": (0.0, 50.0 * (1 + 1e-9)),
    "CF_ZETA": (0.0, 1.0),
    "LIM": (0.0, math.degrees(0.6) * (1 + 1e-9)),
}


def _config_with(key: str, value: float):
    """Load the shipped config with one key (``name[i]``: one vector element) replaced."""
    if key.endswith("]"):
        key, element = key[:-1].split("[")
        base = load_autopilot_config()
        section, name = key.rsplit(".", 1)
        vector = list(getattr(getattr(base, section.split(".")[1]), name))
        vector[int(element)] = value
        return load_autopilot_config(overrides={key: vector})
    return load_autopilot_config(overrides={key: value})


@pytest.mark.parametrize("param", PARAMS, ids=lambda p: p.name)
def test_every_parameter_refuses_what_the_config_refuses(tsmc_law, param):
    """GIVEN a parameter of the table and its config key WHEN a value just outside the
    config's documented range is set by PARAM_SET and written into the config THEN both
    refuse it, and the shipped value (inside) is what the parameter reads at start."""
    group = next(k for k in JUST_OUTSIDE if param.name == k or param.name.startswith(k + "_"))
    key = param.key.format(law="tsmc")
    for value in JUST_OUTSIDE[group]:
        with pytest.raises(ParamError, match="refused"):
            set_param(tsmc_law, param.name, value)
        with pytest.raises(ConfigError, match=key.split("[")[0].rsplit(".", 1)[1]):
            _config_with(key, value)
    assert param.in_range(param_value(tsmc_law, param_index(param.name)))


def test_retune_is_compiled_once_and_called_with_its_types(turn):
    """GIVEN the observer retune kernel, compiled eagerly for one signature at import
    WHEN a gain set in flight retunes the engaged controller THEN no new signature was
    compiled (the loop never stalls on a compilation), and the kernel refuses to compile
    for other argument types instead of compiling silently."""
    assert len(retune_observers.signatures) == 1
    law = set_param(turn.law, "NDO_L1", 3.0)
    retune_state(turn.state, law)
    assert len(retune_observers.signatures) == 1
    with pytest.raises(TypeError):
        retune_observers(np.zeros(27, dtype=np.float32), np.zeros(3), np.zeros(3), 1, 2, 3, 4)


@pytest.mark.parametrize("name", ["TSMC_K3_P", "TSMC_K3_R", "TSMC_A_Q"])
def test_tsmc_only_gains_are_refused_while_the_baseline_flies(baseline_law, tsmc_law, name):
    """GIVEN the baseline flying (it has no k3 and no sliding surface)
    WHEN a TSMC-only gain is set to a value in its range
    THEN the set is refused saying why (in a STATUSTEXT's 50 characters), the table still
    lists the gain (same count for either controller); the TSMC accepts the same set."""
    with pytest.raises(ParamError) as err:
        set_param(baseline_law, name, 0.5)
    assert "TSMC only" in str(err.value) and len(str(err.value)) <= 50
    assert name in [p.name for p in PARAMS] and len(PARAMS) == 21
    assert param_value(set_param(tsmc_law, name, 0.5), param_index(name)) == 0.5
