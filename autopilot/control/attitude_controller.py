"""Filtering-backstepping terminal sliding mode attitude controller (the paper's TSMC).

One step, in order (every piece is its own module):

1. onboard model at the estimate and the ACTUAL deflections: f1, g1, f2, g2 (eq. (1));
2. outer loop (``outer_loop.py``): command filter -> y_c, y_c'; outer NDO -> M1_hat;
   virtual control eq. (8); NTD -> x2c, x2c';
3. inner NDO eq. (10) fed ``f2 + g2 u_actual`` -> M2_hat; ``e2 = x2 - x2c``;
4. e2' from the model prediction ``f2 + g2 u + M2_hat - x2c'`` (``model``) or from the
   low-passed difference of e2 (``measured``);
5. sliding surface eq. (11); reaching law eq. (14) ``u = u1 + u2``, saturated at the
   surface limits with conditional-integration anti-windup (``reaching_law.py``).

If any computed value is not finite the command holds the ACTUAL deflections, the state
is not advanced and ``diagnostics.valid`` is False: a NaN never reaches a surface.

The arithmetic is one numba kernel (``tsmc_step_kernel``) on flat float64 vectors whose
layouts are defined in ``types.py``; ``step`` is the typed wrapper.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.control.disturbance_observer import ndo_kernel
from autopilot.control.linalg3 import invert3, matvec3
from autopilot.control.onboard_model import compute_model_terms
from autopilot.control.outer_loop import initial_common_state, outer_loop_kernel
from autopilot.control.reaching_law import (
    equivalent_control,
    integrate_with_anti_windup,
    reaching_integrand,
    saturate_command,
)
from autopilot.control.terminal_sliding_surface import sliding_surface
from autopilot.control.types import (
    E2DOT_MEASURED,
    GN_A,
    GN_E2DOT_SOURCE,
    GN_E2DOT_TAU,
    GN_K2,
    GN_K3,
    GN_L2,
    GN_LIMIT,
    GN_RATE_GAP,
    GN_RHO1,
    GN_RHO2,
    IN_P,
    IN_R,
    IN_SURFACE,
    N_OUTPUT,
    N_STATE_TSMC,
    OUT_CMD,
    OUT_E2,
    OUT_E2DOT,
    OUT_M2,
    OUT_S,
    OUT_U1,
    OUT_U2,
    OUT_VALID,
    OUT_X2C,
    OUT_X2C_DOT,
    ST_E2_PREV,
    ST_E2DOT_FILT,
    ST_NU,
    ST_Z2,
    ControllerInput,
    ControllerOutput,
    FloatArray,
    OnboardModelParams,
    TsmcGains,
    TsmcState,
)


@numba.njit(cache=True)
def _e2_dot(
    state: FloatArray,
    gains: FloatArray,
    e2: FloatArray,
    predicted: FloatArray,
    dt_s: float,
    new_state: FloatArray,
) -> FloatArray:
    """Select e2' (rad/s^2); always advance the measured-derivative filter."""
    raw = (e2 - state[ST_E2_PREV]) / dt_s
    k = 1.0 - math.exp(-dt_s / gains[GN_E2DOT_TAU])
    filt = state[ST_E2DOT_FILT] + k * (raw - state[ST_E2DOT_FILT])
    new_state[ST_E2_PREV], new_state[ST_E2DOT_FILT] = e2, filt
    if int(gains[GN_E2DOT_SOURCE]) == E2DOT_MEASURED:
        return filt
    return predicted


@numba.njit(cache=True)
def finalize_step(
    state: FloatArray, inp: FloatArray, new_state: FloatArray, out: FloatArray
) -> FloatArray:
    """Hold the actual deflections and the old state if anything is not finite."""
    ok = np.all(np.isfinite(new_state)) and np.all(np.isfinite(out))
    out[OUT_VALID] = 1.0 if ok else 0.0
    if ok:
        return new_state
    out[OUT_CMD] = inp[IN_SURFACE]
    return state.copy()


