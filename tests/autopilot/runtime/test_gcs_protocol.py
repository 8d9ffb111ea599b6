"""The flight computer's status records pack whatever the step produced: no value crashes it.

A HIL_SENSOR with a gyro of 1e20 rad/s once drove the controller's signals beyond float32
and the controller-status record raised OverflowError in the log writer. The onboard
record is packed in compiled code (``frame_messages.pack_flight_record``), the telemetry
to the ground station in Python (``gcs_protocol.telemetry_messages``); both are checked.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import layout as ct
from autopilot.flight import frame_step
from autopilot.flight.failsafe import FlightMode
from autopilot.flight.step import FlightOutput
from autopilot.mavlink import codec
from autopilot.mavlink.codec import frame_messages as fm
from autopilot.messages import AttitudeTarget, StateEstimate, SurfaceCommand
from autopilot.runtime import gcs_protocol

FLOAT32_MAX = float(np.finfo(np.float32).max)


def _runaway_step(value: float) -> FlightOutput:
    estimate = StateEstimate(
        time_us=4_000_000,
        alpha_rad=value,
        beta_rad=value,
        phi_rad=value,
        theta_rad=value,
        psi_rad=value,
        omega_b_rad_s=np.full(3, value),
        airspeed_m_s=value,
        altitude_m=value,
        qbar_pa=value,
        variance=np.full(11, value),
    )
    return FlightOutput(
        command=SurfaceCommand(4_000_000, 0.1, 0.0, 0.0, 0.6),
        target=AttitudeTarget(value, value, value),
        estimate=estimate,
        diagnostics=np.full(ct.N_OUTPUT, value),
        estimator=None,
    )


def _onboard_record(value: float) -> list:
    """The compiled onboard record of a step with every estimate and signal at ``value``."""
    dialect = codec.load_dialect()
    link = fm.new_link(dialect, np.radians([25.0, 21.5, 30.0]), (1, 1, 1, 1))
    link[0].stepped_us = 4_000_000
    step = frame_step.new_record(frame_step.STEP)
    step[0].estimate[:] = value
    step[0].target_rad[:] = value
    step[0].diagnostics[:] = value
    out = np.zeros(1024, dtype=np.uint8)
    n = fm.pack_flight_record(link, fm.table(dialect), step, 70_000, out)
    assert n > 0
    mav, pos, messages = dialect.MAVLink(None), 0, []
    while pos < n:  # tlog records: an 8-byte time stamp, then one MAVLink 2 frame
        frame_len = 10 + int(out[pos + 9]) + 2
        messages += mav.parse_buffer(bytes(out[pos + 8 : pos + 8 + frame_len])) or []
        pos += 8 + frame_len
    return messages


@pytest.mark.parametrize("value", [1e20, -1e20, 1e300, -1e300, math.inf, -math.inf, math.nan])
def test_the_onboard_record_and_telemetry_of_a_runaway_step_pack(value):
    # GIVEN a step whose estimate and controller signals are all at an extreme value
    out = _runaway_step(value)
    # WHEN its onboard record and its telemetry are made (the log writer packs them)
    frames = _onboard_record(value)
    messages = gcs_protocol.telemetry_messages(out, "tsmc", FlightMode.NORMAL, 70_000)
    # THEN nothing raises, and the status reads back saturated to float32's range
    assert [m.get_type() for m in frames] == ["ATTITUDE", "AOA_SSA", "F16_CONTROLLER_STATUS"]
    assert len(messages) == 4
    s = codec.decode_controller_status(frames[2])
    expected = (
        math.copysign(FLOAT32_MAX, value) if math.isfinite(value) and abs(value) > 1e39 else value
    )
    got = float(s.m2_hat[0])
    assert got == pytest.approx(expected, rel=1e-7) or (math.isnan(got) and math.isnan(value))
    assert s.rejected_samples == 65535
