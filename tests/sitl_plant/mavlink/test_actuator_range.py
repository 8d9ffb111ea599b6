"""The plant clips nothing: a command with a control out of range is named, not flown.

The answers go through the plant's compiled answer path
(``codec.frame_messages.take_answer``, through :func:`tests.plant_frames.take`), packed
by pymavlink from the flight computer's identity.
"""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from sitl_plant.mavlink import codec
from sitl_plant.mavlink.codec import frame_messages as pm
from tests.plant_frames import take

FLOAT32_LOWEST = -3.4028234663852886e38  #: the most negative float32
LIMITS_RAD = np.radians([25.0, 21.5, 30.0])
T_US = 4000


def controls(values, time_us=T_US):
    """A HIL_ACTUATOR_CONTROLS answering the frame at ``time_us`` with ``values``."""
    values = list(values) + [0.0] * (16 - len(values))
    return stock.MAVLink_hil_actuator_controls_message(time_us, values, 0, 0)


@pytest.mark.parametrize(
    ("values", "named"),
    [
        ([1e30, 0.0, 0.0, 0.5], "elevator"),  # 1e30 rad: NaN state in one frame
        ([0.0, -1.0000001, 0.0, 0.5], "aileron"),  # just past the limit (float32 rounding)
        ([0.0, 0.0, math.inf, 0.5], "rudder"),
        ([0.0, 0.0, 0.0, FLOAT32_LOWEST], "throttle"),
        ([0.0, 0.0, 0.0, 1.0001], "throttle"),
        ([0.0, 0.0, 0.0, -0.0001], "throttle"),
        ([0.0, 0.0, 0.0, math.nan], "throttle"),
        ([math.nan, 2.0, 0.0, 0.5], "elevator"),  # the first out of range is named
    ],
)
def test_a_control_out_of_range_is_named_and_nothing_is_taken(values, named):
    """GIVEN a command with one control outside [-1, 1] (surfaces) or [0, 1] (throttle)
    WHEN the plant takes it THEN it is refused whole, by that control."""
    answer = take(controls(values), LIMITS_RAD)
    assert answer.frames == 1 and answer.command is None
    assert [codec.CONTROL_NAMES[i] for i in answer.refused] == [named]


@pytest.mark.parametrize(
    "values",
    [[-1.0, 1.0, -1.0, 0.0], [1.0, -1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.5], [-0.0, 0.0, 0.0, 0.0]],
)
def test_controls_on_their_limits_are_in_range(values):
    """GIVEN surfaces at their position limits (exactly +-1) and the throttle at 0 or 1
    WHEN taken THEN nothing is refused (the closed ranges): control x limit, the throttle."""
    answer = take(controls(values), LIMITS_RAD)
    assert answer.refused == ()
    expected = [*(np.array(values[:3]) * LIMITS_RAD), values[3]]
    np.testing.assert_allclose(answer.command, expected, rtol=1e-7)


def test_the_command_taken_is_each_control_times_its_limit():
    """GIVEN fractions of the limits on the wire (float32) WHEN taken THEN limit x fraction."""
    answer = take(controls([0.3, -0.75, 0.125, 0.62]), LIMITS_RAD)
    fractions = np.float32([0.3, -0.75, 0.125]).astype(float)
    np.testing.assert_array_equal(answer.command[:3], fractions * LIMITS_RAD)
    assert answer.command[3] == float(np.float32(0.62))


def test_in_lockstep_an_answer_to_another_frame_is_passed_over():
    """GIVEN an answer to the frame before the plant's WHEN taken in lockstep THEN neither
    taken nor refused; in real time it is taken."""
    stale = controls([0.5, 0.0, 0.0, 2.0], time_us=T_US - 4000)  # even out of range
    assert take(stale, LIMITS_RAD, T_US) == (1, None, ())
    assert take(stale, LIMITS_RAD, T_US, any_time=True).refused == (3,)
    answer = take(controls([0.5, 0.0, 0.0, 0.5], T_US - 4000), LIMITS_RAD, T_US, any_time=True)
    assert answer.command[0] == pytest.approx(0.5 * LIMITS_RAD[0], rel=1e-7)


def test_only_hil_actuator_controls_from_the_flight_computer_are_taken():
    """GIVEN another message, or controls from another component WHEN handed to the plant's
    answer path THEN it declines them (the link's parser takes them), nothing taken."""
    other = stock.MAVLink_aoa_ssa_message(T_US, 1.0, 2.0)
    assert take(other, LIMITS_RAD, T_US) == (pm.DECLINED, None, ())
    stranger = take(controls([0.0, 0.0, 0.0, 0.5]), LIMITS_RAD, sender=(1, 2))
    assert stranger == (pm.DECLINED, None, ())
