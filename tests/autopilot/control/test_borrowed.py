"""Borrowed views (``simlink.borrowed``): the same memory, and nothing borrowed escapes.

A borrowed view carries no owner, so it is valid only while its owner lives. These tests
hold the two properties the compiled loops rely on: a borrowed view (and every view of it)
reads and writes its owner's memory, and the kernels that borrow their arguments return
arrays they own, which survive their inputs being overwritten and freed.
"""

from __future__ import annotations

import gc

import numba
import numpy as np
import pytest

from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control.layout import pack_input
from simlink.borrowed import borrowed

KERNELS = {
    "tsmc": (attitude_controller.tsmc_step_kernel, attitude_controller.initial_state_kernel),
    "baseline": (
        baseline_backstepping.baseline_step_kernel,
        baseline_backstepping.initial_state_kernel,
    ),
}


@numba.njit
def _write_through(a: np.ndarray, b: np.ndarray) -> float:
    """Write ``b`` into ``a`` through a borrowed view's row views; the sum read back."""
    v = borrowed(a)
    for i in range(v.shape[0]):
        row = v[i]
        row[:] = b[i]
    total = 0.0
    for i in range(v.shape[0]):
        for j in range(v.shape[1]):
            total += v[i, j]
    return total


def test_a_borrowed_view_reads_and_writes_its_owner():
    """GIVEN a (4, 3) array WHEN a compiled call writes its rows through a borrowed view
    THEN the owner holds the values written and the view read them back."""
    rng = np.random.default_rng(7)
    a, b = np.zeros((4, 3)), rng.normal(size=(4, 3))
    total = _write_through(a, b)
    np.testing.assert_array_equal(a, b)
    assert total == pytest.approx(float(b.sum()), rel=1e-15)


@pytest.mark.parametrize("ctrl", ["tsmc", "baseline"])
def test_controller_steps_return_arrays_they_own(ctrl, ap_config, cruise_input):
    """GIVEN a controller step, which reads its arguments through borrowed views
    WHEN its state and input are overwritten with NaN and freed after the call
    THEN the state and output it returned are unchanged, and they share memory with none
    of the arguments (the configuration's arrays are read-only, as the flight code
    passes them: copies would compile the step again for writeable arrays)."""
    step, init = KERNELS[ctrl]
    m = ap_config.onboard_model
    gains = (ap_config.tsmc if ctrl == "tsmc" else ap_config.baseline).packed
    model, coef = m.packed, m.morelli_coefficients
    inp = pack_input(*cruise_input)
    state = init(inp, gains, model, coef)
    new_state, out = step(state, inp, 0.004, gains, model, coef)
    expect_state, expect_out = new_state.copy(), out.copy()
    assert np.isfinite(expect_out).any()
    for a in (state, inp, gains, model, coef):
        assert not np.shares_memory(a, new_state) and not np.shares_memory(a, out)
    state[:], inp[:] = np.nan, np.nan
    del state, inp
    gc.collect()
    np.testing.assert_array_equal(new_state, expect_state)
    np.testing.assert_array_equal(out, expect_out)
