"""NDO-based filtering backstepping baseline (the kind of the paper's ref. [18]).

Same outer loop (command filter, outer NDO, virtual control eq. (8), NTD), same inner
NDO and the same gains k1, k2, L1, L2 as the TSMC; the inner law is plain backstepping

    u = g2^-1 (x2c' - k2 e2 - f2 - M2_hat - g1^T e1)

where ``-g1^T e1`` cancels the cross term ``e1^T g1 e2`` of ``V = (|e1|^2 + |e2|^2)/2``.
The command is clipped at the surface limits (there is no integrator to wind up).
Diagnostics: ``u1`` is the whole unsaturated law, ``u2`` and ``S`` are zero, ``e2_dot`` is
the model prediction ``f2 + g2 u + M2_hat - x2c'``.

References
----------
Paper §4 and its ref. [18] (NDO backstepping flight control).
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.control.attitude_controller import finalize_step
from autopilot.control.disturbance_observer import ndo_kernel
from autopilot.control.linalg3 import invert3, matvec3
from autopilot.control.onboard_model import compute_model_terms
from autopilot.control.outer_loop import initial_common_state, outer_loop_kernel
from autopilot.control.reaching_law import saturate_command
from autopilot.control.types import (
    GN_K2,
    GN_L2,
    GN_LIMIT,
    IN_P,
    IN_R,
    IN_SURFACE,
    N_OUTPUT,
    N_STATE_BASELINE,
    OUT_CMD,
    OUT_E1,
    OUT_E2,
    OUT_E2DOT,
    OUT_M2,
    OUT_U1,
    OUT_X2C,
    OUT_X2C_DOT,
    ST_Z2,
    BaselineGains,
    BaselineState,
    ControllerInput,
    ControllerOutput,
    FloatArray,
    OnboardModelParams,
)


@numba.njit(cache=True)
def baseline_step_kernel(
    state: FloatArray,
    inp: FloatArray,
    dt_s: float,
    gains: FloatArray,
    model: FloatArray,
    coef: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Run one baseline step on flat vectors (the hot-loop entry point).

    Parameters
    ----------
    state : numpy.ndarray
        (N_STATE_BASELINE,) state, layout ``ST_YC .. ST_Z2`` (not modified).
    inp : numpy.ndarray
        (N_INPUT,) input, layout ``IN_*``.
    dt_s : float
        Control step, s.
    gains : numpy.ndarray
        (N_GAINS,) ``BaselineGains.packed``.
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : numpy.ndarray
        (19, 10) Morelli coefficient matrix.

    Returns
    -------
    new_state, out : numpy.ndarray
        (N_STATE_BASELINE,) next state and (N_OUTPUT,) output, layout ``OUT_*``.
    """
    f1, g1, f2, g2, _, _ = compute_model_terms(inp, model, coef)
    new_state = np.empty(N_STATE_BASELINE)
    out = np.zeros(N_OUTPUT)
    outer_loop_kernel(state, inp, dt_s, gains, f1, g1, new_state, out)
    x2 = inp[IN_P : IN_R + 1]
    known2 = f2 + matvec3(g2, inp[IN_SURFACE].copy())
    z2_new, m2_hat, _ = ndo_kernel(state[ST_Z2], x2, known2, dt_s, gains[GN_L2])
    e2 = x2 - out[OUT_X2C]
    g1t_e1 = matvec3(g1.T.copy(), out[OUT_E1].copy())
    u = matvec3(invert3(g2), out[OUT_X2C_DOT] - gains[GN_K2] * e2 - f2 - m2_hat - g1t_e1)
    new_state[ST_Z2] = z2_new
    out[OUT_CMD] = saturate_command(u, gains[GN_LIMIT])
    out[OUT_E2], out[OUT_E2DOT] = e2, known2 + m2_hat - out[OUT_X2C_DOT]
    out[OUT_M2], out[OUT_U1] = m2_hat, u
    return finalize_step(state, inp, new_state, out), out


@numba.njit(cache=True)
def initial_state_kernel(
    inp: FloatArray, gains: FloatArray, model: FloatArray, coef: FloatArray
) -> FloatArray:
    """Return the bumpless engagement state vector (N_STATE_BASELINE,)."""
    f1, g1, f2, g2, _, _ = compute_model_terms(inp, model, coef)
    return initial_common_state(inp, gains, f1, g1, f2, g2, N_STATE_BASELINE)


def initial_state(
    inp: ControllerInput, gains: BaselineGains, model: OnboardModelParams
) -> BaselineState:
    """Return the state for engaging the baseline in steady flight without a jump.

    Parameters
    ----------
    inp : ControllerInput
        Estimate and ACTUAL deflections at engagement.
    gains : BaselineGains
        Controller gains.
    model : OnboardModelParams
        Onboard model parameters.

    Returns
    -------
    BaselineState
        Same engagement rule as ``attitude_controller.initial_state``.
    """
    vec = initial_state_kernel(
        inp.to_array(), gains.packed, model.packed, model.morelli_coefficients
    )
    return BaselineState.from_array(vec)


def step(
    state: BaselineState,
    inp: ControllerInput,
    dt_s: float,
    gains: BaselineGains,
    model: OnboardModelParams,
) -> tuple[BaselineState, ControllerOutput]:
    """Run one baseline control step.

    Parameters
    ----------
    state : BaselineState
        Controller memory from the previous step.
    inp : ControllerInput
        Estimate, target y_d and ACTUAL surface deflections.
    dt_s : float
        Control step, s.
    gains : BaselineGains
        Controller gains.
    model : OnboardModelParams
        Onboard model parameters.

    Returns
    -------
    tuple
        New state and the saturated surface command with diagnostics.
    """
    new_vec, out = baseline_step_kernel(
        state.to_array(),
        inp.to_array(),
        dt_s,
        gains.packed,
        model.packed,
        model.morelli_coefficients,
    )
    return BaselineState.from_array(new_vec), ControllerOutput.from_array(out)
