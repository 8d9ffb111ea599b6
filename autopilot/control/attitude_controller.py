"""Filtering-backstepping terminal sliding mode attitude controller (the paper's TSMC).

One step, in order (every piece is its own module):

1. onboard model at the estimate and the ACTUAL deflections: f1, g1, f2, g2 (eq. (1));
2. outer loop (``outer_loop.py``): command filter -> y_c, y_c'; outer NDO -> M1_hat;
   virtual control eq. (8); NTD -> x2c, x2c';
3. inner NDO eq. (10) fed ``f2 + g2 u_actual`` -> M2_hat; ``e2 = x2 - x2c``;
   (optional, not in the paper: the rates entering e2, the observer and f2/g2, and the
   angles entering f2/g2, low-passed, and M2_hat low-passed; ``inner_feedback.py``);
4. e2' from the model prediction ``f2 + g2 u + M2_hat - x2c'`` (``model``) or from the
   low-passed difference of e2 (``measured``);
5. sliding surface eq. (11); reaching law eq. (14) ``u = u1 + u2``, saturated at the
   surface limits, then (optional, not in the paper) rate limited in software to the
   servos' rates, with conditional-integration anti-windup that sees both
   (``reaching_law.py``).

If any computed value is not finite the command holds the ACTUAL deflections, the state
is not advanced and ``diagnostics.valid`` is False: a NaN never reaches a surface.

The arithmetic is one numba kernel (``tsmc_step_kernel``) on flat float64 vectors; it
reads and writes them by name through the records of ``layout.py``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from autopilot.control.disturbance_observer import ndo_kernel
from autopilot.control.inner_feedback import filter_feedback, filter_m2_hat
from autopilot.control.layout import (
    E2DOT_MEASURED,
    N_OUTPUT,
    N_STATE_TSMC,
    ControlGains,
    ControlInput,
    ControlOutput,
    ControlState,
    FloatArray,
    gains_record,
    input_record,
    model_record,
    output_record,
    state_record,
)
from autopilot.control.linalg3 import invert3
from autopilot.control.onboard_model import compute_model_terms
from autopilot.control.outer_loop import initial_common_state, outer_loop_kernel
from autopilot.control.reaching_law import (
    Saturation,
    equivalent_control,
    integrate_with_anti_windup,
    rate_limit_command,
    reaching_integrand,
    saturate_command,
)
from autopilot.control.terminal_sliding_surface import sliding_surface
from simlink.borrowed import borrowed


@numba.njit(cache=True, inline="always")
def _e2_dot(
    st: ControlState,
    g: ControlGains,
    e2: FloatArray,
    predicted: FloatArray,
    dt_s: float,
    new: ControlState,
) -> FloatArray:
    """Select e2' (rad/s^2); always advance the measured-derivative filter."""
    k = 1.0 - math.exp(-dt_s / g.e2dot_tau)
    for j in range(3):
        raw = (e2[j] - st.e2_prev[j]) / dt_s
        new.e2_dot_filtered[j] = st.e2_dot_filtered[j] + k * (raw - st.e2_dot_filtered[j])
    new.e2_prev[:] = e2
    if g.e2dot_source == E2DOT_MEASURED:
        return new.e2_dot_filtered
    return predicted


