"""The flight computer's ground-station protocol, served by the real process in lockstep.

One pair for the module (no --wait-arm, an hour of simulated time): the flight computer
flies from the first frame, holding its engagement alpha wings level until a target comes.
The ground-station failsafe is pushed out of the way (the tests here do not keep talking
between each other); tests/integration/test_failsafes.py exercises it.
"""

from __future__ import annotations

import math

import pytest
from sitl_helpers import (
    LINK_TIMEOUT_S,
    SitlPair,
    TelemetryWatch,
    is_type,
    launch_pair,
    wait_sim_time,
    watch,
)

from autopilot.flight.parameters import PARAMS
from gcs_tools import commands
from gcs_tools.link import decode_ack, decode_statustext, float32

pytestmark = pytest.mark.integration

ENVELOPE_DEG = {"alpha": 25.0, "beta": 10.0, "phi": 80.0}  # configs/autopilot.toml [envelope]
SETTLE_SIM_S = 5.0  # simulated seconds an accepted alpha step may take to arrive
ALPHA_TOLERANCE_DEG = 0.5  # "arrived": |alpha - target| below this (vane estimate)


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory):
    p = launch_pair(
        tmp_path_factory.mktemp("gcs-protocol"),
        duration_s=3600.0,
        autopilot_sets=("failsafe.gcs_hold_s=300", "failsafe.gcs_wings_level_s=600"),
    )
    try:
        yield p
    finally:
        p.stop()


@pytest.fixture
def link(pair: SitlPair):
    assert pair.link is not None
    assert pair.plant.alive() and pair.autopilot.alive(), "a child died between tests"
    return pair.link


def _flying(link, tele: TelemetryWatch, after_s: float = 0.5) -> None:
    """Wait until the controller reports simulated time past ``after_s`` (it is flying)."""
    wait_sim_time(link, tele, after_s)


@pytest.mark.parametrize(
    ("target_deg", "axis", "user_1"),
    [
        ((40.0, 0.0, 0.0), "alpha", False),
        ((5.0, 15.0, 0.0), "beta", False),
        ((5.0, 0.0, 90.0), "phi", True),
        ((math.nan, 0.0, 0.0), "alpha", True),
        ((5.0, math.nan, 0.0), "beta", False),
    ],
    ids=["alpha-40", "beta-15", "phi-90-user1", "alpha-nan-user1", "beta-nan"],
)
def test_target_outside_the_envelope_is_denied_with_the_axis_named(link, target_deg, axis, user_1):
    # GIVEN a flying flight computer
    tele = TelemetryWatch()
    _flying(link, tele)
    link.take("STATUSTEXT")
    # WHEN the ground station asks for a target outside the envelope (or not a number)
    ack = commands.send_target(link, *target_deg, use_user_1=user_1)
    # THEN it is DENIED, a STATUSTEXT says which axis, and the target in force is unchanged
    assert ack.result_name == "DENIED", ack
    text = decode_statustext(
        link.wait_for(
            "STATUSTEXT", LINK_TIMEOUT_S, lambda m: "refused" in decode_statustext(m).text
        )
    )
    assert axis in text.text, text
    now = tele.sim_time_s()
    wait_sim_time(link, tele, now + 0.1)
    assert tele.now.target_deg is not None
    for value, limit in zip(tele.now.target_deg, ENVELOPE_DEG.values(), strict=True):
        assert math.isfinite(value) and abs(value) <= limit, tele.now.target_deg


def test_accepted_user_1_target_moves_the_aircraft(link):
    # GIVEN a flying flight computer holding its engagement alpha
    tele = TelemetryWatch()
    _flying(link, tele)
    watch(link, is_type("AOA_SSA"), on_message=tele)
    start_alpha = tele.now.alpha_deg
    assert start_alpha is not None and abs(start_alpha - 8.0) > 3.0, start_alpha
    # WHEN the stock MAV_CMD_USER_1 asks for alpha 8 deg, wings level
    ack = commands.send_target(link, 8.0, 0.0, 0.0, use_user_1=True)
    assert ack.accepted, ack

    # THEN the controller status reports it in force (the status follows the vane alpha in
    # each telemetry burst, and a fast lockstep pair flies most of a second of simulated
    # time between two bursts, so the target is waited for before the alpha)
    def in_force(msg) -> bool:
        target = tele.now.target_deg
        return (
            msg.get_type() == "F16_CONTROLLER_STATUS"
            and target is not None
            and (target[0] == pytest.approx(8.0))
        )

    watch(link, in_force, on_message=tele)
    t_force = tele.sim_time_s()

    # AND the vane alpha the flight computer reports arrives within a few simulated seconds
    def arrived(msg) -> bool:
        a = tele.now.alpha_deg
        return msg.get_type() == "AOA_SSA" and a is not None and abs(a - 8.0) < ALPHA_TOLERANCE_DEG

    watch(link, arrived, on_message=tele)
    assert tele.now.target_deg is not None and tele.now.target_deg[0] == pytest.approx(8.0)
    took = tele.sim_time_s() - t_force
    assert took < SETTLE_SIM_S, f"alpha took {took:.2f} simulated s to reach 8 deg"


