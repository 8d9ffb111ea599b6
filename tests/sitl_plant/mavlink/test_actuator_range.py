"""The plant clips nothing: a command with a control out of range is named, not flown."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as stock

from sitl_plant.mavlink import codec

FLOAT32_LOWEST = -3.4028234663852886e38  #: the most negative float32


def _wire(controls):
    """A HIL_ACTUATOR_CONTROLS with ``controls`` as it arrives (packed and parsed)."""
    values = list(controls) + [0.0] * (16 - len(controls))
    msg = stock.MAVLink_hil_actuator_controls_message(4000, values, 0, 0)
    frame = msg.pack(stock.MAVLink(None, 1, 1))
    (parsed,) = stock.MAVLink(None, 1, 51).parse_buffer(frame)
    return parsed


@pytest.mark.parametrize(
    ("controls", "named"),
    [
        ([1e30, 0.0, 0.0, 0.5], "elevator"),  # 1e30 rad: NaN state in one frame
        ([0.0, -1.0000001, 0.0, 0.5], "aileron"),  # just past the limit (float32 rounding)
        ([0.0, 0.0, math.inf, 0.5], "rudder"),
        ([0.0, 0.0, 0.0, FLOAT32_LOWEST], "throttle"),
        ([0.0, 0.0, 0.0, 1.0001], "throttle"),
        ([0.0, 0.0, 0.0, -0.0001], "throttle"),
        ([math.nan, 2.0, 0.0, 0.5], "elevator"),  # the first out of range is named
    ],
)
def test_a_control_out_of_range_is_named(controls, named):
    # GIVEN a command with one control outside [-1, 1] (surfaces) or [0, 1] (throttle)
    # WHEN it is checked THEN that control is named
    assert codec.refused_control(_wire(controls)) == named


@pytest.mark.parametrize(
    "controls",
    [[-1.0, 1.0, -1.0, 0.0], [1.0, -1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.5], [-0.0, 0.0, 0.0, 0.0]],
)
def test_controls_on_their_limits_are_in_range(controls):
    # GIVEN surfaces at their position limits (exactly +-1) and the throttle at 0 or 1
    # WHEN checked THEN nothing is refused (the closed range), and it decodes to the limits
    msg = _wire(controls)
    assert codec.refused_control(msg) is None
    limits = np.radians([25.0, 21.5, 30.0])
    _, cmd = codec.decode_actuator_controls(msg, limits)
    assert cmd.elevator_rad == pytest.approx(controls[0] * limits[0], rel=1e-7)


def test_only_hil_actuator_controls_are_checked():
    with pytest.raises(TypeError):
        codec.refused_control(stock.MAVLink_aoa_ssa_message(0, 1.0, 2.0))