@numba.njit(cache=True, inline="always")
def filtered_inner_terms(
    inp: FloatArray, new: ControlState, model: FloatArray, coef: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``f2`` and ``g2`` at the inner-loop feedback filter's alpha, beta, phi and rates.

    Parameters
    ----------
    inp : numpy.ndarray
        (N_INPUT,) the step's input (not modified).
    new : ControlState
        The new state; ``fb_x1`` (rad) and ``fb_x2`` (rad/s) replace ``x1`` and ``x2``.
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : numpy.ndarray
        (19, 10) Morelli coefficient matrix.

    Returns
    -------
    f2, g2 : numpy.ndarray
        (3,) rad/s^2 and (3, 3) rad/s^2 per rad.
    """
    i_f = input_record(inp.copy())
    i_f.x1[:], i_f.x2[:] = new.fb_x1, new.fb_x2
    terms = compute_model_terms(i_f, model_record(model), coef)
    return terms[2], terms[3]


@numba.njit(cache=True, inline="always")
def finalize_step(
    state: FloatArray, i: ControlInput, new_state: FloatArray, out: FloatArray, o: ControlOutput
) -> FloatArray:
    """Hold the actual deflections and the old state if anything is not finite.

    Parameters
    ----------
    state : numpy.ndarray
        State vector the step started from (returned as a copy on failure).
    i : ControlInput
        The step's input record; its ``surfaces`` (rad) are the held command.
    new_state : numpy.ndarray
        State vector the step computed.
    out : numpy.ndarray
        (N_OUTPUT,) output vector the step computed.
    o : ControlOutput
        The record of ``out`` (views): ``valid`` is set, ``command`` overwritten on failure.

    Returns
    -------
    numpy.ndarray
        ``new_state`` if it and ``out`` are all finite, else a copy of ``state``.
    """
    ok = True
    for v in new_state:
        ok = ok and math.isfinite(v)
    for v in out:
        ok = ok and math.isfinite(v)
    o.valid[0] = 1.0 if ok else 0.0
    if ok:
        return new_state
    o.command[:] = i.surfaces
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
        (N_STATE_TSMC,) state, record ``ControlState`` (not modified).
    inp : numpy.ndarray
        (N_INPUT,) input, record ``ControlInput``.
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
        (N_STATE_TSMC,) next state and (N_OUTPUT,) output, record ``ControlOutput``.

    References
    ----------
    Paper eq. (5)-(14).
    """
    # The records are borrowed views (no reference counting): the arguments are held by
    # the caller and new_state and out are returned, so all outlive them.
    st, i = state_record(borrowed(state)), input_record(borrowed(inp))
    g = gains_record(borrowed(gains))
    f1, g1, f2, g2, _, _ = compute_model_terms(i, model_record(model), borrowed(coef))
    new_state = np.empty(N_STATE_TSMC)
    out = np.zeros(N_OUTPUT)
    new, o = state_record(borrowed(new_state)), output_record(borrowed(out))
    outer_loop_kernel(st, i, dt_s, g, f1, g1, new, o)
    if filter_feedback(st, i, dt_s, g, new):
        f2, g2 = filtered_inner_terms(inp, new, model, coef)
    x2 = new.fb_x2
    x2c, x2c_dot = o.x2c, o.x2c_dot
    u_act = i.surfaces  # read only
    known2 = np.empty(3)  # f2 + g2 u_act
    for j in range(3):
        known2[j] = f2[j] + (g2[j, 0] * u_act[0] + g2[j, 1] * u_act[1] + g2[j, 2] * u_act[2])
    z2_new, m2_raw, _ = ndo_kernel(st.z2, x2, known2, dt_s, g.l2)
    m2_hat = filter_m2_hat(st, m2_raw, dt_s, g, new)
    e2 = o.e2  # x2 - x2c, written into the output
    for j in range(3):
        e2[j] = x2[j] - x2c[j]
    e2_dot = _e2_dot(st, g, e2, known2 + m2_hat - x2c_dot, dt_s, new)
    a, rho1, rho2 = g.a, g.rho1, g.rho2
    s = sliding_surface(e2, e2_dot, a, rho1, rho2)
    g2_inv = invert3(g2)
    u1 = equivalent_control(g2_inv, f2, m2_hat, x2c_dot)
    u2, u_unsat = np.empty(3), np.empty(3)  # -g2^-1 nu, u1 + u2
    for j in range(3):
        u2[j] = -(g2_inv[j, 0] * st.nu[0] + g2_inv[j, 1] * st.nu[1] + g2_inv[j, 2] * st.nu[2])
        u_unsat[j] = u1[j] + u2[j]
    limits = g.limits
    w = reaching_integrand(e2_dot, s, a, rho1, rho2, g.k2, g.k3)
    command = rate_limit_command(saturate_command(u_unsat, limits), st.cmd_prev, g.cmd_rate, dt_s)
    sat = Saturation(u_unsat, limits, u_act, g.rate_gap)
    new.nu[:] = integrate_with_anti_windup(st.nu, w, dt_s, g2, g2_inv, sat, command)
    new.z2[:] = z2_new
    new.cmd_prev[:] = command
    o.command[:] = command
    o.e2_dot[:], o.s[:] = e2_dot, s
    o.m2_hat[:], o.u1[:], o.u2[:] = m2_hat, u1, u2
    return finalize_step(state, i, new_state, out, o), out


@numba.njit(cache=True)
def initial_state_kernel(
    inp: FloatArray, gains: FloatArray, model: FloatArray, coef: FloatArray
) -> FloatArray:
    """Return the bumpless engagement state vector.

    Command filter and NTD at the current state at rest, observers at the steady-flight
    estimates ``M1_hat = -(f1 + g1 x2)`` and ``M2_hat = -(f2 + g2 u)``, reaching-law
    integral zero; the first command then equals ``u`` (see ``initial_common_state``).

    Parameters
    ----------
    inp : numpy.ndarray
        (N_INPUT,) input at engagement, record ``ControlInput``.
    gains : numpy.ndarray
        (N_GAINS,) ``TsmcGains.packed``.
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : numpy.ndarray
        (19, 10) ``OnboardModelParams.morelli_coefficients``.

    Returns
    -------
    numpy.ndarray
        (N_STATE_TSMC,) engagement state, record ``ControlState``.
    """
    i, g = input_record(inp), gains_record(gains)
    f1, g1, f2, g2, _, _ = compute_model_terms(i, model_record(model), coef)
    return initial_common_state(i, g, f1, g1, f2, g2, N_STATE_TSMC)
