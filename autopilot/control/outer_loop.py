"""Outer (attitude) loop shared by the TSMC and the baseline.

Command filter, outer NDO, virtual control eq. (8) and the NTD on it.

Per step: the command filter turns the target y_d into y_c, y_c'; the outer observer
estimates M1; the virtual control

    x2c_bar = -g1^-1 (k1 e1 + f1 + M1_hat - y_c'),   e1 = x1 - y_c        (8)

is passed through the tracking differentiator, whose outputs are the rate command x2c
and its derivative x2c' (no analytic differentiation anywhere).
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.control.command_filter import command_filter_kernel
from autopilot.control.disturbance_observer import ndo_kernel, observer_shape
from autopilot.control.linalg3 import invert3, matvec3
from autopilot.control.tracking_differentiator import ntd_kernel
from autopilot.control.types import (
    GN_CF_WN,
    GN_CF_ZETA,
    GN_K1,
    GN_L1,
    GN_L2,
    GN_NTD_DAMPING,
    GN_NTD_DELTA,
    GN_NTD_GAMMA,
    GN_NTD_SUBSTEPS,
    IN_P,
    IN_R,
    IN_SURFACE,
    IN_TARGET,
    OUT_E1,
    OUT_M1,
    OUT_X2C,
    OUT_X2C_BAR,
    OUT_X2C_DOT,
    OUT_YC,
    OUT_YC_DOT,
    ST_NTD_Y1,
    ST_NTD_Y2,
    ST_YC,
    ST_YC_DOT,
    ST_Z1,
    ST_Z2,
    FloatArray,
)


@numba.njit(cache=True)
def outer_loop_kernel(
    state: FloatArray,
    inp: FloatArray,
    dt_s: float,
    gains: FloatArray,
    f1: FloatArray,
    g1: FloatArray,
    new_state: FloatArray,
    out: FloatArray,
) -> None:
    """Run the outer loop; write its state into ``new_state`` and signals into ``out``.

    Parameters
    ----------
    state : numpy.ndarray
        Controller state vector (layout ``ST_*``), read only.
    inp : numpy.ndarray
        (N_INPUT,) input vector (layout ``IN_*``).
    dt_s : float
        Control step, s.
    gains : numpy.ndarray
        (N_GAINS,) packed gains (layout ``GN_*``).
    f1, g1 : numpy.ndarray
        (3,) rad/s and (3, 3): onboard-model terms at this step.
    new_state, out : numpy.ndarray
        Written: ``ST_YC .. ST_Z1`` of the new state and ``OUT_YC .. OUT_X2C_DOT``.
    """
    x1 = inp[0:3]
    x2 = inp[IN_P : IN_R + 1]
    y_c, yc_dot, _ = command_filter_kernel(
        state[ST_YC], state[ST_YC_DOT], inp[IN_TARGET], dt_s, gains[GN_CF_WN], gains[GN_CF_ZETA]
    )
    e1 = x1 - y_c
    z1_new, m1_hat, _ = ndo_kernel(state[ST_Z1], x1, f1 + matvec3(g1, x2), dt_s, gains[GN_L1])
    x2c_bar = -matvec3(invert3(g1), gains[GN_K1] * e1 + f1 + m1_hat - yc_dot)
    y1, y2 = ntd_kernel(
        state[ST_NTD_Y1],
        state[ST_NTD_Y2],
        x2c_bar,
        dt_s,
        gains[GN_NTD_GAMMA],
        gains[GN_NTD_DELTA],
        int(gains[GN_NTD_SUBSTEPS]),
        gains[GN_NTD_DAMPING],
    )
    new_state[ST_YC], new_state[ST_YC_DOT] = y_c, yc_dot
    new_state[ST_NTD_Y1], new_state[ST_NTD_Y2] = y1, y2
    new_state[ST_Z1] = z1_new
    out[OUT_YC], out[OUT_YC_DOT], out[OUT_E1] = y_c, yc_dot, e1
    out[OUT_M1], out[OUT_X2C_BAR] = m1_hat, x2c_bar
    out[OUT_X2C], out[OUT_X2C_DOT] = y1, y2


@numba.njit(cache=True)
def initial_common_state(
    inp: FloatArray,
    gains: FloatArray,
    f1: FloatArray,
    g1: FloatArray,
    f2: FloatArray,
    g2: FloatArray,
    n_state: int,
) -> FloatArray:
    """Return a state for engaging the controller in steady flight (bumpless).

    The command filter starts at the current x1 at rest, the NTD at the current rates at
    rest, and the observers at the estimates a steady condition implies
    (``x1' = 0``, ``x2' = 0``): ``M1_hat = -(f1 + g1 x2)``, ``M2_hat = -(f2 + g2 u)``
    with the ACTUAL deflections ``u``. Then u1 equals the current deflection and the
    first command does not jump. Every other entry is zero.

    Parameters
    ----------
    inp : numpy.ndarray
        (N_INPUT,) input vector at engagement.
    gains : numpy.ndarray
        (N_GAINS,) packed gains.
    f1, g1, f2, g2 : numpy.ndarray
        Onboard-model terms at ``inp``.
    n_state : int
        Length of the state vector (N_STATE_TSMC or N_STATE_BASELINE).

    Returns
    -------
    numpy.ndarray
        (n_state,) state vector, layout ``ST_*``.
    """
    state = np.zeros(n_state)
    x1 = inp[0:3].copy()
    x2 = inp[IN_P : IN_R + 1].copy()
    state[ST_YC] = x1
    state[ST_NTD_Y1] = x2
    p1, _ = observer_shape(x1, gains[GN_L1])
    p2, _ = observer_shape(x2, gains[GN_L2])
    state[ST_Z1] = -(f1 + matvec3(g1, x2)) - p1
    state[ST_Z2] = -(f2 + matvec3(g2, inp[IN_SURFACE].copy())) - p2
    return state