@numba.njit(cache=True)
def tsmc_step_kernel(
    state: FloatArray,
    inp: FloatArray,
    dt_s: float,
    gains: FloatArray,
    model: FloatArray,
    coef: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Run one TSMC step on flat vectors (the hot-loop entry point).

    Parameters
    ----------
    state : numpy.ndarray
        (N_STATE_TSMC,) state, layout ``ST_*`` (not modified).
    inp : numpy.ndarray
        (N_INPUT,) input, layout ``IN_*``.
    dt_s : float
        Control step, s (> 0).
    gains : numpy.ndarray
        (N_GAINS,) ``TsmcGains.packed``.
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : numpy.ndarray
        (19, 10) ``OnboardModelParams.morelli_coefficients``.

    Returns
    -------
    new_state, out : numpy.ndarray
        (N_STATE_TSMC,) next state and (N_OUTPUT,) output, layout ``OUT_*``.

    References
    ----------
    Paper eq. (5)-(14).
    """
    f1, g1, f2, g2, _, _ = compute_model_terms(inp, model, coef)
    new_state = np.empty(N_STATE_TSMC)
    out = np.zeros(N_OUTPUT)
    outer_loop_kernel(state, inp, dt_s, gains, f1, g1, new_state, out)
    x2c, x2c_dot = out[OUT_X2C], out[OUT_X2C_DOT]
    u_act = inp[IN_SURFACE].copy()
    known2 = f2 + matvec3(g2, u_act)
    z2_new, m2_hat, _ = ndo_kernel(state[ST_Z2], inp[IN_P : IN_R + 1], known2, dt_s, gains[GN_L2])
    e2 = inp[IN_P : IN_R + 1] - x2c
    e2_dot = _e2_dot(state, gains, e2, known2 + m2_hat - x2c_dot, dt_s, new_state)
    a, rho1, rho2 = gains[GN_A], gains[GN_RHO1], gains[GN_RHO2]
    s = sliding_surface(e2, e2_dot, a, rho1, rho2)
    g2_inv = invert3(g2)
    u1 = equivalent_control(g2_inv, f2, m2_hat, x2c_dot)
    u2 = -matvec3(g2_inv, state[ST_NU])
    u_unsat = u1 + u2
    limits = gains[GN_LIMIT]
    w = reaching_integrand(e2_dot, s, a, rho1, rho2, gains[GN_K2], gains[GN_K3])
    new_state[ST_NU] = integrate_with_anti_windup(
        state[ST_NU], w, dt_s, g2, g2_inv, u_unsat, limits, u_act, gains[GN_RATE_GAP]
    )
    new_state[ST_Z2] = z2_new
    out[OUT_CMD] = saturate_command(u_unsat, limits)
    out[OUT_E2], out[OUT_E2DOT], out[OUT_S] = e2, e2_dot, s
    out[OUT_M2], out[OUT_U1], out[OUT_U2] = m2_hat, u1, u2
    return finalize_step(state, inp, new_state, out), out


@numba.njit(cache=True)
def initial_state_kernel(
    inp: FloatArray, gains: FloatArray, model: FloatArray, coef: FloatArray
) -> FloatArray:
    """Return the bumpless engagement state vector (N_STATE_TSMC,); see ``initial_state``."""
    f1, g1, f2, g2, _, _ = compute_model_terms(inp, model, coef)
    return initial_common_state(inp, gains, f1, g1, f2, g2, N_STATE_TSMC)


def initial_state(inp: ControllerInput, gains: TsmcGains, model: OnboardModelParams) -> TsmcState:
    """Return the state for engaging the TSMC in steady flight without a command jump.

    Parameters
    ----------
    inp : ControllerInput
        Estimate and ACTUAL deflections at engagement (the targets are not used).
    gains : TsmcGains
        Controller gains.
    model : OnboardModelParams
        Onboard model parameters.

    Returns
    -------
    TsmcState
        Command filter and NTD at the current state at rest, observers at the
        steady-flight estimates ``M1_hat = -(f1 + g1 x2)`` and ``M2_hat = -(f2 + g2 u)``,
        reaching-law integral zero; the first command then equals ``u``.
    """
    vec = initial_state_kernel(
        inp.to_array(), gains.packed, model.packed, model.morelli_coefficients
    )
    return TsmcState.from_array(vec)


def step(
    state: TsmcState, inp: ControllerInput, dt_s: float, gains: TsmcGains, model: OnboardModelParams
) -> tuple[TsmcState, ControllerOutput]:
    """Run one TSMC control step.

    Parameters
    ----------
    state : TsmcState
        Controller memory from the previous step (or ``initial_state``).
    inp : ControllerInput
        Estimate, target y_d and ACTUAL surface deflections.
    dt_s : float
        Control step, s (default rate 250 Hz: 0.004 s).
    gains : TsmcGains
        Controller gains.
    model : OnboardModelParams
        Onboard model parameters.

    Returns
    -------
    tuple
        New state and the saturated surface command with diagnostics.
    """
    new_vec, out = tsmc_step_kernel(
        state.to_array(),
        inp.to_array(),
        dt_s,
        gains.packed,
        model.packed,
        model.morelli_coefficients,
    )
    return TsmcState.from_array(new_vec), ControllerOutput.from_array(out)