def test_unknown_command_is_unsupported(link):
    # GIVEN the link
    d = link.dialect
    link.take("COMMAND_ACK")
    # WHEN a command the flight computer does not implement is sent (NAV_TAKEOFF)
    link.send(d.MAVLink_command_long_message(1, 1, d.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 100))
    # THEN it is acknowledged UNSUPPORTED
    ack = decode_ack(
        link.wait_for("COMMAND_ACK", LINK_TIMEOUT_S, lambda m: m.command == d.MAV_CMD_NAV_TAKEOFF)
    )
    assert ack.result_name == "UNSUPPORTED", ack


def test_parameter_list_has_a_fixed_count_that_a_set_does_not_change(link):
    # GIVEN the whole parameter table
    before = commands.fetch_params(link, timeout_s=LINK_TIMEOUT_S)
    # THEN every entry carries the same count, the indexes are 0..count-1, names unique
    counts = {p.count for p in before.values()}
    assert counts == {len(PARAMS)}, counts
    assert sorted(p.index for p in before.values()) == list(range(len(PARAMS)))
    # WHEN a parameter is set and the table read again
    old = before["CTL_K1_AOA"].value
    try:
        assert commands.set_param(link, "CTL_K1_AOA", 12.0).value == 12.0
        after = commands.fetch_params(link, timeout_s=LINK_TIMEOUT_S)
    finally:
        commands.set_param(link, "CTL_K1_AOA", old)
    # THEN the table has the same names in the same order, only the value changed
    assert list(after) == list(before)
    assert {p.count for p in after.values()} == {len(PARAMS)}
    assert after["CTL_K1_AOA"].value == 12.0
    changed = [n for n in before if before[n].value != after[n].value]
    assert changed == ["CTL_K1_AOA"]


def test_param_set_of_a_gain_reads_back_and_an_out_of_range_value_is_refused(link):
    # GIVEN the current pitch-rate gain k2_q
    old = commands.get_param(link, "CTL_K2_Q").value
    try:
        # WHEN it is set to 6
        echo = commands.set_param(link, "CTL_K2_Q", 6.0)
        # THEN the echo and a fresh read both say 6
        assert echo.value == float32(6.0)
        assert commands.get_param(link, "CTL_K2_Q").value == float32(6.0)
        # WHEN an out-of-range value is asked for
        link.take("STATUSTEXT")
        refused = commands.set_param(link, "CTL_K2_Q", -1.0)  # k2 > 0
        # THEN the value is unchanged and a STATUSTEXT says why
        assert refused.value == float32(6.0)
        assert commands.get_param(link, "CTL_K2_Q").value == float32(6.0)
        text = decode_statustext(
            link.wait_for(
                "STATUSTEXT", LINK_TIMEOUT_S, lambda m: "CTL_K2_Q" in decode_statustext(m).text
            )
        )
        assert "refused" in text.text, text
    finally:
        commands.set_param(link, "CTL_K2_Q", old)


def test_an_unknown_parameter_is_refused_by_name_not_timed_out(link):
    """GIVEN a name the vehicle does not have WHEN read or set THEN the vehicle's STATUSTEXT
    answer ends the exchange as a refusal naming it (not a timeout after four resends)."""
    with pytest.raises(commands.UnknownParameterError, match="NOPE_X"):
        commands.get_param(link, "NOPE_X")
    with pytest.raises(commands.UnknownParameterError, match="NOPE_Y"):
        commands.set_param(link, "NOPE_Y", 1.0)
