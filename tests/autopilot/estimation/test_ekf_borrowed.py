"""The filter's frame reads its sensor vector and parameters through borrowed views.

``fuse_frame`` borrows both (``simlink.borrowed``); a borrowed view is valid only while
its owner lives, so nothing the frame returns may be a view of either. This flies frames
with a GPS fix and air data in them, then overwrites and frees each sensor vector and
checks that what the frames returned is unchanged.
"""

from __future__ import annotations

import gc

import numpy as np
from ekf_truth import SensorNoise, flight, known_start, make_frames

from autopilot.estimation.ekf import filter_state, frame_kernel
from autopilot.estimation.initialisation import state_from_known
from autopilot.estimation.packing import pack_frame


def test_frame_returns_arrays_aliasing_none_of_its_borrowed_inputs(ekf_params):
    """GIVEN 30 frames of a manoeuvre (air data at 50 Hz, GPS at 10 Hz) through the frame
    kernel WHEN each frame's sensor vector is overwritten with NaN and freed THEN every
    array the frames returned keeps its value and shares no memory with the sensor
    vector or the (read-only, as the flight code passes them) parameters."""
    truth = flight(0.2)
    frames = make_frames(truth, SensorNoise(), seed=3)
    state = state_from_known(known_start(truth), ekf_params, frames[0].imu)
    carried, t_prev, kept = filter_state(state), state.time_us, []
    for frame in frames[1:31]:
        meas, present = pack_frame(frame)
        t = frame.imu.time_us
        res = frame_kernel(
            carried, meas, present, float(t), (t - t_prev) * 1e-6, ekf_params.packed, 1e-6
        )
        carried, t_prev = res.fused.state, t
        arrays = [
            a
            for a in (*carried, *res.fused[1:], res.estimate, res.variance)
            if isinstance(a, np.ndarray)
        ]
        for a in arrays:
            assert not np.shares_memory(a, meas) and not np.shares_memory(a, ekf_params.packed)
        kept.append((arrays, [a.copy() for a in arrays]))
        meas[:] = np.nan
        del meas
    gc.collect()
    assert any(np.isfinite(arrays[0]).all() for arrays, _ in kept)
    for arrays, copies in kept:
        for a, c in zip(arrays, copies, strict=True):
            np.testing.assert_array_equal(a, c)
